"""``softfall sensitivity``: which uncertain inputs drive each output, by SALib.

The study's inputs (:mod:`softfall.study`) are sampled in the unit hypercube by SALib
(``sobol``: Saltelli's extension of a scrambled Sobol' sequence; ``morris``: trajectories of
elementary effects on a grid of ``levels``), mapped to each input's distribution by its inverse
CDF (a Morris level ``i`` of ``L`` at the probability ``(i + 1/2) / L``, so that unbounded laws
stay finite), run on the engine, reduced to the outputs of :mod:`softfall.study_outputs`, and
analysed by SALib: first-order ``S1``, total ``ST`` and second-order ``S2`` Sobol' indices
with 95 % bootstrap intervals, or Morris's ``mu_star`` (the mean absolute change of the output
when one input moves by half of its probability range, the Morris step, in the output's unit)
with its 95 % interval, and ``sigma``, the standard deviation of those changes. Inputs must
be independent (Sobol' indices assume it): a spec with a correlation is refused.

Convergence: the indices are computed at N/2 and N (the Saltelli and Morris samples of N/2 are
the first half of those of N); an output is flagged where an interval's half-width exceeds
``max_interval`` (of the variance for Sobol', of the output's largest ``mu_star`` for Morris)
or where an index moved by more than its interval between N/2 and N.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .study import Study, load_sobol_directions
from .study_outputs import OUTPUTS

#: Confidence level of every interval.
CONFIDENCE = 0.95


def problem(study: Study) -> dict:
    """SALib's problem of a study: its inputs on the unit hypercube."""
    return {"num_vars": len(study.names), "names": study.names,
            "bounds": [[0.0, 1.0]] * len(study.names)}


def unit_samples(study: Study) -> np.ndarray:
    """SALib's sample of the study on the unit hypercube (rows: cases)."""
    from SALib.sample import morris, sobol

    if study.method == "sobol":
        load_sobol_directions()
        return sobol.sample(problem(study), study.samples,
                            calc_second_order=study.options["second_order"], seed=study.seed)
    return morris.sample(problem(study), study.samples, num_levels=study.options["levels"],
                         seed=study.seed)


def probabilities(study: Study, unit: np.ndarray) -> np.ndarray:
    """Where each unit sample sits in its input's distribution (Morris levels centred)."""
    if study.method == "morris":
        levels = study.options["levels"]
        return (np.rint(unit * (levels - 1)) + 0.5) / levels
    return unit


def rows_per_sample(study: Study) -> int:
    d = len(study.names)
    if study.method == "morris":
        return d + 1
    return 2 * d + 2 if study.options["second_order"] else d + 2


def _indices(study: Study, unit: np.ndarray, values: np.ndarray) -> list[dict]:
    """The indices of one output (values per case) as rows (index, input, other, value,
    confidence)."""
    from SALib.analyze import morris, sobol

    rows = []
    with warnings.catch_warnings():  # SALib's notes on small samples: the intervals say it
        warnings.simplefilter("ignore", RuntimeWarning)
        if study.method == "sobol":
            second = study.options["second_order"]
            # (seed + 1: SALib's Sobol' analysis takes a seed of 0 for none, and its bootstrap
            # intervals would then differ from run to run)
            found = sobol.analyze(problem(study), values, calc_second_order=second,
                                  num_resamples=study.options["resamples"],
                                  conf_level=CONFIDENCE, seed=study.seed + 1)
            for index in ("S1", "ST"):
                rows += [{"index": index, "input": name, "other": "", "value": found[index][i],
                          "confidence": found[f"{index}_conf"][i]}
                         for i, name in enumerate(study.names)]
            if second:
                rows += [{"index": "S2", "input": a, "other": b, "value": found["S2"][i, j],
                          "confidence": found["S2_conf"][i, j]}
                         for i, a in enumerate(study.names)
                         for j, b in enumerate(study.names) if j > i]
            return rows
        found = morris.analyze(problem(study), unit, values, conf_level=CONFIDENCE,
                               num_resamples=study.options["resamples"],
                               num_levels=study.options["levels"], seed=study.seed)
    # SALib divides each change of the output by the step in its grid units, p / (2 (p - 1));
    # the step is half of each input's probability range (p/2 levels of 1/p): report the
    # output's change itself
    levels = study.options["levels"]
    step = levels / (2 * (levels - 1))
    for i, name in enumerate(study.names):
        rows += [{"index": "mu_star", "input": name, "other": "",
                  "value": found["mu_star"][i] * step,
                  "confidence": found["mu_star_conf"][i] * step},
                 {"index": "sigma", "input": name, "other": "", "value": found["sigma"][i] * step,
                  "confidence": np.nan}]
    return rows


def analyse(study: Study, unit: np.ndarray, outputs: pd.DataFrame, variant: str = ""):
    """Indices of every output column of `outputs` (one row per case of `unit`), and notes on
    outputs that cannot have any (constant over the study, or missing for some case)."""
    table, notes = [], []
    for output in outputs.columns:
        values = outputs[output].to_numpy(dtype=float)
        missing = int(np.isnan(values).sum())
        where = f"{output}{f' ({variant})' if variant else ''}"
        if missing:
            notes.append(f"{where}: no indices, {missing} of {len(values)} cases have no value")
            continue
        if np.ptp(values) == 0:
            notes.append(f"{where}: no indices, the same value {values[0]:g} in every case")
            continue
        table += [{"output": output, "variant": variant, **row}
                  for row in _indices(study, unit, values)]
    return pd.DataFrame(table, columns=["output", "variant", "index", "input", "other", "value",
                                        "confidence"]), notes


def convergence(study: Study, unit: np.ndarray, outputs: pd.DataFrame, full: pd.DataFrame,
                variant: str = ""):
    """The indices at N/2 beside those at N (`full`), with the checks' flags, and one warning
    line per output that fails them."""
    half = study.samples // 2 * rows_per_sample(study)
    if study.samples < 4:
        return pd.DataFrame(), ["convergence: too few samples to compare N/2 with N"]
    earlier, _ = analyse(study, unit[:half], outputs.iloc[:half], variant)
    main = ["S1", "ST"] if study.method == "sobol" else ["mu_star"]
    keys = ["output", "variant", "index", "input", "other"]
    table = full[full["index"].isin(main)].merge(
        earlier[keys + ["value"]].rename(columns={"value": "value_half"}), on=keys, how="left")
    scale = 1.0 if study.method == "sobol" else table.groupby("output")["value"].transform("max")
    limit = study.options["max_interval"]
    table["wide"] = table["confidence"] > limit * scale
    table["moved"] = (table["value"] - table["value_half"]).abs() > table["confidence"]
    messages = []
    for output, rows in table.groupby("output", sort=False):
        where = f"{output}{f' ({variant})' if variant else ''}"
        wide, moved = rows[rows["wide"]], rows[rows["moved"]]
        if len(wide):
            worst = wide.loc[(wide["confidence"] / scale[wide.index] if study.method == "morris"
                              else wide["confidence"]).idxmax()]
            messages.append(
                f"{where}: {len(wide)} of {len(rows)} intervals wider than +-{limit:g}"
                f"{'' if study.method == 'sobol' else ' of the largest mu_star'} (widest: "
                f"{worst['index']} of {worst['input']}, +-{worst['confidence']:.3g}); "
                "raise samples")
        if len(moved):
            messages.append(f"{where}: {len(moved)} of {len(rows)} indices moved by more than "
                            "their interval from N/2 to N (not converged); raise samples")
    return table, messages


@dataclass
class Sensitivity:
    """What a sensitivity study found: the cases' inputs and outputs, the indices, the N/2
    comparison and the warnings."""

    study: Study
    cases: pd.DataFrame
    outputs: pd.DataFrame
    indices: pd.DataFrame
    convergence: pd.DataFrame
    notes: list[str]


def study_cases(study: Study) -> tuple[np.ndarray, pd.DataFrame]:
    """The unit sample and the cases to run (every variant, one after another)."""
    unit = unit_samples(study)
    return unit, study.with_variants(study.values(probabilities(study, unit)))


def run_sensitivity(study: Study, evaluate: Callable[[pd.DataFrame], pd.DataFrame]
                    ) -> Sensitivity:
    """Sample, run every case through `evaluate` (cases to one column per output, a row per
    case in order), analyse each output (and variant)."""
    unit, cases = study_cases(study)
    outputs = evaluate(cases).reset_index(drop=True)
    labels = study.variant_labels(cases)
    tables, checks, notes = [], [], []
    for number, variant in enumerate(pd.unique(labels)):
        chosen = outputs.iloc[number * len(unit):(number + 1) * len(unit)].reset_index(drop=True)
        table, missing = analyse(study, unit, chosen, variant)
        check, messages = convergence(study, unit, chosen, table, variant)
        tables.append(table)
        checks.append(check)
        notes += missing + messages
    return Sensitivity(study, cases, outputs, pd.concat(tables, ignore_index=True),
                       pd.concat(checks, ignore_index=True), notes)


def output_summary(result: Sensitivity) -> pd.DataFrame:
    """Mean, standard deviation and range of each output (per variant): for ``lifted_out``,
    the mean is the probability of lifting out."""
    frame = result.outputs.assign(variant=result.study.variant_labels(result.cases))
    long = frame.melt(id_vars="variant", var_name="output")
    table = long.groupby(["output", "variant"], sort=False)["value"].agg(
        ["mean", "std", "min", "max"]).reset_index()
    table.insert(1, "unit", [OUTPUTS[name][0] if name in OUTPUTS else "" for name in
                             table["output"]])
    return table


#: The files ``softfall sensitivity`` writes (besides the store, :data:`STORE`).
FILES = ("indices.csv", "convergence.csv", "summary.csv", "indices.png", "scatter.png")
#: The Zarr store of every case's inputs and outputs, in the output folder.
STORE = "samples.zarr"


def write_sensitivity(result: Sensitivity, targets: list) -> None:
    """Write :data:`FILES` to `targets` as one set (:func:`softfall.outputs.write_set`)."""
    from .outputs import write_set
    from .study_plots import indices_figure, scatter_figure

    bars = indices_figure(result.indices, result.study.method)
    scatter = scatter_figure(result.cases, result.outputs, result.indices, result.study.method,
                             result.study.variant_labels(result.cases))
    summary = output_summary(result)
    write_set({targets[0]: lambda p: result.indices.to_csv(p, index=False),
               targets[1]: lambda p: result.convergence.to_csv(p, index=False),
               targets[2]: lambda p: summary.to_csv(p, index=False),
               targets[3]: lambda p: bars.savefig(p, dpi=110, format="png"),
               targets[4]: lambda p: scatter.savefig(p, dpi=110, format="png")})


def ranking(result: Sensitivity) -> list[str]:
    """One line per output (and variant): its inputs by total index (Sobol') or mu_star
    (Morris), largest first, with their 95 % intervals."""
    index = "ST" if result.study.method == "sobol" else "mu_star"
    lines = []
    table = result.indices[result.indices["index"] == index]
    for (output, variant), rows in table.groupby(["output", "variant"], sort=False):
        rows = rows.sort_values("value", ascending=False)
        ranked = ", ".join(f"{row.input} {row.value:.3g}+-{row.confidence:.2g}"
                           for row in rows.itertuples())
        lines.append(f"{output}{f' ({variant})' if variant else ''}: {index} {ranked}")
    return lines
