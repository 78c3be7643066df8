"""The result of a simulation: per-fall table, time series and energy audit, with units.

Columns are named ``"quantity [unit]"``. ``to_xarray`` gives one self-describing Dataset (dims
``fall`` and ``time``, CF-style ``units`` and ``long_name`` attributes); ``save`` writes CSV
files and a NetCDF file, atomically, and refuses to overwrite existing files unless asked;
:func:`load_result` reads a saved result back. In a notebook a result shows itself as a short
summary and draws itself through ``result.plot``.
"""

from __future__ import annotations

import html
import json
import math
import os
from dataclasses import asdict
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING
from warnings import warn

import numpy as np
import pandas as pd

from .equations import DENSITY_LAW_RANGE, triangle_work
from .errors import ContactAngleWarning, ExtrapolationWarning, SoftfallInputError
from .outputs import prepare_outputs, write_set
from .units import split_key
from .wheel_force import TRIANGULAR_LAWS, TRIANGULAR_VALID_ANGLE, contact_half_angle

if TYPE_CHECKING:
    import xarray as xr

    from .result_plots import ResultPlots
    from .scenario import Scenario

#: Stage codes of the engines and their names in the time series (docs/model.md, the three stages,
#: and Wong's elastic line).
STAGES = {1: "sinkage", 2: "dwell", 3: "pull-out", 4: "elastic"}
#: The files :meth:`SimulationResult.save` writes.
RESULT_FILES = ("falls.csv", "timeseries.csv", "energy.csv", "result.nc")

FALL_COLUMNS = {
    "fall": "fall",
    "touch_time": "touch_time [s]",
    "wheel_speed_touch": "wheel_speed_touch [m/s]",
    "body_speed_touch": "body_speed_touch [m/s]",
    "sinkage_touch": "sinkage_touch [m]",
    "sinkage_max": "sinkage_max [m]",
    "sinkage_max_time": "sinkage_max_time [s]",
    "force_max": "force_max [N]",
    "work_soil": "work_soil [J]",
    "work_triangle": "work_triangle [J]",
    "work_ratio": "work_exact_over_triangle [-]",
    "impact_loss": "impact_loss [J]",
    "dwell_start": "dwell_start [s]",
    "dwell_end": "dwell_end [s]",
    "dwell_time": "dwell_time [s]",
    "liftoff_time": "liftoff_time [s]",
    "flight_apex": "flight_apex [m]",
    "flight_apex_time": "flight_apex_time [s]",
    "rut_depth": "rut_depth [m]",
    "k_z": "k_z [N/m^(n+1/2)]",
    "unit_weight": "unit_weight [N/m^3]",
    "cohesion": "cohesion [Pa]",
    "density": "density [kg/m^3]",
    "k_c": "k_c [N/m^(n+1)]",
    "k_phi": "k_phi [N/m^(n+2)]",
}

#: What each column of the three tables is, for ``long_name`` attributes (by variable name).
LONG_NAMES = {
    "fall": "fall number",
    "touch_time": "time of touch-down",
    "wheel_speed_touch": "wheel speed at touch-down, downward",
    "body_speed_touch": "sprung-mass speed at touch-down, downward",
    "sinkage_touch": "sinkage at touch-down",
    "sinkage_max": "deepest sinkage of the fall",
    "sinkage_max_time": "time of the deepest sinkage",
    "force_max": "largest soil force of the fall",
    "work_soil": "work of the soil force over the fall",
    "work_triangle": "work of the soil force as the triangle of Eq. 32",
    "work_exact_over_triangle": "work of the soil force over the triangle of Eq. 32",
    "impact_loss": "energy lost at touch-down",
    "dwell_start": "start of the dwell stage",
    "dwell_end": "end of the dwell stage",
    "dwell_time": "duration of the dwell stage",
    "liftoff_time": "time of lift-off",
    "flight_apex": "highest point of the flight after lift-off, downward",
    "flight_apex_time": "time of the flight's highest point",
    "rut_depth": "depth of the rut below the original surface",
    "k_z": "normal-force coefficient k_z of Eq. 23",
    "unit_weight": "unit weight of the soil",
    "cohesion": "cohesion of the soil",
    "density": "mass density of the soil",
    "k_c": "Bekker cohesive modulus k_c",
    "k_phi": "Bekker frictional modulus k_phi",
    "time": "time since first contact",
    "z_s": "sprung-mass displacement, downward",
    "z_us": "wheel displacement, downward",
    "v_s": "sprung-mass velocity, downward",
    "v_us": "wheel velocity, downward",
    "soil_force": "soil force on the wheel (the reaction holding it in dwell)",
    "sinkage": "sinkage below the surface the soil memory counts from (0 in flight)",
    "stage": "stage of the fall",
    "fall_of_sample": "fall number of the sample",
    "kinetic": "kinetic energy of both masses",
    "spring": "energy stored in the suspension spring",
    "gravity": "gravitational potential energy",
    "soil_work": "work done on the soil since first contact",
    "damper_work": "work dissipated in the damper since first contact",
    "impact_loss_cumulative": "energy lost at touch-downs since first contact",
    "total": "sum of the energy terms",
    "residual": "energy residual relative to the largest term",
}
#: The tables of a result and the dimension of each in :meth:`SimulationResult.to_xarray`.
TABLES = {"falls": "fall", "timeseries": "time", "energy": "time"}
#: Rows of the per-fall table shown by ``repr`` and ``_repr_html_``, and its columns.
SHOWN_FALLS = 3
SUMMARY_COLUMNS = ("fall", "touch_time [s]", "wheel_speed_touch [m/s]", "sinkage_max [m]",
                   "force_max [N]", "work_soil [J]", "dwell_time [s]", "flight_apex [m]")


class SimulationResult:
    """What one simulation found.

    The three tables of a result that :func:`softfall.simulate` returns are built from the
    engine's arrays when first read (then kept), so that a loop over ``simulate`` pays only for
    the tables it reads; its warnings are known, and raised, at once.

    Attributes
    ----------
    falls : one row per fall (see :data:`FALL_COLUMNS`); sinkages are counted as the soil
        memory counts them (docs/model.md), ``rut_depth`` from the original surface
    timeseries : time, displacements and velocities of both masses, soil force (the reaction
        holding the wheel during dwell), sinkage (0 in flight), stage and fall number
    energy : the energy audit at every sample (docs/model.md, "Work and energy")
    termination : ``"t_end"``, ``"max_falls"`` or ``"rest"``
    energy_residual : largest ``|E(t) - E(0)|`` over the run relative to the largest term
    warnings : what the run warned of, one message each
    engine : ``"fast"`` or ``"reference"``, the engine that ran it
    """

    _records: EngineRecords

    def __init__(self, scenario: Scenario, falls: pd.DataFrame, timeseries: pd.DataFrame,
                 energy: pd.DataFrame, termination: str, energy_residual: float,
                 warnings: list | None = None, engine: str = "fast"):
        self.scenario, self.termination, self.engine = scenario, termination, engine
        self.warnings = list(warnings or [])
        # given tables take the place of those cached_property would build from records
        self.__dict__.update(falls=falls, timeseries=timeseries, energy=energy,
                             energy_residual=energy_residual)

    @classmethod
    def _of_records(cls, records: EngineRecords, termination: str, warnings: list,
                    engine: str) -> SimulationResult:
        """A result whose tables are built from `records` when first read."""
        result = cls.__new__(cls)
        result.scenario, result.termination, result.engine = records.scenario, termination, engine
        result.warnings, result._records = warnings, records
        return result

    @cached_property
    def falls(self) -> pd.DataFrame:
        return self._records.falls_table()

    @cached_property
    def timeseries(self) -> pd.DataFrame:
        return self._records.timeseries_table()

    @cached_property
    def energy(self) -> pd.DataFrame:
        return self._records.energy_table()

    @cached_property
    def energy_residual(self) -> float:
        return self._records.energy_residual

    @property
    def plot(self) -> ResultPlots:
        """Figures of this result, as pandas' ``DataFrame.plot``: ``result.plot.displacements()``,
        ``.force_time()``, ``.force_sinkage()``, ``.energy()``, each returning a matplotlib Axes
        (see :mod:`softfall.result_plots`)."""
        from .result_plots import ResultPlots

        return ResultPlots(self)

    def _summary(self) -> str:
        return (f"SimulationResult of {self.scenario.name!r}: engine {self.engine}, "
                f"{len(self.falls)} falls, ended by {self.termination}, energy residual "
                f"{self.energy_residual:.2e}, {len(self.warnings)} warning(s)")

    def _first_falls(self) -> pd.DataFrame:
        return self.falls[list(SUMMARY_COLUMNS)].head(SHOWN_FALLS)

    def __repr__(self) -> str:
        more = len(self.falls) - SHOWN_FALLS
        text = self._first_falls().to_string(index=False, float_format="{:.4g}".format)
        return (f"{self._summary()}\n{text}" + (f"\n... {more} more falls" if more > 0 else "")
                + "\n(result.falls, .timeseries, .energy: DataFrames; .to_xarray(); .plot)")

    def _repr_html_(self) -> str:
        more = len(self.falls) - SHOWN_FALLS
        table = self._first_falls().to_html(index=False, float_format="{:.4g}".format, border=0)
        warnings = "".join(f"<li>{html.escape(w)}</li>" for w in self.warnings)
        return (f"<div><p><b>{html.escape(self._summary())}</b></p>{table}"
                + (f"<p>... {more} more falls (<code>result.falls</code>)</p>" if more > 0
                   else "")
                + (f"<details><summary>warnings</summary><ul>{warnings}</ul></details>"
                   if warnings else "") + "</div>")

    def to_xarray(self) -> xr.Dataset:
        """One xarray Dataset: per-fall variables on ``fall``, series and energy on ``time``.

        Every variable has CF-style ``units`` (``"1"`` for dimensionless) and ``long_name``
        attributes; ``stage`` is a flag variable (``flag_values``, ``flag_meanings``). The time
        of a stage boundary appears twice (it closes one stage and opens the next), so select by
        position (``isel``) rather than by time. The scenario, termination, energy residual,
        engine and warnings are attributes; :func:`load_result` reads it all back.
        """
        import xarray as xr

        from . import __version__

        variables = {}
        for table, dim in TABLES.items():
            for column in getattr(self, table).columns:
                name = _variable_name(table, column)
                if name in variables or name == "fall":
                    continue
                values = getattr(self, table)[column].to_numpy()
                unit = split_key(column)[1]
                attrs = {"long_name": LONG_NAMES[name], "softfall_table": table,
                         "softfall_column": column}
                if unit:
                    attrs["units"] = "1" if unit == "-" else unit
                if name == "stage":
                    codes = {stage: code for code, stage in STAGES.items()}
                    values = np.array([codes[v] for v in values], dtype=np.int8)
                    attrs.update(flag_values=np.array(list(codes.values()), dtype=np.int8),
                                 flag_meanings=" ".join(codes))
                variables[name] = xr.Variable(dim, values, attrs)
        time = variables.pop("time")
        dataset = xr.Dataset(variables, coords={
            "fall": ("fall", self.falls["fall"].to_numpy(),
                     {"long_name": LONG_NAMES["fall"], "softfall_table": "falls",
                      "softfall_column": "fall"}),
            "time": time})
        dataset.attrs.update(
            title=f"softfall simulation of {self.scenario.name}",
            Conventions="CF-1.8", source=f"softfall {__version__}", engine=self.engine,
            termination=self.termination, energy_residual=self.energy_residual,
            warnings=json.dumps(self.warnings),
            scenario=json.dumps(asdict(self.scenario), default=str),
        )
        return dataset

    def save(self, out_dir: str | os.PathLike, force: bool = False) -> list[Path]:
        """Write ``falls.csv``, ``timeseries.csv``, ``energy.csv`` and ``result.nc``.

        Refuses, before writing anything, if any of them exists and `force` is false (see
        :func:`softfall.outputs.prepare_outputs`); the set is written by
        :func:`softfall.outputs.write_set`, so none is ever half written.
        """
        out_dir = Path(out_dir)
        targets = dict(zip(RESULT_FILES, prepare_outputs(out_dir, RESULT_FILES, force),
                           strict=True))
        write_set({
            targets["falls.csv"]: lambda p: self.falls.to_csv(p, index=False),
            targets["timeseries.csv"]: lambda p: self.timeseries.to_csv(p, index=False),
            targets["energy.csv"]: lambda p: self.energy.to_csv(p, index=False),
            targets["result.nc"]: lambda p: self.to_xarray().to_netcdf(p, engine="scipy"),
        })
        return list(targets.values())


#: The time-series columns of :attr:`SimulationResult.timeseries`, by engine sample name.
SERIES_COLUMNS = {"time": "time [s]", "z_s": "z_s [m]", "z_us": "z_us [m]", "v_s": "v_s [m/s]",
                  "v_us": "v_us [m/s]", "soil_force": "soil_force [N]", "sinkage": "sinkage [m]",
                  "stage": "stage", "fall": "fall"}
#: Stage names indexed by stage code (see :data:`STAGES`).
STAGE_NAMES = np.array([None, *(STAGES[code] for code in sorted(STAGES))], dtype=object)


def table(columns: dict) -> pd.DataFrame:
    """A DataFrame of `columns` (label: array, in order), its float columns put in it as one
    array and the few others inserted: pandas builds a frame of a dict column by column (the
    per-fall table of 25 columns in 1.3-1.5 times the time, the energy's of 9 in 1.4-1.5)."""
    columns = {label: np.asarray(values) for label, values in columns.items()}
    floats = [label for label, values in columns.items() if values.dtype == np.float64]
    frame = pd.DataFrame(np.column_stack([columns[label] for label in floats]), columns=floats)
    for position, (label, values) in enumerate(columns.items()):
        if values.dtype != np.float64:
            frame.insert(position, label, values)
    return frame


class EngineRecords:
    """What an engine recorded, as arrays, and the result's tables built from them.

    `samples` maps the engine's sample names (the keys of :data:`SERIES_COLUMNS`, the stage as
    its code, plus ``soil_work``, ``damper_work`` and ``impact``: cumulative soil work, damper
    work and impact loss [J]) to arrays; `falls` maps the keys of :data:`FALL_COLUMNS` that
    engines record (``work_soil_start`` instead of the works and their ratio, no dwell time)
    to one value per fall. Nothing is copied or built until a table is asked for, except the
    energy residual, which is computed once on first use.
    """

    def __init__(self, scenario, samples: dict, falls: dict):
        self.scenario, self.samples, self.falls = scenario, samples, falls

    def falls_table(self) -> pd.DataFrame:
        falls, soil_work = self.falls, self.samples["soil_work"]
        start = np.asarray(falls["work_soil_start"], dtype=float)
        work_soil = np.append(start[1:], soil_work[-1]) - start
        work_triangle = triangle_work(falls["force_max"], falls["sinkage_max"],
                                      falls["sinkage_touch"])
        with np.errstate(divide="ignore", invalid="ignore"):  # (no sinkage yet: NaN)
            work_ratio = work_soil / work_triangle
        columns = {**falls, "fall": np.asarray(falls["fall"]).astype(int),
                   "work_soil": work_soil, "work_triangle": work_triangle,
                   "work_ratio": work_ratio,
                   "dwell_time": falls["dwell_end"] - falls["dwell_start"]}
        return table({label: columns[name] for name, label in FALL_COLUMNS.items()})

    def timeseries_table(self) -> pd.DataFrame:
        samples = self.samples
        columns = {**samples, "stage": STAGE_NAMES[samples["stage"].astype(int)],
                   "fall": samples["fall"].astype(int)}
        # (a dict: two of its nine columns are not floats, which table() would insert one by
        # one, in more time than it saves)
        return pd.DataFrame({label: columns[name] for name, label in SERIES_COLUMNS.items()})

    @cached_property
    def energy_terms(self) -> dict[str, np.ndarray]:
        """Energy terms at every sample, their sum and the audit's residual (docs/model.md).

        kinetic + spring + gravity + soil work + damper work + impact loss = energy at first
        contact; gravity potential is ``-g (m_s z_s + m_us z_us)`` (z down). The residual is the
        deviation divided by the largest term over the run, so it stays meaningful for a drop
        from zero height.
        """
        scenario, samples = self.scenario, self.samples
        rover, g = scenario.rover, scenario.gravity
        z_s, z_us, v_s, v_us = (samples[name] for name in ("z_s", "z_us", "v_s", "v_us"))
        with np.errstate(over="ignore", invalid="ignore"):  # (terms past 1e308 J: inf, NaN)
            terms = {
                "kinetic [J]": 0.5 * rover.sprung_mass * v_s**2
                + 0.5 * rover.unsprung_mass * v_us**2,
                "spring [J]": 0.5 * rover.suspension_stiffness * (z_s - z_us) ** 2,
                "gravity [J]": -g * (rover.sprung_mass * z_s + rover.unsprung_mass * z_us),
                "soil_work [J]": samples["soil_work"], "damper_work [J]": samples["damper_work"],
                "impact_loss [J]": np.asarray(samples["impact"], dtype=float),
            }
            total = sum(terms.values())
            initial = 0.5 * (rover.sprung_mass + rover.unsprung_mass) * scenario.touch_speed**2
            scale = max(max(np.max(np.abs(v)) for v in terms.values()), np.finfo(float).tiny)
            return {"time [s]": samples["time"], **terms, "total [J]": total,
                    "residual [-]": (total - initial) / scale}

    def energy_table(self) -> pd.DataFrame:
        return table(self.energy_terms)

    @property
    def energy_residual(self) -> float:
        """Largest ``|residual|`` over the run."""
        return float(np.max(np.abs(self.energy_terms["residual [-]"])))


def unloading_line_message(soil_name: str) -> str:
    """The warning of a Wong unloading line whose slope had to be raised (both engines)."""
    return (f"soil {soil_name!r}: Wong's k_A = k_0 + k_uA z_A is too soft at small sinkage for "
            "the wheel's unloading line to stay under the virgin curve; its slope was raised to "
            "the least that does (no energy is created)")


def cut_short_message(fall: int, t_end: float) -> str:
    """The warning of a run that ended at t_end with the wheel still sinking (both engines)."""
    return (f"fall {fall}: the wheel was still sinking when the run ended at t_end = "
            f"{t_end:g} s; its sinkage_max and force_max are those it had reached by then, not "
            "its deepest point (a later run.t_end gives that)")


def fall_warnings(scenario, falls) -> list[tuple[str, type[Warning]]]:
    """``(message, category)`` of each fall's warnings, from the per-fall values (`falls` maps
    ``fall``, ``density`` and ``sinkage_max`` to one value per fall), so that both engines word
    them alike: a density outside the density law's range (Eqs. 13-14), and a contact
    half-angle past 45 degrees under a triangular law, each with its fall and value."""
    options, radius = scenario.options, scenario.wheel.radius
    low, high = DENSITY_LAW_RANGE
    by_law = options.soil_change == "density-law"
    deepest = np.asarray(falls["sinkage_max"], dtype=float)
    angles = (contact_half_angle(np.minimum(deepest, radius), radius).tolist()
              if options.force_law in TRIANGULAR_LAWS else [0.0] * len(deepest))
    found: list[tuple[str, type[Warning]]] = []
    # (as floats, one fall at a time: a run has a few falls, and numpy's calls on arrays of a
    # few values took a tenth of simulate()'s own time)
    for fall, density, angle in zip(np.asarray(falls["fall"]).tolist(),
                                    np.asarray(falls["density"], dtype=float).tolist(), angles,
                                    strict=True):
        if by_law and not low <= density <= high:
            found.append((f"fall {int(fall)}: density {density:.1f} kg/m^3 is outside "
                          f"{low:g}-{high:g} kg/m^3, the range taken for the density law "
                          "(Eqs. 13-14): its moduli are an extrapolation", ExtrapolationWarning))
        if angle > TRIANGULAR_VALID_ANGLE:
            found.append((f"fall {int(fall)}: contact half-angle {math.degrees(angle):.1f} deg "
                          f"passes 45 deg, where the {options.force_law!r} law stops holding; "
                          "'bekker-arc' holds to the wheel's radius", ContactAngleWarning))
    return found


def build_result(scenario, samples, falls, termination, warned, engine):
    """A :class:`SimulationResult` of an engine's samples and fall records; its warnings raised.

    `samples` is a dict of arrays as :class:`EngineRecords` takes them, or (the reference
    engine) a DataFrame of the time-series columns plus ``soil_work [J]``, ``damper_work [J]``
    and ``impact``; `falls` is a dict of arrays, or a list of dicts, with the keys
    :class:`EngineRecords` takes. `warned` holds the ``(message, category)`` of warnings the
    per-fall values cannot tell (:func:`unloading_line_message`); those of
    :func:`fall_warnings` are added, and all are emitted (as Python warnings, pointing at the
    caller of :func:`softfall.simulate`) and kept. The tables are built when first read.
    """
    if isinstance(samples, pd.DataFrame):
        samples = _samples_of_frame(samples)
    _refuse_overflow(samples)
    if not isinstance(falls, dict):
        falls = {key: frame.to_numpy() for key, frame in pd.DataFrame(falls).items()}
    found = fall_warnings(scenario, falls) + list(warned)
    for message, category in found:
        warn(message, category, stacklevel=4)
    return SimulationResult._of_records(EngineRecords(scenario, samples, falls), termination,
                                        [message for message, _ in found], engine)


#: The state a run's samples must keep finite.
OVERFLOW_CHECKED = ("z_s", "z_us", "v_s", "v_us")


def _refuse_overflow(samples: dict) -> None:
    """Refuse a run whose motion (positions, speeds) overflowed to inf or NaN: inputs whose
    products pass floating point's range (a mass of 1e308 kg, gravity of 1e300 m/s^2) give
    numbers that mean nothing. (Energies past 1e308 J alone leave the motion as it is: the
    audit's residual is then NaN.)"""
    finite = np.isfinite(np.column_stack([samples[name] for name in OVERFLOW_CHECKED]))
    if not finite.all():
        first = int(np.argmax(~finite.all(axis=1)))
        column = int(np.argmax(~finite[first]))
        name = OVERFLOW_CHECKED[column]
        raise SoftfallInputError(
            f"run: {name} = {samples[name][first]} at t = {samples['time'][first]:.6g} s: the "
            "state overflowed floating point; the scenario's magnitudes (masses, stiffness, "
            "damping, gravity) are beyond what it can hold")


def _samples_of_frame(series: pd.DataFrame) -> dict:
    """The sample arrays of a time-series DataFrame (stage by name) as engines record them."""
    codes = {name: code for code, name in STAGES.items()}
    samples = {name: series[label].to_numpy() for name, label in SERIES_COLUMNS.items()}
    samples["stage"] = series["stage"].map(codes).to_numpy()
    samples.update(soil_work=series["soil_work [J]"].to_numpy(),
                   damper_work=series["damper_work [J]"].to_numpy(),
                   impact=series["impact"].to_numpy())
    return samples


def _variable_name(table: str, column: str) -> str:
    """The Dataset variable of a table's column: its name, made unique across the tables."""
    name = split_key(column)[0]
    if table == "timeseries" and name == "fall":
        return "fall_of_sample"
    if table == "energy" and name == "impact_loss":
        return "impact_loss_cumulative"
    return name


def _scenario_of(fields: dict):
    """The :class:`~softfall.scenario.Scenario` of ``dataclasses.asdict(scenario)``."""
    from .scenario import Options, Rover, Run, Scenario, Wheel
    from .soils import Soil

    parts = {"rover": Rover, "wheel": Wheel, "soil": Soil, "options": Options, "run": Run}
    return Scenario(**{key: parts[key](**value) if key in parts else value
                       for key, value in fields.items()})


def result_from_xarray(dataset) -> SimulationResult:
    """The :class:`SimulationResult` a :meth:`SimulationResult.to_xarray` Dataset holds."""
    tables: dict[str, dict[str, np.ndarray]] = {table: {} for table in TABLES}
    for name in [*dataset.coords, *dataset.data_vars]:
        variable = dataset[name]
        table, column = variable.attrs["softfall_table"], variable.attrs["softfall_column"]
        values = variable.to_numpy()
        if name == "stage":
            values = pd.Series(values.astype(int)).map(STAGES).to_numpy()
        elif values.dtype.kind in "iu":
            values = values.astype(np.int64)  # NetCDF 3 stores integers as 32-bit
        tables[table][column] = values
        if name == "time":
            tables["energy"][column] = values
    frames = {}
    for table, columns in tables.items():
        order = {"falls": list(FALL_COLUMNS.values())}.get(table, list(columns))
        frames[table] = pd.DataFrame({column: columns[column] for column in order})
    attrs = dataset.attrs
    return SimulationResult(
        _scenario_of(json.loads(attrs["scenario"])), frames["falls"], frames["timeseries"],
        frames["energy"], attrs["termination"], float(attrs["energy_residual"]),
        json.loads(attrs["warnings"]), attrs["engine"])


def load_result(path: str | os.PathLike) -> SimulationResult:
    """Read a result saved by :meth:`SimulationResult.save` (its folder, or its ``result.nc``).

    Every table, the scenario, the termination, the residual and the warnings come back as they
    were saved.
    """
    import xarray as xr

    from .errors import SoftfallInputError

    path = Path(path)
    file = path / "result.nc" if path.is_dir() else path
    if not file.is_file():
        raise SoftfallInputError(f"result {str(path)!r}: no such file (a folder written by "
                                 "'softfall run --out' or its result.nc)")
    with xr.open_dataset(file, engine="scipy") as dataset:
        return result_from_xarray(dataset.load())
