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
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from .outputs import prepare_outputs, write_set
from .units import split_key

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


@dataclass
class SimulationResult:
    """What one simulation found.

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

    scenario: Scenario
    falls: pd.DataFrame
    timeseries: pd.DataFrame
    energy: pd.DataFrame
    termination: str
    energy_residual: float
    warnings: list = field(default_factory=list)
    engine: str = "fast"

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
        out_dir.mkdir(parents=True, exist_ok=True)
        write_set({
            targets["falls.csv"]: lambda p: self.falls.to_csv(p, index=False),
            targets["timeseries.csv"]: lambda p: self.timeseries.to_csv(p, index=False),
            targets["energy.csv"]: lambda p: self.energy.to_csv(p, index=False),
            targets["result.nc"]: lambda p: self.to_xarray().to_netcdf(p, engine="scipy"),
        })
        return list(targets.values())


def energy_audit(scenario, series: pd.DataFrame, impact_loss) -> tuple[pd.DataFrame, float]:
    """Energy terms at every sample and the audit's relative residual (docs/model.md).

    kinetic + spring + gravity + soil work + damper work + impact loss = energy at first
    contact; gravity potential is ``-g (m_s z_s + m_us z_us)`` (z down). The residual is the
    largest deviation over the run divided by the largest term, so it stays meaningful for a
    drop from zero height.
    """
    rover, g = scenario.rover, scenario.gravity
    z_s, z_us = series["z_s [m]"].to_numpy(), series["z_us [m]"].to_numpy()
    v_s, v_us = series["v_s [m/s]"].to_numpy(), series["v_us [m/s]"].to_numpy()
    terms = {
        "kinetic [J]": 0.5 * rover.sprung_mass * v_s**2 + 0.5 * rover.unsprung_mass * v_us**2,
        "spring [J]": 0.5 * rover.suspension_stiffness * (z_s - z_us) ** 2,
        "gravity [J]": -g * (rover.sprung_mass * z_s + rover.unsprung_mass * z_us),
        "soil_work [J]": series.pop("soil_work [J]").to_numpy(),
        "damper_work [J]": series.pop("damper_work [J]").to_numpy(),
        "impact_loss [J]": np.asarray(impact_loss, dtype=float),
    }
    total = sum(terms.values())
    initial = 0.5 * (rover.sprung_mass + rover.unsprung_mass) * scenario.touch_speed**2
    scale = max(max(np.max(np.abs(v)) for v in terms.values()), np.finfo(float).tiny)
    frame = pd.DataFrame({"time [s]": series["time [s]"], **terms, "total [J]": total})
    frame["residual [-]"] = (total - initial) / scale
    return frame, float(np.max(np.abs(frame["residual [-]"])))


def unloading_line_message(soil_name: str) -> str:
    """The warning of a Wong unloading line whose slope had to be raised (both engines)."""
    return (f"soil {soil_name!r}: Wong's k_A = k_0 + k_uA z_A is too soft at small sinkage for "
            "the wheel's unloading line to stay under the virgin curve; its slope was raised to "
            "the least that does (no energy is created)")


def fall_warnings(scenario, falls: pd.DataFrame) -> list[tuple[str, type[Warning]]]:
    """``(message, category)`` of each fall's warnings, from the per-fall table, so that both
    engines word them alike: a density outside the density law's range (Eqs. 13-14), and a
    contact half-angle past 45 degrees under a triangular law, each with its fall and value."""
    from .errors import ContactAngleWarning, ExtrapolationWarning
    from .soil_change import DENSITY_LAW_RANGE
    from .wheel_force import TRIANGULAR_LAWS, TRIANGULAR_VALID_ANGLE, contact_half_angle

    options, radius = scenario.options, scenario.wheel.radius
    low, high = DENSITY_LAW_RANGE
    found: list[tuple[str, type[Warning]]] = []
    for fall, density, sinkage in falls[["fall", "density", "sinkage_max"]].itertuples(
            index=False):
        if options.soil_change == "density-law" and not low <= density <= high:
            found.append((f"fall {fall}: density {density:.1f} kg/m^3 is outside "
                          f"{low:g}-{high:g} kg/m^3, the range taken for the density law "
                          "(Eqs. 13-14): its moduli are an extrapolation", ExtrapolationWarning))
        angle = float(contact_half_angle(min(sinkage, radius), radius))
        if options.force_law in TRIANGULAR_LAWS and angle > TRIANGULAR_VALID_ANGLE:
            found.append((f"fall {fall}: contact half-angle {np.degrees(angle):.1f} deg passes "
                          f"45 deg, where the {options.force_law!r} law stops holding; "
                          "'bekker-arc' holds to the wheel's radius", ContactAngleWarning))
    return found


def build_result(scenario, series: pd.DataFrame, falls, termination, warned, engine):
    """Assemble a :class:`SimulationResult` from an engine's samples and fall records.

    `series` has the time-series columns plus ``soil_work [J]``, ``damper_work [J]`` and
    ``impact`` (cumulative impact loss [J]); `falls` is a list of dicts or a DataFrame with the
    keys of :data:`FALL_COLUMNS` that engines record (``work_soil_start`` instead of the works).
    `warned` holds the ``(message, category)`` of warnings the per-fall table cannot tell
    (:func:`unloading_line_message`); those of :func:`fall_warnings` are added, and all are
    emitted (as Python warnings, pointing at the caller of :func:`softfall.simulate`) and kept.
    """
    import warnings
    energy, residual = energy_audit(scenario, series, series.pop("impact"))
    table = pd.DataFrame(falls)
    end_work = list(table["work_soil_start"].iloc[1:]) + [float(energy["soil_work [J]"].iloc[-1])]
    table["work_soil"] = np.asarray(end_work) - table["work_soil_start"]
    table["work_triangle"] = 0.5 * table["force_max"] * (table["sinkage_max"]
                                                          - table["sinkage_touch"])
    table["work_ratio"] = table["work_soil"] / table["work_triangle"]
    table["dwell_time"] = table["dwell_end"] - table["dwell_start"]
    table["fall"] = table["fall"].astype(int)
    found = fall_warnings(scenario, table) + list(warned)
    for message, category in found:
        warnings.warn(message, category, stacklevel=4)
    table = table[list(FALL_COLUMNS)].rename(columns=FALL_COLUMNS)
    return SimulationResult(scenario, table, series, energy, termination, residual,
                            [message for message, _ in found], engine)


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
