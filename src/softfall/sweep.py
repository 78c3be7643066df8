"""``softfall sweep``: a base scenario, axes of values or distributions, one run per case.

A sweep spec (TOML) names a base scenario and its axes; grid axes (``values`` or ``start``,
``stop``, ``num``) combine as a Cartesian product, random axes (``distribution`` ``uniform``
with ``low``, ``high``; ``normal`` with ``mean``, ``sd``; ``lognormal`` with ``mean``, ``sigma``
of the log) are drawn ``samples`` times per grid point from ``seed``. Axis names are the
fast engine's parameters in SI (see :mod:`softfall.batch`). See ``examples/sweep.toml``.
"""

import itertools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from . import fast
from .batch import CHOICES, NUMERIC, batch_dataset, case_matrix, run_rows
from .errors import SoftfallInputError
from .outputs import prepare_outputs, write_set
from .rules import FINITE, NONNEGATIVE, RULES, Rule, check_table_size
from .scenario import load_scenario
from .units import read_toml

#: Each distribution's parameters and their rules (``low`` <= ``high`` is checked besides).
DISTRIBUTIONS = {"uniform": {"low": FINITE, "high": FINITE},
                 "normal": {"mean": FINITE, "sd": NONNEGATIVE},
                 "lognormal": {"mean": FINITE, "sigma": NONNEGATIVE}}
#: Most cases a sweep may hold.
MAX_CASES = 100_000_000
WHOLE = Rule(1, MAX_CASES, whole=True)


def _number(where, value, rule):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SoftfallInputError(f"{where} = {value!r}: must be a number")
    return rule.check(where, value)


def _grid_values(name, where, spec):
    if "values" in spec:
        values = spec["values"]
        if not isinstance(values, list) or not values:
            raise SoftfallInputError(f"{where}.values = {values!r}: must be a non-empty list")
        if name in CHOICES:
            return values
        return [_number(f"{where}.values[{i}]", v, RULES[name]) for i, v in enumerate(values)]
    for key in ("start", "stop", "num"):
        if key not in spec:
            raise SoftfallInputError(f"{where}: start, stop and num are needed ({key} missing)")
    start = _number(f"{where}.start", spec["start"], RULES[name])
    stop = _number(f"{where}.stop", spec["stop"], RULES[name])
    num = _number(f"{where}.num", spec["num"], WHOLE)
    return list(np.linspace(start, stop, int(num)))


def _axis(name, spec):
    """("grid", values) or ("random", (distribution, parameters)) of axis `name`."""
    where = f"axes.{name}"
    if name not in NUMERIC and name not in CHOICES:
        raise SoftfallInputError(f"{where}: unknown axis; allowed: "
                                 f"{', '.join(NUMERIC + tuple(CHOICES))}")
    if not isinstance(spec, dict):
        raise SoftfallInputError(f"{where} = {spec!r}: must be a table (values, start/stop/num "
                                 "or distribution)")
    if "values" in spec or "start" in spec:
        return "grid", _grid_values(name, where, spec)
    kind = spec.get("distribution")
    if kind not in DISTRIBUTIONS or name in CHOICES:
        raise SoftfallInputError(f"{where}.distribution = {kind!r}: must be one of "
                                 f"{', '.join(DISTRIBUTIONS)} (or give values, start/stop/num)")
    parameters = []
    for key, rule in DISTRIBUTIONS[kind].items():
        if key not in spec:
            raise SoftfallInputError(f"{where}: {kind} needs {' and '.join(DISTRIBUTIONS[kind])}")
        parameters.append(_number(f"{where}.{key}", spec[key], rule))
    if kind == "uniform" and parameters[0] > parameters[1]:
        raise SoftfallInputError(f"{where}: low = {parameters[0]:g} is above high = "
                                 f"{parameters[1]:g}")
    return "random", (kind, tuple(parameters))


def _table(spec, key, default):
    value = spec.get(key, default)
    if not isinstance(value, dict):
        raise SoftfallInputError(f"sweep spec: {key} = {value!r}: must be a table ([{key}])")
    return value


def load_sweep(path):
    """Read and check a sweep spec: returns (base scenario, cases DataFrame, plot axes (x, y) or
    None). Every value is checked by the rules of :mod:`softfall.rules` before a case is made."""
    path = Path(path)
    spec = read_toml(path, "sweep spec")
    known = {"scenario", "axes", "samples", "seed", "plot"}
    for key in spec:
        if key not in known:
            raise SoftfallInputError(f"sweep spec: unknown field {key!r}; allowed: "
                                     f"{', '.join(sorted(known))}")
    scenario = spec.get("scenario")
    if not isinstance(scenario, str):
        raise SoftfallInputError(f"sweep spec: scenario = {scenario!r}: must be the path of the "
                                 "base scenario (a string)")
    base = load_scenario(path.parent / scenario)
    axes = _table(spec, "axes", {})
    if not axes:
        raise SoftfallInputError("sweep spec: [axes] is empty; give at least one axis")
    parsed = {name: _axis(name, axis) for name, axis in axes.items()}
    grid = {name: values for name, (kind, values) in parsed.items() if kind == "grid"}
    random = {name: values for name, (kind, values) in parsed.items() if kind == "random"}
    samples = int(_number("sweep spec: samples", spec.get("samples", 100 if random else 1),
                          WHOLE))
    seed = int(_number("sweep spec: seed", spec.get("seed", 0), RULES["seed"]))
    count = math.prod(len(values) for values in grid.values()) * samples
    if count > MAX_CASES:
        raise SoftfallInputError(f"sweep spec: {count:.3g} cases; at most {MAX_CASES:.3g}")
    falls = int(max([base.run.max_falls] + grid.get("max_falls", [])))
    check_table_size("sweep spec", count, falls, len(fast.FALL_FIELDS))
    rng = np.random.default_rng(seed)
    points = list(itertools.product(*grid.values())) or [()]
    frame = pd.DataFrame([dict(zip(grid, point, strict=True)) for point in points
                          for _ in range(samples)])
    for name, (kind, (a, b)) in random.items():
        draw = {"uniform": rng.uniform, "normal": rng.normal, "lognormal": rng.lognormal}[kind]
        frame[name] = draw(a, b, size=len(points) * samples)
    return base, frame, _plot_axes(_table(spec, "plot", {"x": None}) if "plot" in spec else None,
                                   grid)


def _plot_axes(plot, grid):
    if plot is None:
        return None
    for key in plot:
        if key not in ("x", "y"):
            raise SoftfallInputError(f"plot: unknown field {key!r}; allowed: x, y")
    axes = plot.get("x"), plot.get("y")
    numeric = [name for name in grid if name not in CHOICES]
    for key, axis in zip("xy", axes, strict=True):
        if axis not in numeric:
            raise SoftfallInputError(f"plot.{key} = {axis!r}: must be a numeric grid axis "
                                     f"({', '.join(numeric) or 'none given'})")
    if axes[0] == axes[1]:
        raise SoftfallInputError(f"plot: x and y are both {axes[0]!r}; give two grid axes")
    return axes


def heatmap(dataset, x, y):
    """Max sinkage of the first fall and the number of falls over two grid axes (mean over the
    other axes)."""
    from matplotlib.figure import Figure

    frame = pd.DataFrame({x: dataset[f"input_{x}"].values, y: dataset[f"input_{y}"].values,
                          "sinkage": dataset["sinkage_max"].isel(fall=0).values * 1e3,
                          "falls": dataset["falls"].values})
    figure = Figure(figsize=(11, 4.2), layout="constrained")
    for axes, (value, label) in zip(figure.subplots(ncols=2),
                                    (("sinkage", "max sinkage of fall 1 [mm]"),
                                     ("falls", "number of falls [-]")), strict=True):
        table = frame.pivot_table(index=y, columns=x, values=value, aggfunc="mean")
        image = axes.pcolormesh(table.columns, table.index, table.to_numpy(), shading="auto")
        axes.set(xlabel=x, ylabel=y, title=label)
        figure.colorbar(image, ax=axes)
    return figure


@dataclass(frozen=True)
class SweepPlan:
    """A checked sweep, ready to run: its cases, their engine rows and where they go."""

    base: object
    cases: pd.DataFrame
    rows: np.ndarray
    plot: tuple | None
    targets: list


def plan_sweep(path, out_dir, force=False) -> SweepPlan:
    """Check everything a sweep needs before any work: its spec, every case, the outputs."""
    base, cases, plot = load_sweep(path)
    rows = case_matrix(base, cases, where="sweep case")
    names = ["sweep.nc"] + (["heatmap.png"] if plot is not None else [])
    return SweepPlan(base, cases, rows, plot, prepare_outputs(out_dir, names, force))


def run_sweep(plan: SweepPlan, progress=None):
    """Run a planned sweep; writes ``sweep.nc`` (NetCDF) and, with a plot, ``heatmap.png``, as
    one set (:func:`softfall.outputs.write_set`). Returns the dataset. `progress`, if given, is
    called with the number of cases done."""
    dataset = batch_dataset(plan.cases, *run_rows(plan.rows, progress=progress))
    for column in plan.cases.columns:  # NetCDF wants plain types for coordinates
        if plan.cases[column].dtype == object:
            dataset[f"input_{column}"] = dataset[f"input_{column}"].astype(str)
    writers = {plan.targets[0]: lambda p: dataset.to_netcdf(p, engine="scipy")}
    if plan.plot is not None:
        figure = heatmap(dataset, *plan.plot)
        writers[plan.targets[1]] = lambda p: figure.savefig(p, dpi=120, format="png")
    plan.targets[0].parent.mkdir(parents=True, exist_ok=True)
    write_set(writers)
    return dataset
