"""``softfall uq``: the study's input distributions carried through the engine to the outputs.

Cases are drawn quasi-randomly (``qmc``: a scrambled Sobol' sequence of scipy.stats.qmc) or
randomly (``mc``), through the Gaussian copula where inputs are correlated and each input's
inverse CDF (:mod:`softfall.study`). Per output (:mod:`softfall.study_outputs`): mean, standard
deviation and the spec's ``percentiles``; and, for each threshold of ``exceed`` (e.g.
``exceed = { "sinkage_max_first [mm]" = 40 }``), the probability that the output exceeds it
with its 95 % Wilson interval. That interval is the binomial one of independent draws: for a
quasi-random sample it is conservative (QMC errors shrink faster than 1/sqrt(N)).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .errors import SoftfallInputError
from .rules import FINITE, Rule
from .study import Study, load_sobol_directions
from .study_outputs import OUTPUTS
from .units import UNITS, split_key

#: The units a threshold may be given in, by the SI unit of its output.
THRESHOLD_UNITS = {"m": UNITS["length"], "1": UNITS["dimensionless"], "N": {"N": 1.0, "kN": 1e3},
                   "J": {"J": 1.0, "kJ": 1e3}}
PERCENTILE = Rule(0.0, 100.0, low_open=True, high_open=True)
CONFIDENCE = 0.95


def thresholds(study: Study) -> list[tuple[str, float, str]]:
    """``(output, threshold in SI, the key as given)`` of each entry of ``exceed``."""
    found = []
    for key, value in study.options["exceed"].items():
        name, unit = split_key(key)
        where = f"uq spec: exceed.{key}"
        if name not in OUTPUTS:
            raise SoftfallInputError(f"{where}: not an output; allowed: {', '.join(OUTPUTS)}")
        allowed = THRESHOLD_UNITS[OUTPUTS[name][0]]
        if unit is None:
            unit = next(iter(allowed))
        if unit not in allowed:
            raise SoftfallInputError(f"{where}: unit {unit!r} is not allowed here; use one of "
                                     f"{', '.join(allowed)}")
        found.append((name, FINITE.check(where, value) * allowed[unit], key))
    return found


def check_uq_options(study: Study) -> None:
    """Refuse (one line) bad ``percentiles`` and ``exceed`` of a uq spec."""
    percentiles = study.options["percentiles"]
    if not isinstance(percentiles, list) or not percentiles:
        raise SoftfallInputError(f"uq spec: percentiles = {percentiles!r}: must be a non-empty "
                                 "list of numbers in (0, 100)")
    for index, value in enumerate(percentiles):
        PERCENTILE.check(f"uq spec: percentiles[{index}]", value)
    if not isinstance(study.options["exceed"], dict):
        raise SoftfallInputError(f"uq spec: exceed = {study.options['exceed']!r}: must be a "
                                 "table of output = threshold")
    thresholds(study)


def unit_samples(study: Study) -> np.ndarray:
    """The study's draws on the unit hypercube: scrambled Sobol' (qmc) or random (mc)."""
    from scipy.stats import qmc

    if study.method == "qmc":
        load_sobol_directions()
        return qmc.Sobol(len(study.names), scramble=True, seed=study.seed).random(study.samples)
    return np.random.default_rng(study.seed).random((study.samples, len(study.names)))


@dataclass
class Propagation:
    """What a uq study found: cases, outputs, their statistics and exceedance probabilities."""

    study: Study
    cases: pd.DataFrame
    outputs: pd.DataFrame
    statistics: pd.DataFrame
    exceedance: pd.DataFrame


def statistics(study: Study, outputs: pd.DataFrame, variants: pd.Series) -> pd.DataFrame:
    """Mean, standard deviation and the spec's percentiles of each output, per variant."""
    rows = []
    for variant, chosen in outputs.groupby(variants.to_numpy(), sort=False):
        for output in outputs.columns:
            values = chosen[output].to_numpy(dtype=float)
            finite = values[np.isfinite(values)]
            row = {"output": output, "variant": variant, "unit": OUTPUTS[output][0],  # SI
                   "cases": len(finite), "mean": finite.mean(), "sd": finite.std(ddof=1)}
            row |= {f"p{p:g}": np.percentile(finite, p) for p in study.options["percentiles"]}
            rows.append(row)
    return pd.DataFrame(rows)


def exceedance(study: Study, outputs: pd.DataFrame, variants: pd.Series) -> pd.DataFrame:
    """P(output > threshold) for each ``exceed`` entry, per variant, with its 95 % Wilson
    interval (scipy.stats.binomtest)."""
    from scipy.stats import binomtest

    rows = []
    for variant, chosen in outputs.groupby(variants.to_numpy(), sort=False):
        for output, threshold, key in thresholds(study):
            values = chosen[output].to_numpy(dtype=float)
            values = values[np.isfinite(values)]
            count = int((values > threshold).sum())
            interval = binomtest(count, len(values)).proportion_ci(CONFIDENCE, method="wilson")
            rows.append({"output": output, "variant": variant, "threshold": threshold,
                         "unit": OUTPUTS[output][0], "given_as": key, "exceeding": count,
                         "cases": len(values), "probability": count / len(values),
                         "low": interval.low, "high": interval.high})
    return pd.DataFrame(rows, columns=["output", "variant", "threshold", "unit", "given_as",
                                       "exceeding", "cases", "probability", "low", "high"])


def run_uq(study: Study, evaluate: Callable[[pd.DataFrame], pd.DataFrame]) -> Propagation:
    """Draw the cases, run them through `evaluate` (cases to one column per output) and
    summarise each output."""
    cases = study.with_variants(study.values(unit_samples(study)))
    outputs = evaluate(cases).reset_index(drop=True)
    variants = study.variant_labels(cases)
    return Propagation(study, cases, outputs, statistics(study, outputs, variants),
                       exceedance(study, outputs, variants))



#: The files ``softfall uq`` writes (besides the store, :data:`STORE`).
FILES = ("statistics.csv", "exceedance.csv", "distributions.png")
STORE = "samples.zarr"


def write_uq(result: Propagation, targets: list) -> None:
    """Write :data:`FILES` to `targets` as one set (:func:`softfall.outputs.write_set`)."""
    from .outputs import write_set
    from .study_plots import uq_figure

    figure = uq_figure(result.outputs, result.study.variant_labels(result.cases),
                       thresholds(result.study))
    write_set({targets[0]: lambda p: result.statistics.to_csv(p, index=False),
               targets[1]: lambda p: result.exceedance.to_csv(p, index=False),
               targets[2]: lambda p: figure.savefig(p, dpi=110, format="png")})
