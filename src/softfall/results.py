"""The result of a simulation: per-fall table, time series and energy audit, with units.

Columns are named ``"quantity [unit]"``. ``to_xarray`` gives one self-describing Dataset (dims
``fall`` and ``sample``, units as attributes); ``save`` writes CSV files and a NetCDF file,
atomically, and refuses to overwrite existing files unless asked.
"""

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .outputs import prepare_outputs, write_set
from .units import split_key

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
    """

    scenario: object
    falls: pd.DataFrame
    timeseries: pd.DataFrame
    energy: pd.DataFrame
    termination: str
    energy_residual: float
    warnings: list = field(default_factory=list)

    def to_xarray(self):
        """One xarray Dataset: per-fall variables on ``fall``, series on ``sample``."""
        import xarray as xr

        variables = {}
        for frame, dim in ((self.falls, "fall"), (self.timeseries, "sample"),
                           (self.energy, "sample")):
            for column in frame.columns:
                if column == "fall" and dim == "fall":
                    continue
                name, unit = split_key(column)
                values = frame[column].to_numpy()
                attrs = {"units": unit} if unit else {}
                if name == "stage":
                    codes = {name: code for code, name in STAGES.items()}
                    values = np.array([codes[v] for v in values], dtype=np.int8)
                    attrs = {"flag_values": list(codes.values()),
                             "flag_meanings": " ".join(codes)}
                key = f"{name}_of_sample" if (name == "fall" and dim == "sample") else name
                variables[key] = xr.Variable(dim, values, attrs)
        dataset = xr.Dataset(variables, coords={"fall": self.falls["fall"].to_numpy()})
        dataset.attrs.update(
            title=f"softfall simulation of {getattr(self.scenario, 'name', 'scenario')}",
            termination=self.termination,
            energy_residual=self.energy_residual,
            warnings=json.dumps(self.warnings),
            scenario=json.dumps(asdict(self.scenario), default=str),
        )
        return dataset

    def save(self, out_dir, force: bool = False) -> list[Path]:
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


def build_result(scenario, series: pd.DataFrame, falls, termination, warnings):
    """Assemble a :class:`SimulationResult` from an engine's samples and fall records.

    `series` has the time-series columns plus ``soil_work [J]``, ``damper_work [J]`` and
    ``impact`` (cumulative impact loss [J]); `falls` is a list of dicts or a DataFrame with the
    keys of :data:`FALL_COLUMNS` that engines record (``work_soil_start`` instead of the works).
    """
    energy, residual = energy_audit(scenario, series, series.pop("impact"))
    table = pd.DataFrame(falls)
    end_work = list(table["work_soil_start"].iloc[1:]) + [float(energy["soil_work [J]"].iloc[-1])]
    table["work_soil"] = np.asarray(end_work) - table["work_soil_start"]
    table["work_triangle"] = 0.5 * table["force_max"] * (table["sinkage_max"]
                                                          - table["sinkage_touch"])
    table["work_ratio"] = table["work_soil"] / table["work_triangle"]
    table["dwell_time"] = table["dwell_end"] - table["dwell_start"]
    table["fall"] = table["fall"].astype(int)
    table = table[list(FALL_COLUMNS)].rename(columns=FALL_COLUMNS)
    return SimulationResult(scenario, table, series, energy, termination, residual, warnings)
