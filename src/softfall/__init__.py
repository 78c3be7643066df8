"""softfall: a planetary rover's wheel falling again and again onto soft soil.

The pipeline, one module per concept: pressure-sinkage models (:mod:`.pressure_sinkage`), soil
parameter sets (:mod:`.soils`), soil change with repeated falls (:mod:`.soil_change`), the normal
force on the wheel (:mod:`.wheel_force`), scenarios (:mod:`.scenario`), the simulation
(:mod:`.simulate`) and its result (:mod:`.results`).
"""

from .errors import SinkageBeyondRadiusError, SoftfallInputError
from .results import SimulationResult, load_result
from .scenario import Options, Rover, Run, Scenario, Wheel, load_scenario, scenario_from_dict
from .simulate import simulate
from .soils import Soil, builtin_soils, get_soil, load_soil_file

__all__ = [
    "Options", "Rover", "Run", "Scenario", "SimulationResult", "SinkageBeyondRadiusError",
    "Soil", "SoftfallInputError", "Wheel", "builtin_soils", "get_soil", "load_scenario",
    "load_result", "load_soil_file", "scenario_from_dict", "simulate",
]
__version__ = "0.1.0"
