"""The rules every number a user gives obeys, one per quantity, wherever it is given.

A scenario field, a sweep axis, a column of a batch of cases and a command-line option that
stand for the same quantity are checked by the same :class:`Rule`, in SI units, before any
work starts; a violation raises :class:`~softfall.errors.SoftfallInputError` naming the
field, the value and what is allowed.

Besides the ranges a quantity can physically take, two limits keep every run finite:
:data:`MAX_FALLS` bounds the per-fall table, and a run may span at most :data:`MAX_PERIODS`
of the rover's shortest natural period (the engines' step is a twentieth of it), so that it
ends in seconds, not days; :data:`MAX_TABLE_BYTES` bounds a batch's per-fall table.
"""

import math
from dataclasses import dataclass

import numpy as np

from .errors import SoftfallInputError

#: Most falls a run may record (the per-fall table has a row for each).
MAX_FALLS = 100_000
#: Longest run, in shortest natural periods of the rover on the soil (at 20 steps a period).
MAX_PERIODS = 1e5
#: Most integration steps and closed-form pieces a run may take: a guard, far above what a
#: run within MAX_PERIODS needs (20 steps a period), against a run that cannot end.
MAX_STEPS = 20_000_000
#: An explicit integrator's largest stable step, in time constants of a decaying mode: DOP853's
#: stability region reaches about -6 on the real axis.
STABLE_STEP = 6.0
#: Most cases a sweep or a study may hold.
MAX_CASES = 100_000_000
#: Largest per-fall table a batch may allocate [bytes] (cases x max_falls x fields x 8).
MAX_TABLE_BYTES = 4 * 2**30


@dataclass(frozen=True)
class Rule:
    """A finite number in ``[low, high]`` (an end excluded where ``*_open``), whole if asked."""

    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False
    whole: bool = False

    def describe(self) -> str:
        """What the rule allows, e.g. ``"> 0"``, ``"in [1e-14, 0.001]"``, ``"a whole number"``."""
        low, high = self.low > -math.inf, self.high < math.inf
        if low and high:
            bounds = (f"in {'(' if self.low_open else '['}{self.low:g}, {self.high:g}"
                      f"{')' if self.high_open else ']'}")
        elif low:
            bounds = f"{'>' if self.low_open else '>='} {self.low:g}"
        elif high:
            bounds = f"{'<' if self.high_open else '<='} {self.high:g}"
        else:
            bounds = ""
        if self.whole:
            return f"a whole number {bounds}".rstrip()
        return bounds or "a finite number"

    def broken(self, values) -> np.ndarray:
        """Where `values` (an array of floats) break the rule."""
        values = np.asarray(values, dtype=float)
        with np.errstate(invalid="ignore"):
            bad = ~np.isfinite(values)
            bad |= (values <= self.low) if self.low_open else (values < self.low)
            bad |= (values >= self.high) if self.high_open else (values > self.high)
            if self.whole:
                bad |= np.where(np.isfinite(values), values != np.round(values), True)
        return bad

    def check(self, field: str, value) -> float:
        """`value` as a float, or an error naming `field`, `value` and the rule."""
        if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
            raise SoftfallInputError(f"{field} = {value!r}: must be a number, got "
                                     f"{type(value).__name__}")
        return self.check_si(field, value, float(value))

    def check_si(self, field: str, shown, value: float, si_unit: str = "") -> float:
        """`value` (SI) checked, the error showing the value as the user gave it (`shown`) and,
        where that differs, in SI (`si_unit`)."""
        if not math.isfinite(value):
            raise SoftfallInputError(f"{field} = {shown!r}: must be a finite number")
        if self.broken([value])[0]:
            given = f"{shown!r}" if value == shown else f"{shown!r} (= {value:g} {si_unit})"
            raise SoftfallInputError(f"{field} = {given}: must be {self.describe()}"
                                     + (f" {si_unit}" if si_unit and value != shown else ""))
        return value

    def check_array(self, field: str, values) -> np.ndarray:
        """`values` as floats, or an error naming the first that breaks the rule (or is not a
        real number: text, a boolean, a complex number)."""
        values = np.asarray(values)
        if values.dtype.kind not in "iuf":
            for index, value in enumerate(values.flat):
                if isinstance(value, bool | np.bool_) or not isinstance(
                        value, int | float | np.integer | np.floating):
                    shown = value.item() if isinstance(value, np.generic) else value
                    raise SoftfallInputError(f"{field}[{index}] = {shown!r}: must be a number "
                                             f"({self.describe()})")
        values = values.astype(float)
        bad = self.broken(values)
        if bad.any():
            index = int(np.argmax(bad))
            self.check_si(f"{field}[{index}]", float(values.flat[index]),
                          float(values.flat[index]))
        return values


POSITIVE = Rule(0.0, low_open=True)
NONNEGATIVE = Rule(0.0)
FINITE = Rule()

#: The rule of each quantity, by its SI name (the engines' parameter names, soil fields, and
#: the inputs of the plate-test tools).
RULES: dict[str, Rule] = {
    "sprung_mass": POSITIVE, "unsprung_mass": POSITIVE, "suspension_stiffness": POSITIVE,
    "suspension_damping": NONNEGATIVE, "gravity": POSITIVE, "radius": POSITIVE,
    "width": POSITIVE, "drop_height": NONNEGATIVE,
    # n: Bekker's exponent is below 2 in published soils; 4 leaves room and keeps Eq. (31)'s
    # 10^(2(n+2)) and the density law finite. Density: no soil is near 10,000 kg/m^3.
    "n": Rule(0.0, 4.0, low_open=True), "k_c": FINITE, "k_phi": FINITE, "cohesion": NONNEGATIVE,
    "density": Rule(0.0, 10_000.0, low_open=True),
    "friction_angle": Rule(0.0, 90.0, high_open=True),
    "moisture": NONNEGATIVE, "diameter_exponent": FINITE,
    "multipass_k1": POSITIVE, "multipass_k2": NONNEGATIVE, "multipass_k3": NONNEGATIVE,
    "wong_k0": NONNEGATIVE, "wong_kuA": NONNEGATIVE,
    "slip": Rule(0.0, 1.0),
    "t_end": POSITIVE, "rtol": Rule(1e-14, 1e-3), "max_falls": Rule(1, MAX_FALLS, whole=True),
    "unit_weight": NONNEGATIVE, "plate_size": POSITIVE, "noise": NONNEGATIVE,
    "seed": Rule(0, 2**63 - 1, whole=True), "count": Rule(1, 2**31, whole=True),
}


def check_run_length(where: str, t_end: float, shortest_period: float) -> None:
    """Refuse a run longer than :data:`MAX_PERIODS` of its shortest natural period [s]."""
    if not t_end <= MAX_PERIODS * shortest_period:
        # (a mass of 1e-320 kg gives a period of 0)
        periods = t_end / shortest_period if shortest_period > 0 else math.inf
        raise SoftfallInputError(
            f"{where}: t_end = {t_end:g} s is {periods:.3g} of the rover's "
            f"shortest natural period ({shortest_period:.3g} s, wheel on the soil or "
            f"suspension); at most {MAX_PERIODS:g} periods ({MAX_PERIODS * shortest_period:.3g}"
            " s) can run in reasonable time: lower t_end, or make the rover less stiff or the "
            "wheel heavier")


def damper_too_strong(t_end, sprung_mass, unsprung_mass, damping):
    """Where a damper is so strong that a run to `t_end` [s] needs more than :data:`MAX_STEPS`
    steps even at an explicit integrator's largest stable one: the suspension's relative motion
    relaxes with the time constant mu/c (mu the reduced mass [kg], c the damping [N s/m]), and
    each step is at most :data:`STABLE_STEP` of it. Of one case's floats, or of arrays, all
    finite (as the rules make them): a product past floating point's range is inf and still
    compares right, which numpy warns of (run it under ``np.errstate(over="ignore")``) and
    Python's floats do not."""
    return t_end * damping > MAX_STEPS * STABLE_STEP * reduced_mass(sprung_mass, unsprung_mass)


def reduced_mass(sprung_mass, unsprung_mass):
    """m_s m_us / (m_s + m_us) [kg], as 1 / (1/m_s + 1/m_us): no overflow for m_s ~ 1e308."""
    return 1.0 / (1.0 / sprung_mass + 1.0 / unsprung_mass)


def check_damper_steps(where: str, t_end: float, sprung_mass: float, unsprung_mass: float,
                       damping: float) -> None:
    """Refuse a damper too strong for a run to `t_end` (:func:`damper_too_strong`)."""
    t_end, sprung_mass, unsprung_mass, damping = (float(value) for value in (
        t_end, sprung_mass, unsprung_mass, damping))  # (Python's floats: no overflow warned)
    if damper_too_strong(t_end, sprung_mass, unsprung_mass, damping):
        constant = reduced_mass(sprung_mass, unsprung_mass) / damping
        raise SoftfallInputError(
            f"{where}: suspension_damping = {damping:g} N s/m relaxes the suspension in "
            f"mu/c = {constant:.3g} s; a run to t_end = {t_end:g} s would take more than "
            f"{MAX_STEPS:.3g} steps of an explicit integrator (each at most {STABLE_STEP:g} "
            "mu/c): lower the damping or t_end")


def check_table_size(where: str, cases: int, max_falls: int, fields: int) -> None:
    """Refuse a batch whose per-fall table would not fit in :data:`MAX_TABLE_BYTES`."""
    size = float(cases) * max_falls * fields * 8
    if size > MAX_TABLE_BYTES:
        raise SoftfallInputError(
            f"{where}: {cases} cases x max_falls {max_falls} need a per-fall table of "
            f"{size / 2**30:.3g} GiB; at most {MAX_TABLE_BYTES / 2**30:g} GiB: fewer cases or a "
            "lower max_falls")
