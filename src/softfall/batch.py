"""Many cases at once on the fast engine: ``simulate_many`` returns a per-case, per-fall summary.

Cases are a table (DataFrame or dict of arrays) whose columns override a base scenario, named as
:data:`softfall.fast.PARAMETERS` in SI units (``drop_height``, ``suspension_damping``, ``n``,
``k_phi``, ...) or ``force_law``, ``memory``, ``soil_change`` by name. Runs in parallel over all
cores (the compiled kernel releases the GIL; a thread pool shares out chunks of cases); full
time series are not kept.
"""

import os
from concurrent.futures import ThreadPoolExecutor, as_completed

import numpy as np
import pandas as pd

from . import fast
from .errors import SoftfallInputError
from .results import FALL_COLUMNS
from .units import split_key

#: Rules for numeric case columns: name -> "positive" or "nonnegative" (others: finite).
RULES = {
    "sprung_mass": "positive", "unsprung_mass": "positive", "suspension_stiffness": "positive",
    "suspension_damping": "nonnegative", "gravity": "positive", "radius": "positive",
    "width": "positive", "drop_height": "nonnegative", "n": "positive", "cohesion": "nonnegative",
    "density": "positive", "multipass_k1": "positive", "multipass_k2": "nonnegative",
    "multipass_k3": "nonnegative", "wong_k0": "nonnegative", "wong_kuA": "nonnegative",
    "slip": "nonnegative", "t_end": "positive", "rtol": "positive", "max_falls": "positive",
}
CHOICES = {"force_law": fast.LAWS, "memory": fast.MEMORIES, "soil_change": fast.SOIL_CHANGES}
NUMERIC = tuple(name for name in fast.PARAMETERS if name not in CHOICES
                and name not in ("reece_gravity_scaling", "wide_contact_error"))


def case_matrix(base, cases: pd.DataFrame) -> np.ndarray:
    """One row of fast-engine parameters per case, checked column by column."""
    rows = np.tile(fast.parameters_of(base), (len(cases), 1))
    for column in cases.columns:
        values = cases[column].to_numpy()
        if column in CHOICES:
            allowed = CHOICES[column]
            bad = [v for v in pd.unique(values) if v not in allowed]
            if bad:
                raise SoftfallInputError(
                    f"cases.{column} = {bad[0]!r}: must be one of {', '.join(allowed)}")
            rows[:, fast.P[column]] = [allowed.index(v) for v in values]
            continue
        if column not in NUMERIC:
            allowed = ", ".join(NUMERIC + tuple(CHOICES))
            raise SoftfallInputError(f"cases column {column!r} is unknown; allowed: {allowed}")
        try:
            values = values.astype(float)
        except (TypeError, ValueError):
            raise SoftfallInputError(f"cases.{column}: must hold numbers") from None
        rule = RULES.get(column)
        bad = ~np.isfinite(values)
        if rule == "positive":
            bad |= ~(values > 0)
        elif rule == "nonnegative":
            bad |= ~(values >= 0)
        if bad.any():
            index = int(np.argmax(bad))
            allowed = {"positive": "a finite number > 0", "nonnegative": "a finite number >= 0"}
            raise SoftfallInputError(f"cases.{column}[{index}] = {float(values[index])!r}: must be "
                                     f"{allowed.get(rule, 'a finite number')}")
        rows[:, fast.P[column]] = values
    _check_rows(rows, base)
    return rows


def _check_rows(rows, base):
    column = fast.P
    stiff = rows[:, column["k_c"]] / rows[:, column["width"]] + rows[:, column["k_phi"]]
    if np.any(stiff <= 0):
        index = int(np.argmax(stiff <= 0))
        raise SoftfallInputError(f"case {index}: k_c/b + k_phi = {stiff[index]:.6g}: must be > 0")
    wong = rows[:, column["memory"]] == fast.MEMORIES.index("wong")
    if np.any(wong & np.isnan(rows[:, column["wong_k0"]] + rows[:, column["wong_kuA"]])):
        raise SoftfallInputError("memory 'wong' needs wong_k0 and wong_kuA (soil or cases)")
    changing = rows[:, column["soil_change"]] != 0
    multipass = rows[:, [column["multipass_k1"], column["multipass_k2"], column["multipass_k3"]]]
    if np.any(changing & np.isnan(multipass).any(axis=1)):
        raise SoftfallInputError("a soil change needs multipass_k1..k3 (soil or cases)")
    law = rows[:, column["soil_change"]] == fast.SOIL_CHANGES.index("density-law")
    if np.any(law) and base.soil.moduli != "density-law":
        raise SoftfallInputError("soil_change 'density-law' needs a base soil whose moduli come "
                                 "from the density law")


def available_cores() -> int:
    """Cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()


def simulate_many(base, cases, *, workers: int | None = None, chunks: int = 20, progress=None):
    """Run every case (rows of `cases` overriding `base`) on the fast engine, in parallel on
    `workers` threads (default: every available core), in `chunks` pieces of work.

    Returns an xarray Dataset with dims ``case`` and ``fall``: the per-fall quantities of
    :data:`softfall.results.FALL_COLUMNS` (units as attributes), per case the number of falls,
    the termination, error code and energy residual, and each case input as a coordinate
    ``input_<column>``. A case
    whose run stopped on an error (``error`` > 0, see ``error`` attributes) keeps what it had
    recorded. `progress`, if given, is called with the fraction done after each chunk.
    """
    import xarray as xr

    cases = pd.DataFrame(cases).reset_index(drop=True)
    rows = case_matrix(base, cases)
    count, width = len(rows), int(rows[:, fast.P["max_falls"]].max())
    nodes = np.zeros((count, 24))
    weights = np.zeros((count, 24))
    arc = rows[:, fast.P["force_law"]] == fast.LAWS.index("bekker-arc")
    for n in np.unique(rows[arc, fast.P["n"]]):
        chosen = arc & (rows[:, fast.P["n"]] == n)
        nodes[chosen], weights[chosen] = fast.quadrature(n, "bekker-arc")
    falls = np.empty((count, width, len(fast.FALL_FIELDS)))  # rows past a case's falls: NaN later
    summary = np.zeros((count, 6))
    bounds = np.linspace(0, count, min(chunks, count) + 1).astype(int)
    # the compiled kernel releases the GIL, so plain threads run chunks side by side
    with ThreadPoolExecutor(workers or available_cores()) as pool:
        running = [pool.submit(fast.simulate_rows, rows[low:high], nodes[low:high],
                               weights[low:high], falls[low:high], summary[low:high])
                   for low, high in zip(bounds[:-1], bounds[1:], strict=True)]
        for done, chunk in enumerate(as_completed(running), start=1):
            chunk.result()
            if progress:
                progress(done / len(running))
    return _dataset(cases, falls, summary, xr)


def _dataset(cases, falls, summary, xr):
    field = {name: index for index, name in enumerate(fast.FALL_FIELDS)}
    recorded = summary[:, 0].astype(int)
    in_run = np.arange(falls.shape[1])[None, :] < recorded[:, None]
    falls[~in_run] = np.nan  # (in place: a copy of each field took a quarter of a batch's time)
    values = {name: falls[:, :, index] for name, index in field.items()}
    start = values["work_soil_start"]
    end = np.where(np.arange(falls.shape[1])[None, :] + 1 < recorded[:, None],
                   np.roll(start, -1, axis=1), summary[:, 5:6])
    values["work_soil"] = np.where(in_run, end - start, np.nan)
    values["work_triangle"] = 0.5 * values["force_max"] * (values["sinkage_max"]
                                                           - values["sinkage_touch"])
    values["work_ratio"] = values["work_soil"] / values["work_triangle"]
    values["dwell_time"] = values["dwell_end"] - values["dwell_start"]
    data = {}
    for name, column in FALL_COLUMNS.items():
        if name != "fall":
            data[name] = (("case", "fall"), values[name], {"units": split_key(column)[1]})
    data["falls"] = ("case", recorded)
    data["termination"] = ("case", summary[:, 1].astype(np.int8),
                           {"flag_values": [0, 1, 2], "flag_meanings": " ".join(fast.TERMINATIONS)})
    data["error"] = ("case", summary[:, 2].astype(np.int8),
                     {"flag_values": [0, 1, 2],
                      "flag_meanings": "none sinkage_beyond_radius contact_past_45_degrees"})
    data["warnings"] = ("case", summary[:, 3].astype(np.int8),
                        {"flag_masks": [1, 2, 4], "flag_meanings":
                         "contact_past_45_degrees density_law_extrapolated unloading_line_raised"})
    data["energy_residual"] = ("case", summary[:, 4])
    coords = {"case": np.arange(len(cases)), "fall": np.arange(1, falls.shape[1] + 1)}
    for column in cases.columns:
        coords[f"input_{column}"] = ("case", cases[column].to_numpy())
    return xr.Dataset(data, coords=coords, attrs={"title": "softfall batch of cases"})
