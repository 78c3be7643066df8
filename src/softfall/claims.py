"""The claims of the paper's Sections 5-6, each checked by a test that can tell holds from
does-not-hold, on one scenario and over a grid of drop heights and gravities.

Every check states its threshold. Where a claim follows from the model's equations whatever the
inputs (``basis = "by construction"``), the check still measures it, so that a broken engine
would show; the report says which claims are of that kind.
"""

import re
import warnings
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from .scenario import Scenario
from .simulate import simulate
from .soil_change import multipass_factor
from .units import split_key

#: A difference between the constant and changing cases below this is called negligible.
NEGLIGIBLE = 0.05

#: Two shares of change closer than this (absolute) count as the same pattern.
SAME_PATTERN = 0.05

#: "Later changes are small": each later change of max sinkage at most this share of the first.
SMALL_LATER_CHANGE = 0.25

#: The triangle "approximates" the work when within this relative error.
TRIANGLE_TOLERANCE = 0.10

#: "Impulse-like": the sinkage stage lasts less than this share of the time between touches.
IMPULSE_SHARE = 0.10

#: Factor on both Bekker moduli for the softer and the harder soil of the soft-vs-hard claim.
SOFTER, HARDER = 0.5, 2.0

#: Soil-change laws compared in the sensitivity grid.
SOIL_CHANGES = ("density-law", "reece")


@dataclass
class Claim:
    """One claim of the paper, what was measured, and the verdict."""

    key: str
    claim: str
    measured: str
    holds: bool
    threshold: str
    basis: str = "measured"  # or "by construction"
    numbers: dict = field(default_factory=dict)

    @property
    def verdict(self) -> str:
        return "holds" if self.holds else "does not hold"


@dataclass
class Runs:
    """The simulations the claims read: the paper's two cases, the changing case at n = 1/2,
    and the constant case on a softer and a harder soil."""

    constant: object
    changing: object
    linear: object
    soft: object
    hard: object


#: A warning about one fall, as both engines word it: "fall 3: ...".
PER_FALL = re.compile(r"fall (\d+): (.*)", re.S)


def _fall_list(falls: list[int]) -> str:
    """``"fall 3: "``, ``"falls 1-4, 7: "``, or nothing for no falls."""
    if not falls:
        return ""
    falls, spans = sorted(falls), []
    for fall in falls:
        if spans and fall == spans[-1][1] + 1:
            spans[-1][1] = fall
        else:
            spans.append([fall, fall])
    text = ", ".join(f"{a}" if a == b else f"{a}-{b}" for a, b in spans)
    return f"{'fall' if len(falls) == 1 else 'falls'} {text}: "


class WarningLog:
    """Warnings raised by the runs of a report, by the label of the run that raised them."""

    def __init__(self):
        self.entries: dict[str, list[str]] = {}

    def add(self, label: str, message: str):
        messages = self.entries.setdefault(label, [])
        if message not in messages:
            messages.append(message)

    def simulate(self, scenario: Scenario, label: str, engine: str = "fast"):
        """Run `scenario`, keeping its warnings under `label` instead of printing them."""
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = simulate(scenario, engine=engine)
        for message in list(result.warnings) + [str(w.message) for w in caught]:
            self.add(label, message)
        return result

    def of(self, *labels) -> list[str]:
        """The warnings of the runs `labels`, each once, followed by the runs that raised it; a
        warning worded alike for several falls ("fall 3: ...") is one line for all of them."""
        falls: dict[str, list[int]] = {}
        runs: dict[str, list[str]] = {}
        for label in labels:
            for message in self.entries.get(label, []):
                match = PER_FALL.match(message)
                text = match.group(2) if match else message
                if match and int(match.group(1)) not in falls.setdefault(text, []):
                    falls[text].append(int(match.group(1)))
                if label not in runs.setdefault(text, []):
                    runs[text].append(label)
        return [f"{_fall_list(falls.get(text, []))}{text} (runs: {'; '.join(raised_by)})"
                for text, raised_by in runs.items()]

    def starting(self, prefix) -> list[str]:
        return self.of(*[label for label in self.entries if label.startswith(prefix)])


def with_options(scenario: Scenario, **options) -> Scenario:
    return replace(scenario, options=replace(scenario.options, **options))


def scaled_soil(scenario: Scenario, factor: float) -> Scenario:
    """The constant case on a soil whose Bekker moduli are `factor` times the scenario's."""
    soil = replace(scenario.soil, k_c=factor * scenario.soil.k_c,
                   k_phi=factor * scenario.soil.k_phi, moduli="given")
    return replace(scenario, soil=soil, options=replace(scenario.options, soil_change="none"))


def run_cases(scenario: Scenario, log: WarningLog, prefix: str = "") -> Runs:
    """The runs of :class:`Runs` for `scenario` (whose soil change is the changing case's)."""
    return Runs(
        constant=log.simulate(with_options(scenario, soil_change="none"), prefix + "constant"),
        changing=log.simulate(scenario, prefix + "changing"),
        linear=log.simulate(replace(scenario, soil=replace(scenario.soil, n=0.5)),
                            prefix + "changing, n = 1/2"),
        soft=log.simulate(scaled_soil(scenario, SOFTER), prefix + f"moduli x {SOFTER:g}"),
        hard=log.simulate(scaled_soil(scenario, HARDER), prefix + f"moduli x {HARDER:g}"),
    )


def _falls(result, column):
    return result.falls[column].to_numpy()


def case_difference(constant, changing, column="sinkage_max [m]") -> float:
    """Largest relative difference of a per-fall quantity between the two cases."""
    a, b = _falls(changing, column), _falls(constant, column)
    count = min(len(a), len(b))
    return float(np.nanmax(np.abs(a[:count] - b[:count]) / np.abs(b[:count])))


def _steps(result, column="sinkage_max [m]"):
    return np.abs(np.diff(_falls(result, column)))


def _share_of_first_step(result):
    steps = _steps(result)
    return float(steps[0] / steps.sum()) if len(steps) >= 2 else float("nan")


def soft_vs_hard(scenario, runs) -> Claim:
    first = {name: getattr(runs, name).falls.iloc[0] for name in ("soft", "constant", "hard")}
    force = [first[n]["force_max [N]"] for n in first]
    sinkage = [first[n]["sinkage_max [m]"] for n in first]
    apex = [np.nan_to_num(first[n]["flight_apex [m]"]) for n in first]
    softer = (np.all(np.diff(force) > 0) and np.all(np.diff(sinkage) < 0)
              and np.all(np.diff(apex) > 0))
    return Claim(
        "soft_vs_hard",
        "A softer soil makes the fall's collision softer and the sinkage deeper, and the wheel "
        "harder to pull out; a harder soil the opposite (Section 6)",
        f"fall 1 on moduli x {SOFTER:g} / as given / x {HARDER:g} (constant soil): max force "
        + " / ".join(f"{f:.0f}" for f in force) + " N, max sinkage "
        + " / ".join(f"{s * 1e3:.1f}" for s in sinkage) + " mm, rise of the wheel from its "
        "lift-off point to its flight apex " + " / ".join(f"{a * 1e3:.1f}" for a in apex) + " mm",
        bool(softer), "strictly ordered: force rising, sinkage falling and the rise after "
        "lift-off growing from the softer to the harder soil",
        numbers={"force_soft": force[0], "sinkage_soft": sinkage[0], "apex_soft": apex[0]})


def k_z_constant(scenario, runs) -> Claim:
    k_z = _falls(runs.constant, "k_z [N/m^(n+1/2)]")
    spread = float(np.max(np.abs(k_z / k_z[0] - 1)))
    return Claim(
        "k_z_constant",
        "k_z stays constant over the falls when the soil's parameters are kept constant (Fig. 8)",
        f"k_z = {k_z[0] / 1e3:.4g} kN/m^(n+1/2) at every one of {len(k_z)} falls; largest "
        f"relative deviation {spread:.1e}", spread < 1e-12, "relative deviation below 1e-12",
        "by construction", {"k_z": k_z[0], "spread": spread})


def k_z_rises_rapidly(scenario, runs) -> Claim:
    k_z = _falls(runs.changing, "k_z [N/m^(n+1/2)]")
    weight = _falls(runs.changing, "unit_weight [N/m^3]")
    k_z_steps, weight_steps = k_z[1:] / k_z[:-1] - 1, weight[1:] / weight[:-1] - 1
    rapid = len(k_z) > 1 and bool(np.all(k_z_steps > weight_steps))
    return Claim(
        "k_z_rises_rapidly",
        "k_z increases rapidly with each additional fall when the soil's parameters change "
        "(Fig. 8)",
        "rise of k_z from fall to fall: " + ", ".join(f"{r:+.1%}" for r in k_z_steps)
        + "; of the soil's unit weight: " + ", ".join(f"{r:+.1%}" for r in weight_steps),
        rapid, "every fall's relative rise of k_z exceeds the soil's own (Eqs. 11-12); under "
        "'reece' the two are equal, which is not 'rapid'",
        numbers={"last_over_first": k_z[-1] / k_z[0]})


def major_change_first(scenario, runs) -> Claim:
    steps = _steps(runs.changing)
    later = steps[1:] / steps[0] if len(steps) > 1 else np.array([np.inf])
    largest_later = float(np.max(later))
    holds = bool(np.argmax(steps) == 0 and largest_later <= SMALL_LATER_CHANGE)
    constant = _steps(runs.constant)
    return Claim(
        "major_change_first",
        "With changing soil the major change occurs between the first and second fall, and the "
        "changes between the second and later falls are small",
        "change of max sinkage between consecutive falls: "
        + ", ".join(f"{s * 1e3:.2f}" for s in steps) + " mm (changing), "
        + ", ".join(f"{s * 1e3:.2f}" for s in constant) + " mm (constant); the largest later "
        f"change is {largest_later:.0%} of the first (changing)", holds,
        f"the first change is the largest and every later one at most {SMALL_LATER_CHANGE:.0%} "
        "of it", numbers={"first_step": steps[0], "largest_later": largest_later})


def gradual_vs_concentrated(scenario, runs) -> Claim:
    constant, changing = _share_of_first_step(runs.constant), _share_of_first_step(runs.changing)
    return Claim(
        "gradual_vs_concentrated",
        "With constant soil the change is gradual along the whole period, while with changing "
        "soil it is concentrated between the first and second fall",
        f"share of the whole change of max sinkage that happens between falls 1 and 2: "
        f"{constant:.1%} (constant), {changing:.1%} (changing)",
        bool(constant < changing - SAME_PATTERN),
        f"the changing case's share exceeds the constant case's by more than {SAME_PATTERN:.0%}",
        numbers={"share_constant": constant, "share_changing": changing})


def sprung_mass_vibrates_in_dwell(scenario, runs) -> Claim:
    series = runs.changing.timeseries
    resting = series[series["stage"] == "dwell"]
    speed = float(resting["v_s [m/s]"].abs().max()) if len(resting) else 0.0
    reversals = []
    for _, fall in resting.groupby("fall"):
        velocity = np.sign(fall["v_s [m/s]"].to_numpy())
        reversals.append(int(np.sum(velocity[1:] * velocity[:-1] < 0)))
    return Claim(
        "sprung_mass_vibrates_in_dwell",
        "In the second stage the wheel dwells and the sprung mass continues to vibrate",
        "reversals of the sprung mass's velocity while the wheel is at rest, per fall (changing "
        "soil): " + ", ".join(str(r) for r in reversals) + f"; its largest speed then "
        f"{speed:.2f} m/s", len(reversals) > 0
        and all(r >= 1 for r in reversals),
        "at least one reversal in every fall's time at rest (sampled at the series' points)",
        numbers={"reversals": sum(reversals), "largest_speed": speed})


def compaction_slows(scenario, runs) -> Claim:
    density = _falls(runs.changing, "unit_weight [N/m^3]")
    steps = np.diff(density)
    relative = steps / density[:-1]
    tolerance = 1e-9 * abs(steps[0]) if len(steps) else 0.0  # rounding of equal steps
    shrinking = (len(steps) > 1 and bool(np.all(np.diff(steps) <= tolerance))
                 and bool(steps[-1] < steps[0] - tolerance))
    return Claim(
        "compaction_slows",
        "During the successive falls the soil's compactness increases less and less (Section 6; "
        "Fig. 5: the largest increase between the first and second pass)",
        "increase of the unit weight from fall to fall: " + ", ".join(
            f"{d:.1f}" for d in steps) + " N/m^3 (relative to the fall before: "
        + ", ".join(f"{r:.2%}" for r in relative) + "); Eqs. (11-12) add k_3 of the untouched "
        "value at every fall", shrinking,
        "no fall's increase larger than the one before, and the last smaller than the first (a "
        "constant increase, as Eqs. 11-12 give at zero slip, does not hold; with slip, the term "
        "of Eqs. 9-10 front-loads it)",
        numbers={"first_step": float(steps[0]) if len(steps) else float("nan")})


def first_work_same(scenario, runs) -> Claim:
    constant, changing = (_falls(r, "work_soil [J]")[0] for r in (runs.constant, runs.changing))
    difference = abs(changing / constant - 1)
    return Claim(
        "first_work_same", "The energy dissipated in the first fall is the same in both cases",
        f"work of the soil force in fall 1: {constant:.6g} J (constant), {changing:.6g} J "
        f"(changing); relative difference {difference:.1e}", difference < 1e-9,
        "relative difference below 1e-9", "by construction: fall 1 meets the untouched soil",
        {"work_1": changing, "difference": difference})


def energy_pattern(scenario, runs) -> Claim:
    mean = {}
    for name in ("constant", "changing"):
        work = _falls(getattr(runs, name), "work_soil [J]")
        steps = np.abs(np.diff(work[1:])) / work[0]
        mean[name] = float(np.mean(steps)) if len(steps) else float("nan")
    return Claim(
        "energy_pattern",
        "The energy dissipated changes gradually from fall to fall with constant soil, and "
        "little between the successive falls after the second with changing soil",
        "mean change of soil work between successive falls after the second, relative to fall "
        f"1: {mean['constant']:.1%} (constant), {mean['changing']:.1%} (changing)",
        bool(mean["changing"] < mean["constant"]),
        "the changing case's later changes smaller on average than the constant case's",
        numbers=mean)


def triangle_work(scenario, runs) -> Claim:
    n = scenario.soil.n
    error = _falls(runs.changing, "work_triangle [J]") / _falls(runs.changing, "work_soil [J]") - 1
    theory = (n + 1.5) / 2 - 1
    worst = float(np.nanmax(np.abs(error)))
    return Claim(
        "triangle_work",
        "The work of the normal force is approximated by the triangle F_max z_m / 2 (Eq. 32)",
        f"triangle over exact work - 1 at n = {n:g}: {worst:+.1%} at every fall (theory for the "
        f"power law: (n + 3/2)/2 - 1 = {theory:+.1%}; exact only at n = 1/2)",
        worst <= TRIANGLE_TOLERANCE, f"within {TRIANGLE_TOLERANCE:.0%}", numbers={"error": worst})


def linear_spring(scenario, runs) -> Claim:
    error = np.abs(_falls(runs.linear, "work_triangle [J]")
                   / _falls(runs.linear, "work_soil [J]") - 1)
    worst = float(np.nanmax(error))
    return Claim(
        "linear_spring", "For n = 1/2 the approximated work is that of a linear spring (exact)",
        f"same scenario with n = 1/2: largest |triangle/exact - 1| = {worst:.1e} over "
        f"{len(error)} falls", worst < 1e-6, "below 1e-6",
        "by construction: F = k_z z is linear at n = 1/2",
        {"error": worst, "sinkage_1": float(_falls(runs.linear, "sinkage_max [m]")[0])})


def impulse_like(scenario, runs) -> Claim:
    falls = runs.changing.falls
    duration = (falls["sinkage_max_time [s]"] - falls["touch_time [s]"]).to_numpy()
    period = np.diff(falls["touch_time [s]"].to_numpy())
    shares = duration[:len(period)] / period
    short = len(shares) > 0 and bool(np.all(shares < IMPULSE_SHARE))
    return Claim(
        "impulse_like",
        "The normal force acts in a very short time, its shape resembling an impulsive force "
        "during a collision",
        "sinkage stage (touch to deepest point) over the time to the next touch, per fall "
        "(changing soil): " + ", ".join(f"{s:.0%}" for s in shares)
        + f"; fall 1's sinkage lasts {duration[0] * 1e3:.1f} ms", short,
        f"every fall's sinkage stage shorter than {IMPULSE_SHARE:.0%} of the time to the next "
        "touch", numbers={"share_1": float(shares[0]) if len(shares) else float("nan")})


def negligible(scenario, runs) -> Claim:
    difference = {column: case_difference(runs.constant, runs.changing, column)
                  for column in ("sinkage_max [m]", "force_max [N]", "work_soil [J]")}
    worst = max(difference.values())
    return Claim(
        "negligible",
        "Keeping the soil's parameters unchanged has a negligible effect on the rover's dynamic "
        "response (the paper's main conclusion)",
        "largest relative difference between the cases over the common falls: "
        + ", ".join(f"{split_key(c)[0]} {v:.1%}" for c, v in difference.items()),
        worst < NEGLIGIBLE, f"every difference below {NEGLIGIBLE:.0%}", numbers=difference)


def slip_terms(scenario, runs) -> Claim:
    soil = scenario.soil
    share = float(multipass_factor(1, 1.0, soil.multipass_k1, soil.multipass_k2,
                                   soil.multipass_k3)
                  - multipass_factor(1, 0.0, soil.multipass_k1, soil.multipass_k2,
                                     soil.multipass_k3))
    return Claim(
        "slip_terms",
        "The slip terms of Eqs. (9-10) add up to 16.7 % to the soil's density and cohesion",
        f"(1 - exp(-i_p/k_1)) k_2 at full slip i_p = 1 with k_1 = {soil.multipass_k1:g}, "
        f"k_2 = {soil.multipass_k2:g}: {share:.2%}", round(100 * share, 1) == 16.7,
        "16.7 % to the paper's one decimal", "by construction: the term tends to k_2",
        {"slip_share": share})


#: The checks, in the order of the paper's text.
CHECKS = (soft_vs_hard, k_z_constant, k_z_rises_rapidly, major_change_first,
          gradual_vs_concentrated, compaction_slows, sprung_mass_vibrates_in_dwell, impulse_like,
          first_work_same, energy_pattern, triangle_work, linear_spring, negligible, slip_terms)


def check_claims(scenario: Scenario, runs: Runs) -> list[Claim]:
    """Each claim of the paper's Results and Discussion, measured on `runs` of `scenario`."""
    return [check(scenario, runs) for check in CHECKS]


def claims_over_grid(scenario: Scenario, heights, gravities, log: WarningLog,
                     advance) -> pd.DataFrame:
    """Every claim's verdict in each cell of drop height x gravity, for each soil-change law
    the soil allows; one row per cell and law, a column per claim (True where it holds)."""
    rows = []
    for gravity in gravities:
        for height in heights:
            base = replace(scenario, drop_height=height, gravity=gravity)
            for law in SOIL_CHANGES:
                if law == "density-law" and base.soil.moduli != "density-law":
                    continue
                cell = with_options(base, soil_change=law)
                runs = run_cases(cell, log, prefix="sensitivity grid, ")
                rows.append({"soil change": law, "gravity [m/s^2]": gravity,
                             "drop_height [m]": height, "falls": len(runs.changing.falls),
                             "sinkage difference [-]": case_difference(runs.constant,
                                                                       runs.changing),
                             **{c.key: c.holds for c in check_claims(cell, runs)}})
            advance()
    return pd.DataFrame(rows)
