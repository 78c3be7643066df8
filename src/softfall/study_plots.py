"""Figures of sensitivity and uq studies: indices with their intervals, outputs against their
top inputs, histograms and ECDFs of the outputs."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from .study_outputs import OUTPUTS, label

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: Inputs shown against each output in the scatter figure.
TOP_INPUTS = 3


def _input_label(name: str) -> str:
    from .batch import INPUTS

    unit = INPUTS.get(name, ("", ""))[0]
    return f"{name} [{'-' if unit == '1' else unit}]" if unit else name


def _grid(rows: int, columns: int, width: float, height: float):
    from matplotlib.figure import Figure

    figure = Figure(figsize=(width * columns, height * rows), layout="constrained")
    axes = np.atleast_2d(figure.subplots(rows, columns, squeeze=False))
    return figure, axes


def indices_figure(indices: pd.DataFrame, method: str) -> Figure:
    """A bar chart per output: S1 and ST of each input with their 95 % intervals (Sobol'), or
    mu_star with its interval (Morris), the variants side by side."""
    shown = ["S1", "ST"] if method == "sobol" else ["mu_star"]
    outputs = list(dict.fromkeys(indices["output"]))
    series = [(variant, index) for variant in dict.fromkeys(indices["variant"])
              for index in shown]
    columns = min(3, max(1, len(outputs)))
    figure, axes = _grid(-(-len(outputs) // columns), columns, 4.6, 3.2)
    for axis in axes.flat[len(outputs):]:
        axis.set_visible(False)
    for axis, output in zip(axes.flat, outputs, strict=False):
        rows = indices[indices["output"] == output]
        names = list(dict.fromkeys(rows["input"]))
        width = 0.8 / len(series)
        for number, (variant, index) in enumerate(series):
            chosen = rows[(rows["index"] == index) & (rows["variant"] == variant)]
            chosen = chosen.set_index("input").reindex(names)
            axis.bar(np.arange(len(names)) + (number - (len(series) - 1) / 2) * width,
                     chosen["value"], width, yerr=chosen["confidence"], capsize=2,
                     label=f"{index} {variant.split('=')[-1]}".strip())
        axis.set_xticks(np.arange(len(names)), names, rotation=30, ha="right", fontsize=8)
        unit = "[-]" if method == "sobol" else label(output).removeprefix(output).strip()
        axis.set(title=output, ylabel=f"{'index' if method == 'sobol' else 'mu_star'} {unit}")
        axis.axhline(0, color="k", lw=0.5)
        axis.legend(fontsize=7)
    variants = ", ".join(v for v in dict.fromkeys(indices["variant"]) if v)
    figure.suptitle("sensitivity indices with 95 % bootstrap intervals"
                    + (f" ({variants})" if variants else ""), fontsize=10)
    return figure


def total_index_map(indices: pd.DataFrame) -> Figure:
    """One panel: the total Sobol' index of each input (columns) for each output (rows), its
    value and 95 % interval written in the cell."""
    from matplotlib.figure import Figure

    total = indices[indices["index"] == "ST"]
    value = total.pivot(index="output", columns="input", values="value")
    value = value.reindex(index=list(dict.fromkeys(total["output"])),
                          columns=list(dict.fromkeys(total["input"])))
    confidence = total.pivot(index="output", columns="input", values="confidence").reindex(
        index=value.index, columns=value.columns)
    figure = Figure(figsize=(1.3 * len(value.columns) + 3, 0.6 * len(value) + 1.6),
                    layout="constrained")
    axis = figure.subplots()
    image = axis.imshow(value.clip(0, 1).to_numpy(), vmin=0, vmax=1, cmap="Blues",
                        aspect="auto")
    for (row, column), number in np.ndenumerate(value.to_numpy()):
        axis.text(column, row, f"{number:.2f}\n+-{confidence.iat[row, column]:.2f}",
                  ha="center", va="center", fontsize=7,
                  color="w" if number > 0.6 else "k")
    axis.set_xticks(range(len(value.columns)), value.columns, rotation=30, ha="right")
    axis.set_yticks(range(len(value)), value.index)
    figure.colorbar(image, ax=axis, label="total index ST [-]")
    axis.set_title("total Sobol' index of each input, per output (95 % interval)", fontsize=9)
    return figure


def top_inputs(indices: pd.DataFrame, output: str, method: str) -> list[str]:
    """The inputs with the largest total index (Sobol') or mu_star (Morris) of an output."""
    index = "ST" if method == "sobol" else "mu_star"
    rows = indices[(indices["output"] == output) & (indices["index"] == index)]
    return list(rows.groupby("input")["value"].max().sort_values(ascending=False)
                .index[:TOP_INPUTS])


def scatter_figure(cases: pd.DataFrame, outputs: pd.DataFrame, indices: pd.DataFrame,
                   method: str, variants: pd.Series) -> Figure:
    """Each output (a row of panels) against its top inputs (up to :data:`TOP_INPUTS`),
    coloured by variant."""
    shown = list(dict.fromkeys(indices["output"]))
    figure, axes = _grid(max(1, len(shown)), TOP_INPUTS, 3.4, 2.6)
    for row, output in zip(axes, shown, strict=False):
        names = top_inputs(indices, output, method)
        for axis in row[len(names):]:
            axis.set_visible(False)
        for axis, name in zip(row, names, strict=False):
            for variant in pd.unique(variants):
                chosen = (variants == variant).to_numpy()
                axis.plot(cases[name][chosen], outputs[output][chosen], ".", ms=2, alpha=0.5,
                          label=variant or None)
            axis.set(xlabel=_input_label(name), ylabel=label(output))
            if variants.iloc[0]:
                axis.legend(fontsize=6, markerscale=4)
    figure.suptitle("each output against its most influential inputs", fontsize=10)
    return figure


def uq_figure(outputs: pd.DataFrame, variants: pd.Series, thresholds) -> Figure:
    """Per output: its histogram (top) and empirical CDF (bottom), per variant; thresholds of
    ``exceed`` marked."""
    names = [name for name in outputs.columns if name in OUTPUTS]
    figure, axes = _grid(2, len(names), 3.2, 2.6)
    for column, output in enumerate(names):
        top, bottom = axes[0, column], axes[1, column]
        for variant in pd.unique(variants):
            values = outputs[output][(variants == variant).to_numpy()].dropna().to_numpy()
            top.hist(values, bins=40, histtype="step", density=True, label=variant or None)
            ordered = np.sort(values)
            bottom.step(ordered, np.arange(1, len(ordered) + 1) / len(ordered), where="post",
                        label=variant or None)
        for name, threshold, key in thresholds:
            if name == output:
                for axis in (top, bottom):
                    axis.axvline(threshold, color="r", lw=0.8, ls="--")
                bottom.annotate(f"exceed {key}", (threshold, 0.05), fontsize=6, color="r")
        top.set(title=output, ylabel="density")
        bottom.set(xlabel=label(output), ylabel="ECDF")
        if variants.iloc[0]:
            top.legend(fontsize=6)
    figure.suptitle("distribution of each output", fontsize=10)
    return figure
