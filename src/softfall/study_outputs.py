"""What a study keeps of each case: a few numbers per case from the per-fall dataset of
:func:`softfall.batch.simulate_many`, and the evaluation of a study's cases on the engine.

The outputs (:data:`OUTPUTS`, SI units):

``sinkage_max_first`` [m]
    the deepest sinkage of fall 1 (``sinkage_max`` at fall 1);
``force_max_first`` [N]
    the largest soil force of fall 1 (``force_max`` at fall 1);
``falls`` [-]
    the number of falls the run recorded: the falls to rest where the run ended at rest; a run
    that ended at ``t_end`` or ``max_falls`` is censored there (the ``termination`` variable
    of the store says which);
``lifted_out`` [-]
    1 where the suspension pulled the wheel out of the soil after fall 1 (fall 1 has a
    lift-off time), 0 where it stayed in. A categorical output: its mean is the probability
    of lifting out, and its indices are those of the 0/1 indicator, i.e. of the variance of
    that probability over the inputs;
``rut_depth_last`` [m]
    the depth below the original surface of the wheel's deepest point in its last fall, the
    bottom of the rut it leaves: where that fall touched down (the rut of the fall before, 0
    for fall 1) plus its sinkage from touch-down to the deepest point (``sinkage_max -
    sinkage_touch``, which holds whichever surface the memory counts sinkage from). Under the
    ``wong`` memory the soil then springs back elastically from it (Eq. 7), by at most
    ``p_A / k_A``. A run that ended at ``t_end`` with the wheel still sinking: the depth it had
    reached by then;
``work_soil_total`` [J]
    the work of the soil force summed over every fall (energy the soil took);
``work_damper_total`` [J]
    the work dissipated in the suspension's damper over the run.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

if TYPE_CHECKING:
    import xarray as xr

    from .scenario import Scenario

#: Each output: (SI unit, what it is).
OUTPUTS = {
    "sinkage_max_first": ("m", "deepest sinkage of fall 1"),
    "force_max_first": ("N", "largest soil force of fall 1"),
    "falls": ("1", "number of falls recorded (falls to rest where the run ended at rest)"),
    "lifted_out": ("1", "1 where the wheel lifted out of the soil after fall 1, else 0"),
    "rut_depth_last": ("m", "depth below the original surface of the deepest point of the "
                          "last fall"),
    "work_soil_total": ("J", "work of the soil force over every fall"),
    "work_damper_total": ("J", "work dissipated in the damper over the run"),
}


def label(output: str) -> str:
    """``"name [unit]"`` of an output, ``[-]`` where it is dimensionless (an output that is not
    one of :data:`OUTPUTS`, e.g. a test function's, bare)."""
    if output not in OUTPUTS:
        return output
    unit = OUTPUTS[output][0]
    return f"{output} [{'-' if unit == '1' else unit}]"


def reduce_outputs(dataset: xr.Dataset) -> xr.Dataset:
    """The outputs of :data:`OUTPUTS` of each case of a :func:`softfall.batch.simulate_many`
    dataset (dims ``case``, ``fall``): dims ``case``, with the cases' inputs (coordinates
    ``input_*``), ``termination`` and ``error`` kept. A top-level function, so that a Dask
    worker can run it on its chunk."""
    import xarray as xr

    falls = dataset["falls"]
    last = dataset.isel(fall=(falls - 1).clip(min=0))
    before = dataset["rut_depth"].isel(fall=(falls - 2).clip(min=0)).where(falls > 1, 0.0)
    deepest = before + last["sinkage_max"] - last["sinkage_touch"]
    first = dataset.isel(fall=0)
    values = {
        "sinkage_max_first": first["sinkage_max"],
        "force_max_first": first["force_max"],
        "falls": falls.astype(float),
        "lifted_out": np.isfinite(first["liftoff_time"]).astype(float),
        "rut_depth_last": deepest,
        "work_soil_total": dataset["work_soil"].sum("fall", skipna=True),
        "work_damper_total": dataset["work_damper"],
    }
    kept = {}
    for name, value in values.items():
        unit, long_name = OUTPUTS[name]
        kept[name] = value.drop_vars("fall", errors="ignore").assign_attrs(units=unit,
                                                                            long_name=long_name)
    for name in ("termination", "error"):
        kept[name] = dataset[name]
    return xr.Dataset(kept, attrs=dataset.attrs)


def engine_evaluator(base: Scenario, *, store=None, scheduler: str = "threads",
                     resume: bool = False, overwrite: bool = False,
                     chunk_cases: int | None = None, progress: Callable[[int], object] | None = None
                     ) -> Callable[[pd.DataFrame], pd.DataFrame]:
    """A study's evaluation on the engine: cases (rows overriding `base`) to a table of the
    outputs of :data:`OUTPUTS`, one row per case, run by :func:`softfall.scaleout.run_study`
    on `scheduler` into the Zarr `store` (inputs, outputs, termination and error of every
    case; `resume` continues a stopped study there), `chunk_cases` cases a task."""
    from .scaleout import run_study

    def evaluate(cases: pd.DataFrame) -> pd.DataFrame:
        dataset = run_study(base, cases, scheduler=scheduler, store=store, resume=resume,
                            overwrite=overwrite, reduce=reduce_outputs,
                            chunk_cases=chunk_cases, progress=progress)
        return pd.DataFrame({name: dataset[name].to_numpy() for name in OUTPUTS})

    return evaluate
