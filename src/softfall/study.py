"""A study spec (TOML) for ``softfall sensitivity`` and ``softfall uq``: a base scenario and its
uncertain inputs, each with a distribution.

An input is named as a column of :func:`softfall.batch.simulate_many` (SI), or with a unit in
brackets as a scenario's fields are (``"k_phi [kN/m^(n+2)]"``); the distribution's parameters
are in that unit::

    scenario = "paper.toml"
    method = "sobol"          # sensitivity: sobol or morris; uq: qmc or mc
    samples = 256             # sobol: base samples N; morris: trajectories; uq: cases
    seed = 1
    [inputs]
    "drop_height [m]" = { distribution = "uniform", low = 0.05, high = 0.3 }
    n = { distribution = "truncnormal", mean = 1.1, sd = 0.1, low = 0.8, high = 1.4 }
    "k_phi [kN/m^(n+2)]" = { distribution = "lognormal", median = 1500, sigma = 0.3 }

Distributions (scipy.stats): ``uniform`` (low, high), ``normal`` (mean, sd), ``lognormal``
(median, sigma of the natural log), ``truncnormal`` (mean, sd, low, high), ``triangular``
(low, mode, high). Physical bounds: every value an input may take obeys its rule
(:mod:`softfall.rules`); ``low``/``high`` bounds must lie inside the rule's range, and a
``normal`` or ``lognormal`` without them that puts more than :data:`OUTSIDE_LIMIT` of its
mass outside is refused (give ``low``/``high`` to sample it truncated); a smaller tail
outside is cut at the range's end. Each input is sampled by its marginal's inverse CDF of a
unit sample.

``correlation = [["k_c", "k_phi", -0.8], ...]`` (uq only) correlates inputs by a Gaussian
copula: variance-based indices assume independent inputs, so ``sensitivity`` refuses it.
``soil = { fit = "fit-out/soil.toml" }`` (uq only) adds ``n``, ``k_c``, ``k_phi`` as normal
inputs with the means, standard errors and correlations that ``softfall fit`` wrote next to
that soil file (``soil-covariance.csv``). ``variants = { soil_change = ["none", "reece"] }``
runs the same samples once per value of one choice (``force_law``, ``memory``,
``soil_change``), so that the answers can be compared.
"""

from __future__ import annotations

import io
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from .batch import CHOICES, INPUTS, NUMERIC
from .errors import SoftfallInputError
from .fit import COVARIANCE_FILE
from .outputs import interrupts_held
from .rules import FINITE, MAX_CASES, POSITIVE, RULES, Rule
from .scenario import Scenario, spec_base
from .units import UNITS, read_text, read_toml, split_key, to_si

#: Each distribution's parameters (``low``/``high`` of normal and lognormal are optional
#: bounds) and the rule of each (in the input's unit; sigma is of the log, dimensionless).
DISTRIBUTIONS = {
    "uniform": ("low", "high"),
    "normal": ("mean", "sd"),
    "lognormal": ("median", "sigma"),
    "truncnormal": ("mean", "sd", "low", "high"),
    "triangular": ("low", "mode", "high"),
}
OPTIONAL_BOUNDS = ("low", "high")
PARAMETER_RULES = {"sd": POSITIVE, "sigma": POSITIVE, "median": POSITIVE}
#: A range [low, high] holding less of its distribution's mass than this is refused.
MIN_MASS_INSIDE = 1e-9
#: A distribution with more of its mass than this outside its input's range is refused.
OUTSIDE_LIMIT = 1e-3
#: The inputs a study may vary (whole-number ``max_falls`` cannot take a continuous law).
VARIABLE = tuple(name for name in NUMERIC if name != "max_falls")
METHODS = {"sensitivity": ("sobol", "morris"), "uq": ("qmc", "mc")}
SAMPLES = Rule(2, 2**24, whole=True)
LEVELS = Rule(2, 100, whole=True)
FRACTION = Rule(0.0, 1.0, low_open=True)


def si_kind(name: str) -> str:
    """The kind of unit (a key of :data:`softfall.units.UNITS`) of input `name`."""
    unit = INPUTS[name][0]
    return "dimensionless" if unit == "1" else next(
        kind for kind, units in UNITS.items() if next(iter(units)) == unit)


@dataclass(frozen=True)
class Marginal:
    """One uncertain input: its name (SI), a scipy.stats distribution (SI) and the range it
    is sampled in (the distribution truncated to ``[low, high]``)."""

    name: str
    distribution: object
    low: float
    high: float
    text: str = ""

    @classmethod
    def uniform(cls, name: str, low: float, high: float) -> Marginal:
        """Input `name` uniform on ``[low, high]`` (SI)."""
        return cls(name, stats.uniform(low, high - low), low, high,
                   f"{name}: uniform(low {low:g}, high {high:g})")

    def ppf(self, unit: np.ndarray) -> np.ndarray:
        """Values of the truncated distribution at the probabilities `unit` (in [0, 1])."""
        below, above = self.distribution.cdf(self.low), self.distribution.cdf(self.high)
        values = self.distribution.ppf(below + np.asarray(unit) * (above - below))
        return np.clip(values, self.low, self.high)


@dataclass(frozen=True)
class Study:
    """A read and checked study spec (see the module's docstring)."""

    base: Scenario | None
    marginals: list[Marginal]
    method: str
    samples: int
    seed: int
    correlation: np.ndarray | None = None
    variants: dict = field(default_factory=dict)
    options: dict = field(default_factory=dict)

    @property
    def names(self) -> list[str]:
        return [marginal.name for marginal in self.marginals]

    def values(self, unit: np.ndarray) -> pd.DataFrame:
        """Cases from unit samples (rows, one column per input): each column through its
        marginal's inverse CDF, after the Gaussian copula where inputs are correlated."""
        unit = np.asarray(unit, dtype=float)
        if self.correlation is not None:
            normal = stats.norm.ppf(unit) @ np.linalg.cholesky(self.correlation).T
            unit = stats.norm.cdf(normal)
        return pd.DataFrame({marginal.name: marginal.ppf(unit[:, column])
                             for column, marginal in enumerate(self.marginals)})

    def with_variants(self, values: pd.DataFrame) -> pd.DataFrame:
        """The cases `values` once per variant, one variant after another (with the choice's
        column), or `values` alone where the study has no variants."""
        if not self.variants:
            return values
        ((choice, options),) = self.variants.items()
        return pd.concat([values.assign(**{choice: option}) for option in options],
                         ignore_index=True)

    def variant_labels(self, cases: pd.DataFrame) -> pd.Series:
        """``"choice=value"`` of each case (empty where the study has no variants)."""
        choice = next(iter(self.variants), None)
        if choice is None:
            return pd.Series("", index=cases.index)
        return f"{choice}=" + cases[choice].astype(str)


def _number(where: str, value, rule: Rule = FINITE) -> float:
    return rule.check(where, value)


def _bounds(where: str, name: str, given: dict, distribution, si_unit: str,
            shown: dict | None = None) -> tuple:
    """The sampled range: the rule's, narrowed by ``low``/``high`` (SI) where given (`shown`:
    as the user gave them)."""
    rule = RULES[name]
    for key in OPTIONAL_BOUNDS:
        if key in given:
            rule.check_si(f"{where}.{key}", (shown or given)[key], given[key], si_unit)
    low, high = given.get("low", rule.low), given.get("high", rule.high)
    if low >= high:
        raise SoftfallInputError(f"{where}: low = {low:g} is not below high = {high:g}")
    if not distribution.cdf(high) - distribution.cdf(low) > MIN_MASS_INSIDE:
        raise SoftfallInputError(f"{where}: the distribution has almost none of its mass "
                                 f"(below {MIN_MASS_INSIDE:g}) in [{low:g}, {high:g}]; it "
                                 "would sample one value")
    outside = distribution.cdf(rule.low) + distribution.sf(rule.high)
    if not (set(OPTIONAL_BOUNDS) & set(given)) and outside > OUTSIDE_LIMIT:
        raise SoftfallInputError(
            f"{where}: {outside:.3g} of the distribution lies outside {name}'s range "
            f"({rule.describe()}); at most {OUTSIDE_LIMIT:g}: narrow it, or give low and "
            "high to sample it truncated")
    return low, high


def _distribution(kind: str, p: dict):
    if kind == "uniform":
        return stats.uniform(p["low"], p["high"] - p["low"])
    if kind == "normal":
        return stats.norm(p["mean"], p["sd"])
    if kind == "lognormal":
        return stats.lognorm(p["sigma"], scale=p["median"])
    if kind == "truncnormal":
        return stats.truncnorm((p["low"] - p["mean"]) / p["sd"], (p["high"] - p["mean"]) / p["sd"],
                               p["mean"], p["sd"])
    return stats.triang((p["mode"] - p["low"]) / (p["high"] - p["low"]), p["low"],
                        p["high"] - p["low"])


def read_marginal(key: str, spec) -> Marginal:
    """The marginal of input `key` (``"name"`` in SI or ``"name [unit]"``) from its table."""
    where = f"inputs.{key}"
    name, unit = split_key(key)
    if name not in VARIABLE:
        raise SoftfallInputError(f"{where}: unknown input {name!r}; allowed: "
                                 f"{', '.join(VARIABLE)}")
    if not isinstance(spec, dict):
        raise SoftfallInputError(f"{where} = {spec!r}: must be a table with a distribution "
                                 f"({', '.join(DISTRIBUTIONS)}) and its parameters")
    kind = spec.get("distribution")
    if not isinstance(kind, str) or kind not in DISTRIBUTIONS:
        raise SoftfallInputError(f"{where}.distribution = {kind!r}: must be one of "
                                 f"{', '.join(DISTRIBUTIONS)}")
    needed = DISTRIBUTIONS[kind]
    allowed = {"distribution", *needed, *(OPTIONAL_BOUNDS if kind in ("normal", "lognormal")
                                          else ())}
    for parameter in spec:
        if parameter not in allowed:
            raise SoftfallInputError(f"{where}.{parameter}: not a parameter of {kind}; "
                                     f"allowed: {', '.join(sorted(allowed - {'distribution'}))}")
    missing = [parameter for parameter in needed if parameter not in spec]
    if missing:
        raise SoftfallInputError(f"{where}: {kind} needs {', '.join(needed)} ({missing[0]} "
                                 "missing)")
    kind_of_unit = si_kind(name)
    si_unit = next(iter(UNITS[kind_of_unit]))
    factor = 1.0 if unit is None else to_si(where, 1.0, unit, kind_of_unit)
    values = {}
    for parameter in allowed - {"distribution"}:
        if parameter in spec:
            raw = _number(f"{where}.{parameter}", spec[parameter],
                          PARAMETER_RULES.get(parameter, FINITE))
            values[parameter] = raw if parameter == "sigma" else raw * factor
    for first, second in (("low", "mode"), ("mode", "high"), ("low", "high")):
        if first in values and second in values and values[first] > values[second]:
            raise SoftfallInputError(f"{where}: {first} = {spec[first]!r} is above {second} = "
                                     f"{spec[second]!r}")
    if kind in ("uniform", "triangular", "truncnormal") and values["low"] == values["high"]:
        raise SoftfallInputError(f"{where}: low = high = {spec['low']!r}: the input would not "
                                 "vary; put it in the scenario instead")
    distribution = _distribution(kind, values)
    low, high = _bounds(where, name, {k: values[k] for k in OPTIONAL_BOUNDS if k in values},
                        distribution, si_unit, spec)
    shown = ", ".join(f"{k} {spec[k]!r}" for k in needed)
    return Marginal(name, distribution, low, high, f"{key}: {kind}({shown})")


def read_correlation(spec, names: list[str]) -> np.ndarray:
    """The correlation matrix of ``correlation = [[a, b, rho], ...]``, checked positive
    definite."""
    if not isinstance(spec, list):
        raise SoftfallInputError(f"correlation = {spec!r}: must be a list of [input, input, "
                                 "coefficient]")
    matrix, pairs = np.eye(len(names)), []
    for index, pair in enumerate(spec):
        where = f"correlation[{index}]"
        if not (isinstance(pair, list) and len(pair) == 3):
            raise SoftfallInputError(f"{where} = {pair!r}: must be [input, input, coefficient]")
        first, second, rho = pair
        for name in (first, second):
            if name not in names:
                raise SoftfallInputError(f"{where}: {name!r} is not one of the inputs "
                                         f"({', '.join(names)})")
        if first == second:
            raise SoftfallInputError(f"{where}: an input cannot be correlated with itself")
        if {first, second} in pairs:
            raise SoftfallInputError(f"{where}: {first!r} and {second!r} are correlated "
                                     "twice; give each pair once")
        pairs.append({first, second})
        rho = Rule(-1.0, 1.0, low_open=True, high_open=True).check(f"{where}[2]", rho)
        matrix[names.index(first), names.index(second)] = rho
        matrix[names.index(second), names.index(first)] = rho
    if np.linalg.eigvalsh(matrix).min() <= 1e-10:
        raise SoftfallInputError("correlation: the coefficients given do not make a valid "
                                 "correlation matrix (not positive definite)")
    return matrix


def fitted_soil(spec, spec_folder: Path) -> tuple[list[Marginal], np.ndarray]:
    """Normal marginals of n, k_c, k_phi and their correlation from ``softfall fit``'s
    covariance, found next to the soil file ``soil = { fit = "..." }`` names."""
    if not (isinstance(spec, dict) and set(spec) == {"fit"} and isinstance(spec["fit"], str)):
        raise SoftfallInputError(f"soil = {spec!r}: must be {{ fit = \"path of the soil.toml "
                                 "that softfall fit wrote\" }")
    path = (spec_folder / spec["fit"]).parent / COVARIANCE_FILE
    text = read_text(path, "soil.fit covariance")
    try:
        table = pd.read_csv(io.StringIO(text), index_col="parameter")
        names = list(table.index)
        covariance = table[names].to_numpy(dtype=float)
        means = table["value"].to_numpy(dtype=float)
    except (KeyError, ValueError) as error:
        raise SoftfallInputError(f"soil.fit covariance {str(path)!r}: not the table softfall "
                                 f"fit writes ({error})") from None
    errors = np.sqrt(np.diag(covariance))
    if not (np.all(np.isfinite(covariance)) and np.all(errors > 0)):
        raise SoftfallInputError(f"soil.fit covariance {str(path)!r}: the fit's standard errors "
                                 "are not finite and positive; the soil cannot be sampled")
    marginals = []
    for name, mean, sd in zip(names, means, errors, strict=True):
        where = f"soil.fit {name}"
        distribution = stats.norm(mean, sd)
        low, high = _bounds(where, name, {}, distribution, INPUTS[name][0])
        marginals.append(Marginal(name, distribution, low, high,
                                  f"{name}: normal(mean {mean:.6g}, sd {sd:.3g}) from the fit"))
    return marginals, covariance / np.outer(errors, errors)


def _variants(spec) -> dict:
    if not isinstance(spec, dict) or len(spec) != 1:
        raise SoftfallInputError(f"variants = {spec!r}: must be a table of one choice and its "
                                 f"values, e.g. {{ soil_change = [\"none\", \"reece\"] }}")
    ((name, values),) = spec.items()
    if name not in CHOICES:
        raise SoftfallInputError(f"variants.{name}: not a choice; allowed: {', '.join(CHOICES)}")
    if not (isinstance(values, list) and values and all(v in CHOICES[name] for v in values)):
        raise SoftfallInputError(f"variants.{name} = {values!r}: must be a list of "
                                 f"{', '.join(CHOICES[name])}")
    return {name: values}


#: Fields of a spec beyond the common ones, by command: name -> (rule, default).
OPTIONS = {
    "sensitivity": {"second_order": (None, True), "levels": (LEVELS, 4),
                    "max_interval": (FRACTION, 0.1), "resamples": (Rule(10, 10_000, whole=True),
                                                                   100)},
    "uq": {"percentiles": (None, [5.0, 50.0, 95.0]), "exceed": (None, {})},
}


def read_study(path: str | os.PathLike, command: str) -> Study:
    """Read and check a study spec for `command` (``"sensitivity"`` or ``"uq"``)."""
    path = Path(path)
    where = f"{command} spec"
    spec = read_toml(path, where)
    known = {"scenario", "method", "samples", "seed", "inputs", "variants", *OPTIONS[command]}
    known |= {"correlation", "soil"} if command == "uq" else set()
    base = spec_base(spec, path, where, known, lambda key: (
        " (uq only: Sobol and Morris indices assume independent inputs)"
        if key in ("correlation", "soil") else ""))
    method = spec.get("method", METHODS[command][0])
    if method not in METHODS[command]:
        raise SoftfallInputError(f"{where}: method = {method!r}: must be one of "
                                 f"{', '.join(METHODS[command])}")
    samples = int(_number(f"{where}: samples", spec.get("samples", 256), SAMPLES))
    if method in ("sobol", "qmc") and samples & (samples - 1):
        raise SoftfallInputError(f"{where}: samples = {samples}: {method} needs a power of 2 "
                                 "(Sobol' sequences are balanced only then)")
    seed = int(_number(f"{where}: seed", spec.get("seed", 0), RULES["seed"]))
    inputs = spec.get("inputs", {})
    if not isinstance(inputs, dict):
        raise SoftfallInputError(f"{where}: inputs = {inputs!r}: must be a table ([inputs])")
    marginals = [read_marginal(key, table) for key, table in inputs.items()]
    correlation = None
    if "soil" in spec:
        fitted, correlation = fitted_soil(spec["soil"], path.parent)
        correlation = np.block([[correlation, np.zeros((len(fitted), len(marginals)))],
                                [np.zeros((len(marginals), len(fitted))), np.eye(len(marginals))]])
        marginals = fitted + marginals
    names = [marginal.name for marginal in marginals]
    duplicate = next((name for name in names if names.count(name) > 1), None)
    if duplicate:
        raise SoftfallInputError(f"{where}: input {duplicate!r} is given twice")
    if len(marginals) < (2 if command == "sensitivity" else 1):
        raise SoftfallInputError(f"{where}: [inputs] needs at least "
                                 f"{'two inputs' if command == 'sensitivity' else 'one input'}")
    if "correlation" in spec:
        given = read_correlation(spec["correlation"], names)
        correlation = given if correlation is None else np.where(given != np.eye(len(names)),
                                                                 given, correlation)
        if np.linalg.eigvalsh(correlation).min() <= 1e-10:
            raise SoftfallInputError("correlation: not positive definite with the fit's")
    options = {}
    for key, (rule, default) in OPTIONS[command].items():
        value = spec.get(key, default)
        options[key] = value if rule is None else rule.check(f"{where}: {key}", value)
        options[key] = int(options[key]) if rule is not None and rule.whole else options[key]
    if options.get("levels", 2) % 2:
        raise SoftfallInputError(f"{where}: levels = {options['levels']}: must be even (the "
                                 "Morris step is half of the levels)")
    if not isinstance(options.get("second_order", True), bool):
        raise SoftfallInputError(f"{where}: second_order = {options['second_order']!r}: must "
                                 "be true or false")
    variants = _variants(spec["variants"]) if "variants" in spec else {}
    study = Study(base, marginals, method, samples, seed, correlation, variants, options)
    count = case_count(study)
    if count > MAX_CASES:
        raise SoftfallInputError(f"{where}: {count:.3g} cases; at most {MAX_CASES:.3g}: fewer "
                                 "samples, inputs or variants")
    if command == "uq":
        from .uq import check_uq_options

        check_uq_options(study)
    return study


def case_count(study: Study) -> int:
    """How many engine cases the study runs (every variant included)."""
    d = len(study.marginals)
    per = {"sobol": study.samples * (2 * d + 2 if study.options.get("second_order") else d + 2),
           "morris": study.samples * (d + 1)}.get(study.method, study.samples)
    return per * max(1, math.prod(len(v) for v in study.variants.values()))


def load_sobol_directions() -> None:
    """Have scipy load its Sobol' sequence's direction numbers (its first Sobol' engine in a
    process does, in tens of milliseconds) with a Ctrl-C held to the end. scipy loads them in
    compiled code that prints a KeyboardInterrupt ("Exception ignored in ...") and goes on:
    the Ctrl-C was lost, and that draw's rows were all one point (scipy 1.17.1), so a report
    stopped then ran on to Sobol' indices of a sample without spread. Called before each
    Sobol' draw."""
    from scipy.stats import qmc

    with interrupts_held():
        qmc.Sobol(1, scramble=False)
