"""``softfall sweep``: a base scenario, axes of values or distributions, one run per case.

A sweep spec (TOML) names a base scenario and its axes; grid axes (``values`` or ``start``,
``stop``, ``num``) combine as a Cartesian product, random axes (``distribution`` ``uniform``
with ``low``, ``high``; ``normal`` with ``mean``, ``sd``; ``lognormal`` with ``mean``, ``sigma``
of the log) are drawn ``samples`` times per grid point from ``seed``. Axis names are the
fast engine's parameters in SI (see :mod:`softfall.batch`). See ``examples/sweep.toml``.
"""

import itertools
from pathlib import Path

import numpy as np
import pandas as pd

from .batch import CHOICES, NUMERIC
from .errors import SoftfallInputError
from .results import write_atomically
from .scenario import load_scenario
from .units import read_toml

DISTRIBUTIONS = {"uniform": ("low", "high"), "normal": ("mean", "sd"),
                 "lognormal": ("mean", "sigma")}


def _axis(name, spec):
    where = f"axes.{name}"
    if name not in NUMERIC and name not in CHOICES:
        raise SoftfallInputError(f"{where}: unknown axis; allowed: "
                                 f"{', '.join(NUMERIC + tuple(CHOICES))}")
    if not isinstance(spec, dict):
        raise SoftfallInputError(f"{where} = {spec!r}: must be a table (values, start/stop/num "
                                 "or distribution)")
    if "values" in spec:
        values = spec["values"]
        if not isinstance(values, list) or not values:
            raise SoftfallInputError(f"{where}.values = {values!r}: must be a non-empty list")
        return "grid", values
    if "start" in spec:
        try:
            start, stop, num = float(spec["start"]), float(spec["stop"]), int(spec["num"])
        except (KeyError, TypeError, ValueError):
            raise SoftfallInputError(f"{where}: start, stop and num (numbers) are needed") from None
        if num < 1:
            raise SoftfallInputError(f"{where}.num = {num}: must be >= 1")
        return "grid", list(np.linspace(start, stop, num))
    kind = spec.get("distribution")
    if kind not in DISTRIBUTIONS:
        raise SoftfallInputError(f"{where}.distribution = {kind!r}: must be one of "
                                 f"{', '.join(DISTRIBUTIONS)} (or give values, start/stop/num)")
    try:
        parameters = tuple(float(spec[key]) for key in DISTRIBUTIONS[kind])
    except (KeyError, TypeError, ValueError):
        raise SoftfallInputError(f"{where}: {kind} needs {' and '.join(DISTRIBUTIONS[kind])}"
                                 ) from None
    return "random", (kind, parameters)


def load_sweep(path):
    """Read a sweep spec: returns (base scenario, cases DataFrame, plot axes (x, y) or None)."""
    path = Path(path)
    spec = read_toml(path, "sweep spec")
    if "scenario" not in spec:
        raise SoftfallInputError("sweep spec: missing 'scenario' (path of the base scenario)")
    base = load_scenario(path.parent / spec["scenario"])
    axes = spec.get("axes", {})
    if not axes:
        raise SoftfallInputError("sweep spec: [axes] is empty; give at least one axis")
    parsed = {name: _axis(name, axis) for name, axis in axes.items()}
    grid = {name: values for name, (kind, values) in parsed.items() if kind == "grid"}
    random = {name: values for name, (kind, values) in parsed.items() if kind == "random"}
    samples = int(spec.get("samples", 1 if not random else 100))
    rng = np.random.default_rng(int(spec.get("seed", 0)))
    points = list(itertools.product(*grid.values())) or [()]
    frame = pd.DataFrame([dict(zip(grid, point, strict=True)) for point in points
                          for _ in range(samples)])
    for name, (kind, (a, b)) in random.items():
        draw = {"uniform": rng.uniform, "normal": rng.normal, "lognormal": rng.lognormal}[kind]
        frame[name] = draw(a, b, size=len(points) * samples)
    plot = spec.get("plot")
    if plot is not None:
        x, y = plot.get("x"), plot.get("y")
        for axis in (x, y):
            if axis not in grid:
                raise SoftfallInputError(f"plot axis {axis!r}: must be a grid axis "
                                         f"({', '.join(grid) or 'none given'})")
        plot = (x, y)
    return base, frame, plot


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


def run_sweep(path, out_dir, force=False, progress=None, before_run=None):
    """Run a sweep spec; writes ``sweep.nc`` (NetCDF) and ``heatmap.png``. Returns the dataset
    and the paths. `before_run`, if given, is called once the inputs are checked."""
    from .batch import simulate_many

    out_dir = Path(out_dir)
    targets = [out_dir / "sweep.nc", out_dir / "heatmap.png"]
    for target in targets:
        if target.exists() and not force:
            raise SoftfallInputError(f"output {str(target)!r} exists; refusing to overwrite "
                                     "(use --force)")
    base, cases, plot = load_sweep(path)
    if before_run:
        before_run()
    dataset = simulate_many(base, cases, progress=progress)
    out_dir.mkdir(parents=True, exist_ok=True)
    for column in cases.columns:  # NetCDF wants plain types for coordinates
        if cases[column].dtype == object:
            dataset[f"input_{column}"] = dataset[f"input_{column}"].astype(str)
    write_atomically(targets[0], lambda p: dataset.to_netcdf(p, engine="scipy"))
    written = [targets[0]]
    if plot is not None:
        figure = heatmap(dataset, *plot)
        write_atomically(targets[1], lambda p: figure.savefig(p, dpi=120, format="png"))
        written.append(targets[1])
    return dataset, written
