"""``softfall sweep``: a base scenario, axes of values or distributions, one run per case.

A sweep spec (TOML) names a base scenario and its axes; grid axes (``values`` or ``start``,
``stop``, ``num``) combine as a Cartesian product, random axes (``distribution`` ``uniform``
with ``low``, ``high``; ``normal`` with ``mean``, ``sd``; ``lognormal`` with ``mean``, ``sigma``
of the log) are drawn ``samples`` times per grid point from ``seed``. Axis names are the
fast engine's parameters in SI (see :mod:`softfall.batch`). See ``examples/sweep.toml``.
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from . import fast
from .batch import CHOICES, INPUTS, NUMERIC, case_matrix, input_attrs
from .errors import SoftfallInputError
from .outputs import interrupts_held, prepare_outputs, write_set
from .rules import FINITE, MAX_CASES, NONNEGATIVE, RULES, Rule, check_table_size
from .scaleout import check_store
from .scenario import Scenario, spec_base
from .units import read_text, read_toml

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

#: Each distribution's parameters and their rules (``low`` <= ``high`` is checked besides).
DISTRIBUTIONS = {"uniform": {"low": FINITE, "high": FINITE},
                 "normal": {"mean": FINITE, "sd": NONNEGATIVE},
                 "lognormal": {"mean": FINITE, "sigma": NONNEGATIVE}}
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
            for i, value in enumerate(values):
                if not isinstance(value, str) or value not in CHOICES[name]:
                    raise SoftfallInputError(f"{where}.values[{i}] = {value!r}: must be one of "
                                             f"{', '.join(CHOICES[name])}")
            return values
        return [_number(f"{where}.values[{i}]", v, RULES[name]) for i, v in enumerate(values)]
    if name in CHOICES:
        raise SoftfallInputError(f"{where}: a choice takes values = [...], not start/stop/num")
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
        form = {"values"} if "values" in spec else {"start", "stop", "num"}
        _known_keys(where, spec, form)
        return "grid", _grid_values(name, where, spec)
    kind = spec.get("distribution")
    if not isinstance(kind, str) or kind not in DISTRIBUTIONS or name in CHOICES:
        raise SoftfallInputError(f"{where}.distribution = {kind!r}: must be one of "
                                 f"{', '.join(DISTRIBUTIONS)} (or give values, start/stop/num)")
    _known_keys(where, spec, {"distribution", *DISTRIBUTIONS[kind]})
    parameters = []
    for key, rule in DISTRIBUTIONS[kind].items():
        if key not in spec:
            raise SoftfallInputError(f"{where}: {kind} needs {' and '.join(DISTRIBUTIONS[kind])}")
        parameters.append(_number(f"{where}.{key}", spec[key], rule))
    if kind == "uniform" and parameters[0] > parameters[1]:
        raise SoftfallInputError(f"{where}: low = {parameters[0]:g} is above high = "
                                 f"{parameters[1]:g}")
    if kind == "uniform" and not math.isfinite(parameters[1] - parameters[0]):
        raise SoftfallInputError(f"{where}: high - low = {parameters[1]:g} - {parameters[0]:g} "
                                 "must be a finite number")
    return "random", (kind, tuple(parameters))


def _known_keys(where, spec, allowed):
    """Refuse a key of an axis's table that its form (`allowed`) does not take."""
    for key in spec:
        if key not in allowed:
            raise SoftfallInputError(f"{where}: unknown field {key!r} here; this axis takes "
                                     f"{', '.join(sorted(allowed))}")


def _table(spec, key, default):
    value = spec.get(key, default)
    if not isinstance(value, dict):
        raise SoftfallInputError(f"sweep spec: {key} = {value!r}: must be a table ([{key}])")
    return value


@dataclass(frozen=True)
class Sweep:
    """A read and checked sweep spec.

    Attributes
    ----------
    base : the base scenario
    cases : one row per case, grid points in the order of ``itertools.product`` over `grid`,
        each repeated `samples` times (the random axes' draws)
    plot : the heatmap's axes (x, y), or None
    grid : each grid axis and its values, in the spec's order
    samples : cases per grid point
    text : the spec's text, as read
    """

    base: Scenario
    cases: pd.DataFrame
    plot: tuple[str, str] | None
    grid: dict[str, list]
    samples: int
    text: str


def load_sweep(path):
    """Read and check a sweep spec: returns (base scenario, cases DataFrame, plot axes (x, y) or
    None); :func:`read_sweep` gives the rest of what the spec says."""
    sweep = read_sweep(path)
    return sweep.base, sweep.cases, sweep.plot


def read_sweep(path: str | os.PathLike) -> Sweep:
    """Read and check a sweep spec (see :class:`Sweep`). Every value is checked by the rules of
    :mod:`softfall.rules` before a case is made."""
    path = Path(path)
    text = read_text(path, "sweep spec")
    spec = read_toml(path, "sweep spec")
    base = spec_base(spec, path, "sweep spec", {"scenario", "axes", "samples", "seed", "plot"})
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
        draw = getattr(rng, kind)  # uniform(low, high), normal(mean, sd), lognormal(mean, sigma)
        frame[name] = draw(a, b, size=len(points) * samples)
    plot = _plot_axes(_table(spec, "plot", {"x": None}) if "plot" in spec else None, grid)
    return Sweep(base, frame, plot, grid, samples, text)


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


def _label(axis: str) -> str:
    """``"name [unit]"`` of a grid axis, ``[-]`` if it is dimensionless (CF's ``"1"``)."""
    unit = INPUTS[axis][0]
    return f"{axis} [{'-' if unit == '1' else unit}]" if unit else axis


def _falls_panel(figure, axes, dataset, x, y, other):
    """Number of falls over (x, y): whole counts on a discrete colour bar; cells where a case
    ended at ``max_falls`` (capped: more falls would have followed) marked."""
    from matplotlib import colormaps
    from matplotlib.colors import BoundaryNorm

    falls = dataset["falls"]
    if other:
        falls = falls.quantile(0.5, dim=other, method="lower").drop_vars("quantile")
    falls = falls.transpose(y, x).to_numpy().astype(int)
    low, high = int(falls.min()), int(falls.max())
    bounds = np.arange(low - 0.5, high + 1.5)
    colours = colormaps["viridis"].resampled(len(bounds) - 1)
    image = axes.pcolormesh(dataset[x], dataset[y], falls, shading="auto", cmap=colours,
                            norm=BoundaryNorm(bounds, colours.N))
    ticks = np.unique(np.linspace(low, high, min(high - low + 1, 11)).round())
    figure.colorbar(image, ax=axes, ticks=ticks, label="falls [-]")
    capped = (dataset["termination"] == fast.TERMINATIONS.index("max_falls"))
    capped = (capped.any(other) if other else capped).transpose(y, x).to_numpy()
    xs, ys = np.meshgrid(dataset[x], dataset[y])
    if capped.any():
        axes.plot(xs[capped], ys[capped], "x", color="w", ms=4, ls="none",
                  label="capped: a case ended at max_falls")
        axes.legend(fontsize=8, loc="upper right")
    summary = "over the other axes: lower median; " if other else ""
    cap = dataset.attrs.get("max_falls")
    axes.set(xlabel=_label(x), ylabel=_label(y),
             title=f"number of falls ({summary}{int(capped.sum())} of {capped.size} cells "
                   f"capped at max_falls{f' = {cap}' if cap else ''})")


def heatmap(dataset: xr.Dataset, x: str, y: str) -> Figure:
    """Max sinkage of the first fall (mean over the other axes) and the number of falls over two
    grid axes of a sweep's Dataset (see :func:`grid_dataset`)."""
    from matplotlib.figure import Figure

    dataset = dataset.sortby([x, y])  # cells drawn in increasing order, whatever the spec's
    other = [dim for dim in dataset["falls"].dims if dim not in (x, y)]
    sinkage = dataset["sinkage_max"].isel(fall=0) * 1e3
    sinkage = (sinkage.mean(other) if other else sinkage).transpose(y, x)
    figure = Figure(figsize=(12, 4.6), layout="constrained")
    left, right = figure.subplots(ncols=2)
    image = left.pcolormesh(dataset[x], dataset[y], sinkage.to_numpy(), shading="auto")
    figure.colorbar(image, ax=left, label="sinkage [mm]")
    left.set(xlabel=_label(x), ylabel=_label(y),
             title="max sinkage of fall 1" + (" (mean over the other axes)" if other else ""))
    _falls_panel(figure, right, dataset, x, y, other)
    return figure


def grid_dataset(flat: xr.Dataset, sweep: Sweep) -> xr.Dataset:
    """The Dataset of a sweep on its grid: the flat ``case`` dimension of
    :func:`softfall.batch.simulate_many` reshaped into one dimension per grid axis (its values
    the coordinate, with units) and ``sample`` for the draws of the random axes (kept only
    where there are several), with the spec's text, the base scenario and softfall's version
    as attributes."""
    import json
    from dataclasses import asdict

    import xarray as xr

    from . import __version__

    dims = [*sweep.grid, "sample"]
    shape = [*(len(values) for values in sweep.grid.values()), sweep.samples]
    variables: dict[str, object] = {}
    coords: dict[str, object] = {}
    for key, variable in flat.variables.items():
        name = str(key)
        if name == "case" or name in [f"input_{axis}" for axis in sweep.grid]:
            continue
        target = coords if name in flat.coords else variables
        if variable.dims[:1] != ("case",):
            target[name] = variable
            continue
        cells = variable.to_numpy().reshape(*shape, *variable.shape[1:])
        target[name] = xr.Variable((*dims, *variable.dims[1:]), cells, variable.attrs)
    for axis, values in sweep.grid.items():
        coords[axis] = (axis, np.asarray(values), input_attrs(axis))
    coords["sample"] = ("sample", np.arange(sweep.samples), {"long_name": "draw of the "
                                                             "random axes"})
    dataset = xr.Dataset(variables, coords=coords)
    if sweep.samples == 1:
        dataset = dataset.squeeze("sample", drop=True)
    dataset.attrs.update(
        title=f"softfall sweep of {sweep.base.name}", Conventions="CF-1.8",
        source=f"softfall {__version__}", softfall_version=__version__, spec=sweep.text,
        **({} if "max_falls" in sweep.cases else {"max_falls": sweep.base.run.max_falls}),
        scenario=json.dumps(asdict(sweep.base), default=str))
    return dataset


@dataclass(frozen=True)
class SweepPlan:
    """A checked sweep, ready to run: its cases, their engine rows and where they go (the
    files of the set, and the Zarr store the cases stream into)."""

    sweep: Sweep
    rows: np.ndarray
    targets: list[Path]
    store: Path | None = None
    resume: bool = False
    force: bool = False

    @property
    def cases(self) -> pd.DataFrame:
        return self.sweep.cases


#: The store of a sweep's cases, in its output folder.
STORE_NAME = "sweep.zarr"


def plan_sweep(path: str | os.PathLike, out_dir: str | os.PathLike, force: bool = False,
               resume: bool = False) -> SweepPlan:
    """Check everything a sweep needs before any work: its spec, every case, the outputs (with
    `resume`, the store of a stopped sweep is continued and the set rewritten from it)."""
    sweep = read_sweep(path)
    rows = case_matrix(sweep.base, sweep.cases, where="sweep case")
    names = ["sweep.nc"] + (["heatmap.png"] if sweep.plot is not None else [])
    store = check_store(Path(out_dir) / STORE_NAME, force=force, resume=resume)
    # a resumed sweep rewrites its own set; with no store to resume, it is a new sweep
    targets = prepare_outputs(out_dir, names, force or (resume and store.exists()))
    return SweepPlan(sweep, rows, targets, store, resume, force)


def run_sweep(plan: SweepPlan, progress: Callable[[int], object] | None = None,
              scheduler: str = "threads", chunk_cases: int | None = None) -> xr.Dataset:
    """Run a planned sweep on `scheduler` (see :func:`softfall.scaleout.run_study`), its cases
    streaming into ``sweep.zarr`` (flat: one ``case`` dimension); then writes ``sweep.nc``
    (NetCDF, see :func:`grid_dataset`) and, with a plot, ``heatmap.png``, as one set
    (:func:`softfall.outputs.write_set`). Returns the dataset. `progress`, if given, is called
    with the number of cases done."""
    from .scaleout import run_study

    flat = run_study(plan.sweep.base, plan.cases, scheduler=scheduler, store=plan.store,
                     resume=plan.resume, overwrite=plan.force, chunk_cases=chunk_cases,
                     progress=progress)
    with interrupts_held():
        flat = flat.load()
    for variable in flat.variables.values():
        variable.encoding = {}  # the store's (chunks, compressor) are not NetCDF's
    flat.attrs = {}
    dataset = grid_dataset(flat, plan.sweep)
    writers: dict[Path, Callable[[Path], object]] = {
        plan.targets[0]: lambda p: dataset.to_netcdf(p, engine="scipy")}
    if plan.sweep.plot is not None:
        figure = heatmap(dataset, *plan.sweep.plot)
        writers[plan.targets[1]] = lambda p: figure.savefig(p, dpi=120, format="png")
    write_set(writers)
    return dataset
