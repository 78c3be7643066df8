"""Many cases at once on the fast engine: ``simulate_many`` returns a per-case, per-fall summary.

Cases are a table (DataFrame or dict of arrays) whose columns override a base scenario, named as
:data:`softfall.fast.PARAMETERS` in SI units (``drop_height``, ``suspension_damping``, ``n``,
``k_phi``, ...) or ``force_law``, ``memory``, ``soil_change`` by name. Runs in parallel over all
cores (the compiled kernel releases the GIL; a thread pool shares out chunks of cases); full
time series are not kept.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Hashable
from concurrent.futures import ThreadPoolExecutor, as_completed
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from . import fast
from .equations import bearing_modulus, triangle_work
from .errors import SoftfallInputError
from .results import FALL_COLUMNS, LONG_NAMES
from .rules import RULES, check_table_size
from .units import split_key

if TYPE_CHECKING:
    import xarray as xr

    from .scenario import Scenario

CHOICES = {"force_law": fast.LAWS, "memory": fast.MEMORIES, "soil_change": fast.SOIL_CHANGES}
NUMERIC = tuple(name for name in fast.PARAMETERS if name not in CHOICES
                and name not in ("reece_gravity_scaling", "wide_contact_error"))
#: Each case input: its SI unit (CF-style, ``"1"`` for dimensionless; None for a choice) and
#: what it is.
INPUTS = {
    "sprung_mass": ("kg", "sprung mass"),
    "unsprung_mass": ("kg", "unsprung mass (the wheel)"),
    "suspension_stiffness": ("N/m", "suspension stiffness"),
    "suspension_damping": ("N s/m", "suspension damping"),
    "gravity": ("m/s^2", "acceleration of gravity"),
    "radius": ("m", "wheel radius"),
    "width": ("m", "wheel width"),
    "drop_height": ("m", "drop height"),
    "n": ("1", "sinkage exponent"),
    "k_c": ("N/m^(n+1)", "Bekker cohesive modulus k_c"),
    "k_phi": ("N/m^(n+2)", "Bekker frictional modulus k_phi"),
    "cohesion": ("Pa", "cohesion of the soil"),
    "density": ("kg/m^3", "mass density of the soil"),
    "diameter_exponent": ("1", "Meirion-Griffith's diameter exponent m (Eq. 6)"),
    "multipass_k1": ("1", "Senatore-Sandu coefficient k1 (Eqs. 9-10)"),
    "multipass_k2": ("1", "Senatore-Sandu coefficient k2 (Eqs. 9-10)"),
    "multipass_k3": ("1", "Senatore-Sandu coefficient k3 (Eqs. 9-10)"),
    "wong_k0": ("N/m^3", "Wong's unloading modulus k_0 (Eq. 8)"),
    "wong_kuA": ("N/m^4", "Wong's unloading modulus k_uA (Eq. 8)"),
    "slip": ("1", "wheel slip"),
    "t_end": ("s", "end of the run"),
    "rtol": ("1", "relative tolerance of the integration"),
    "max_falls": ("1", "most falls simulated"),
    "force_law": (None, "normal-force law"),
    "memory": (None, "what the soil remembers between falls"),
    "soil_change": (None, "soil change with repeated falls"),
}
#: What each per-case summary variable of a batch is.
SUMMARY_LONG_NAMES = {"falls": "number of falls simulated", "termination": "what ended the run",
                      "error": "error that stopped the run (0: none)",
                      "warnings": "warnings of the run (bit flags)",
                      "energy_residual": "energy residual relative to the largest term",
                      "work_damper": "work dissipated in the damper over the run",
                      "case": "case number", "fall": "fall number"}


def input_attrs(name: str) -> dict:
    """CF-style attributes of case input `name`: ``units`` (where it has one) and ``long_name``."""
    unit, long_name = INPUTS[name]
    return {"long_name": long_name, **({"units": unit} if unit else {})}


def case_matrix(base, cases: pd.DataFrame, where: str = "cases") -> np.ndarray:
    """One row of fast-engine parameters per case, checked column by column (by the rules of
    :mod:`softfall.rules`, as a scenario's fields are) and as rows the engine can run; `where`
    names the cases in errors."""
    from .scenario import Scenario

    if not isinstance(base, Scenario):
        raise SoftfallInputError(f"base = {base!r}: must be a Scenario (softfall.load_scenario "
                                 "reads one)")
    rows = np.tile(fast.parameters_of(base), (len(cases), 1))
    for column in cases.columns:
        values = cases[column].to_numpy()
        if column in CHOICES:
            choices = CHOICES[column]
            bad = [v for v in _distinct(values) if not isinstance(v, str) or v not in choices]
            if bad:
                raise SoftfallInputError(
                    f"{where}.{column} = {bad[0]!r}: must be one of {', '.join(choices)}")
            rows[:, fast.P[column]] = [choices.index(v) for v in values]
            continue
        if column not in NUMERIC:
            allowed = ", ".join(NUMERIC + tuple(CHOICES))
            raise SoftfallInputError(f"{where} column {column!r} is unknown; allowed: {allowed}")
        rows[:, fast.P[column]] = RULES[column].check_array(f"{where}.{column}", values)
    _check_rows(rows, base, where)
    return rows


def _distinct(values: np.ndarray):
    """The distinct values of a column (a list or table among them: the first such)."""
    try:
        return pd.unique(values)
    except TypeError:  # (unhashable)
        return [next(v for v in values if not isinstance(v, Hashable))]


def _check_rows(rows, base, where):
    column = fast.P
    check_table_size(where, len(rows), int(rows[:, column["max_falls"]].max(initial=1)),
                     len(fast.FALL_FIELDS))
    scaled = rows[:, column["reece_gravity_scaling"]] != 0
    stiff = bearing_modulus(rows[:, column["k_c"]], rows[:, column["k_phi"]],
                            rows[:, column["width"]], rows[:, column["gravity"]], scaled)
    if not np.all(stiff > 0):
        index = int(np.argmax(~(stiff > 0)))
        under = " (k_phi times g/g_0: model.reece_gravity_scaling)" if scaled[index] else ""
        raise SoftfallInputError(f"{where}[{index}]: k_c/b + k_phi = {stiff[index]:.6g}{under}: "
                                 "must be > 0")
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
    fast.check_run_lengths(rows, lambda index: f"{where}[{index}]")


def available_cores() -> int:
    """Cores this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def simulate_many(base: Scenario, cases: pd.DataFrame | dict, *, workers: int | None = None,
                  chunk_size: int | None = None,
                  progress: Callable[[int], object] | None = None) -> xr.Dataset:
    """Run every case (rows of `cases` overriding `base`) on the fast engine, in parallel on
    `workers` threads (default: every available core), `chunk_size` cases at a time (default:
    up to 500, so that a Ctrl-C stops the batch within a fraction of a second).

    Returns an xarray Dataset with dims ``case`` and ``fall``: the per-fall quantities of
    :data:`softfall.results.FALL_COLUMNS` (units as attributes), per case the number of falls,
    the termination, error code and energy residual, and each case input as a coordinate
    ``input_<column>``. A case
    whose run stopped on an error (``error`` > 0, see ``error`` attributes) keeps what it had
    recorded. `progress`, if given, is called with the number of cases done after each chunk.
    The results do not depend on `workers` or `chunk_size`: each case runs alone.
    """
    cases = case_table(cases)
    rows = case_matrix(base, cases)
    workers, chunk_size = _count("workers", workers), _count("chunk_size", chunk_size)
    return batch_dataset(cases, *run_rows(rows, workers, chunk_size, progress))


def _count(name: str, value) -> int | None:
    """An optional count argument (None: the default), checked as a whole number >= 1."""
    return None if value is None else int(RULES["count"].check(name, value))


def case_table(cases) -> pd.DataFrame:
    """`cases` (a DataFrame, or a dict of equal-length columns) as a DataFrame numbered from
    0, its column names each once."""
    try:
        cases = pd.DataFrame(cases).reset_index(drop=True)
    except (TypeError, ValueError) as error:
        raise SoftfallInputError(f"cases: must be a table of columns ({error})") from None
    repeated = cases.columns[cases.columns.duplicated()]
    if len(repeated):
        raise SoftfallInputError(f"cases: column {repeated[0]!r} is given twice")
    return cases


def run_rows(rows, workers=None, chunk_size=None, progress=None):
    """The per-fall table and summary of checked parameter rows (see :func:`case_matrix`).

    On KeyboardInterrupt the chunks not yet started are cancelled and the running ones (a
    fraction of a second each) are let finish before it propagates.
    """
    count, width = len(rows), int(rows[:, fast.P["max_falls"]].max(initial=1))
    workers = workers or available_cores()
    chunk_size = chunk_size or int(np.clip(np.ceil(count / (8 * workers)), 1, 500))
    nodes = np.zeros((count, 24))
    weights = np.zeros((count, 24))
    arc = rows[:, fast.P["force_law"]] == fast.LAWS.index("bekker-arc")
    for n in np.unique(rows[arc, fast.P["n"]]):
        chosen = arc & (rows[:, fast.P["n"]] == n)
        nodes[chosen], weights[chosen] = fast.quadrature(n, "bekker-arc")
    falls = np.empty((count, width, len(fast.FALL_FIELDS)))  # rows past a case's falls: NaN later
    summary = np.zeros((count, len(fast.SUMMARY_FIELDS)))
    samples = np.empty((count, 0, len(fast.SAMPLE_FIELDS)))  # (none kept)
    fast.load_engine()
    # the compiled kernel releases the GIL, so plain threads run chunks side by side
    pool = ThreadPoolExecutor(workers)
    try:
        running = {pool.submit(fast.simulate_rows, rows[low:low + chunk_size],
                               nodes[low:low + chunk_size], weights[low:low + chunk_size],
                               falls[low:low + chunk_size], summary[low:low + chunk_size],
                               samples[low:low + chunk_size], *fast.workspace()):
                   min(chunk_size, count - low) for low in range(0, count, chunk_size)}
        done = 0
        for chunk in as_completed(running):
            chunk.result()
            done += running[chunk]
            if progress:
                progress(done)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    return falls, summary


def batch_dataset(cases, falls, summary):
    """The Dataset of :func:`simulate_many` from :func:`run_rows`'s table and summary."""
    import xarray as xr

    field = {name: index for index, name in enumerate(fast.FALL_FIELDS)}
    outcome = dict(zip(fast.SUMMARY_FIELDS, summary.T, strict=True))
    recorded = outcome["falls"].astype(int)
    in_run = np.arange(falls.shape[1])[None, :] < recorded[:, None]
    falls[~in_run] = np.nan  # (in place: a copy of each field took a quarter of a batch's time)
    values = {name: falls[:, :, index] for name, index in field.items()}
    start = values["work_soil_start"]
    end = np.where(np.arange(falls.shape[1])[None, :] + 1 < recorded[:, None],
                   np.roll(start, -1, axis=1), outcome["work_soil"][:, None])
    values["work_soil"] = np.where(in_run, end - start, np.nan)
    values["work_triangle"] = triangle_work(values["force_max"], values["sinkage_max"],
                                            values["sinkage_touch"])
    values["work_ratio"] = values["work_soil"] / values["work_triangle"]
    values["dwell_time"] = values["dwell_end"] - values["dwell_start"]
    data = {}
    for name, column in FALL_COLUMNS.items():
        if name != "fall":
            unit = split_key(column)[1]
            data[name] = (("case", "fall"), values[name],
                          {"units": "1" if unit == "-" else unit,
                           "long_name": LONG_NAMES[split_key(column)[0]]})
    data["falls"] = ("case", recorded)
    data["termination"] = ("case", outcome["termination"].astype(np.int8),
                           {"flag_values": [0, 1, 2], "flag_meanings": " ".join(fast.TERMINATIONS)})
    data["error"] = ("case", outcome["error"].astype(np.int8),
                     {"flag_values": list(range(len(fast.ERRORS))),
                      "flag_meanings": " ".join(fast.ERRORS)})
    data["warnings"] = ("case", outcome["flags"].astype(np.int8),
                        {"flag_masks": [1, 2, 4, 8], "flag_meanings":
                         "contact_past_45_degrees density_law_extrapolated unloading_line_raised "
                         "cut_short_sinking"})
    data["energy_residual"] = ("case", outcome["energy_residual"], {"units": "1"})
    data["work_damper"] = ("case", outcome["work_damper"], {"units": "J"})
    coords = {"case": np.arange(len(cases)), "fall": np.arange(1, falls.shape[1] + 1)}
    for column in cases.columns:
        coords[f"input_{column}"] = ("case", cases[column].to_numpy(), input_attrs(column))
    dataset = xr.Dataset(data, coords=coords, attrs={"title": "softfall batch of cases"})
    for name, long_name in SUMMARY_LONG_NAMES.items():
        dataset[name].attrs["long_name"] = long_name
    return dataset
