"""Scenarios: rover, wheel, soil, drop, gravity and model options, read from TOML and checked.

A scenario is data. Every field carries its unit in its name (``"radius [m]"``); every wrong
field is reported with its name, its value and what is allowed. See ``examples/paper.toml``.
"""

import difflib
import math
import os
from dataclasses import dataclass, field
from operator import attrgetter
from pathlib import Path

from .equations import STANDARD_GRAVITY, bearing_modulus
from .errors import SoftfallInputError
from .rules import RULES
from .soil_change import STIFFNESS_UPDATES
from .soils import (
    SOIL_QUANTITIES,
    Soil,
    builtin_soils,
    load_soil_file,
    pick_soil,
    soil_from_table,
    with_overrides,
)
from .units import read_quantities, read_toml, unknown_fields
from .wheel_force import FORCE_LAWS

#: Gravity presets [m/s^2].
GRAVITY = {"earth": 9.81, "mars": 3.71, "moon": 1.62}

#: What the soil remembers between falls (docs/model.md): name -> meaning.
MEMORIES = {
    "reset": "each fall sinks afresh from the rut left by the last (the paper); digs deeper "
    "at every fall",
    "plastic": "sinkage from the original surface; rigid below the deepest sinkage so far",
    "wong": "as plastic, with Wong's elastic unloading and reloading (Eqs. 7-8)",
}

#: What to do when the contact half-angle passes 45 degrees under a triangular law.
WIDE_CONTACT = ("warn", "error")


@dataclass(frozen=True)
class Rover:
    """Quarter rover (Eqs. 25-26): masses [kg], suspension stiffness [N/m], damping [N s/m]."""

    sprung_mass: float
    unsprung_mass: float
    suspension_stiffness: float
    suspension_damping: float


@dataclass(frozen=True)
class Wheel:
    """Rigid wheel: ``radius`` and ``width`` [m]."""

    radius: float
    width: float


@dataclass(frozen=True)
class Options:
    """Model choices, by name (docs/model.md)."""

    force_law: str = "triangular"
    memory: str = "reset"
    soil_change: str = "none"
    slip: float = 0.0
    reece_gravity_scaling: bool = False
    wide_contact: str = "warn"


@dataclass(frozen=True)
class Run:
    """When to stop and how accurately: ``t_end`` [s], ``max_falls``, solver ``rtol`` [-]."""

    t_end: float = 3.0
    max_falls: int = 50
    rtol: float = 1e-10


@dataclass(frozen=True)
class Scenario:
    """Everything one simulation needs, in SI units."""

    rover: Rover
    wheel: Wheel
    soil: Soil
    drop_height: float
    gravity: float
    options: Options = field(default_factory=Options)
    run: Run = field(default_factory=Run)
    name: str = "scenario"

    def __post_init__(self):
        check_scenario(self)

    @property
    def touch_speed(self) -> float:
        """Free-fall speed at first contact, ``sqrt(2 g h)`` [m/s]."""
        return math.sqrt(2.0 * self.gravity * self.drop_height)


def _choice(where: str, value, allowed) -> str:
    if not isinstance(value, str) or value not in allowed:
        close = difflib.get_close_matches(str(value), list(allowed), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise SoftfallInputError(
            f"{where} = {value!r}: must be one of {', '.join(map(repr, allowed))}{hint}"
        )
    return value


def numeric_fields(scenario: Scenario) -> dict[str, tuple[str, float | None]]:
    """Every number of `scenario` in SI, by its quantity's name (the engines' parameter names,
    :data:`softfall.rules.RULES`): ``{name: (field as a scenario file names it, value)}``;
    None where an optional soil field is not given."""
    return {name: (field_name, get(scenario)) for name, (field_name, get) in _NUMBERS.items()}


def numeric_values(scenario: Scenario) -> dict[str, float | None]:
    """:func:`numeric_fields` without the fields' names: ``{name: value}`` (the fast engine's
    parameter row is made of these at every run)."""
    return {name: get(scenario) for name, (_, get) in _NUMBERS.items()}


def check_scenario(scenario: Scenario) -> None:
    """Raise SoftfallInputError on any field a simulation cannot run with."""
    for name, (field_name, value) in numeric_fields(scenario).items():
        if value is not None:
            RULES[name].check(field_name, value)
    options, soil, wheel = scenario.options, scenario.soil, scenario.wheel
    _choice("model.force_law", options.force_law, FORCE_LAWS)
    _choice("model.memory", options.memory, MEMORIES)
    _choice("model.soil_change", options.soil_change, STIFFNESS_UPDATES)
    _choice("model.wide_contact", options.wide_contact, WIDE_CONTACT)
    scaled = options.reece_gravity_scaling
    modulus = float(bearing_modulus(soil.k_c, soil.k_phi, wheel.width, scenario.gravity, scaled))
    if not modulus > 0:
        under = f", with k_phi times g/g_0 = {scenario.gravity / STANDARD_GRAVITY:.6g}" \
            " (model.reece_gravity_scaling)" if scaled else ""
        raise SoftfallInputError(
            f"soil {soil.name!r}: k_c/b + k_phi = {modulus:.6g} N/m^(n+2) at wheel width "
            f"b = {wheel.width:g} m{under}: must be > 0"
        )
    if options.memory == "wong" and not soil.has_wong:
        raise SoftfallInputError(
            f"model.memory = 'wong' needs Wong's unloading moduli, and soil {soil.name!r} has "
            "none: add 'wong_k0 [N/m^3]' and 'wong_kuA [N/m^4]' to [soil]"
        )
    if options.soil_change != "none" and not soil.has_multipass:
        raise SoftfallInputError(
            f"model.soil_change = {options.soil_change!r} needs the multipass coefficients of "
            f"Eqs. (9-10), and soil {soil.name!r} lacks some: add 'multipass_k1 [-]', "
            "'multipass_k2 [-]', 'multipass_k3 [-]' to [soil] (Table 2 gives 0.1178, 0.1672, "
            "0.0348)"
        )
    if options.soil_change == "density-law" and soil.moduli != "density-law":
        raise SoftfallInputError(
            "model.soil_change = 'density-law' needs a soil whose k_c, k_phi come from the "
            f"density law (moduli = 'density-law' with a density), and soil {soil.name!r} gives "
            "its own: fall 1 would jump from them to the law's. Use soil_change = 'reece' instead"
        )


# --- reading TOML ----------------------------------------------------------------------------

_ROVER = {
    "sprung_mass": ("mass", "sprung_mass"),
    "unsprung_mass": ("mass", "unsprung_mass"),
    "suspension_stiffness": ("stiffness", "suspension_stiffness"),
    "suspension_damping": ("damping", "suspension_damping"),
}
_WHEEL = {"radius": ("length", "radius"), "width": ("length", "width")}
_DROP = {"height": ("length", "drop_height")}
_ENVIRONMENT = {"gravity": ("acceleration", "gravity")}
_MODEL = {"slip": ("dimensionless", "slip")}
_RUN = {"t_end": ("time", "t_end"), "rtol": ("dimensionless", "rtol")}
#: Every number of a scenario by its quantity's name: (its field as a scenario file names it,
#: how to get it from a Scenario).
_NUMBERS = {
    **{name: (f"rover.{name}", attrgetter(f"rover.{name}")) for name in _ROVER},
    **{name: (f"wheel.{name}", attrgetter(f"wheel.{name}")) for name in _WHEEL},
    "drop_height": ("drop.height", attrgetter("drop_height")),
    "gravity": ("environment.gravity", attrgetter("gravity")),
    **{name: (f"soil.{name}", attrgetter(f"soil.{name}")) for name in SOIL_QUANTITIES},
    "slip": ("model.slip", attrgetter("options.slip")),
    **{name: (f"run.{name}", attrgetter(f"run.{name}")) for name in ("t_end", "rtol", "max_falls")},
}
_SECTIONS = ("name", "description", "rover", "wheel", "soil", "drop", "environment", "model",
             "run")


def _section(data: dict, name: str, quantities: dict, extra=()) -> tuple[dict, dict]:
    table = data.get(name, {})
    if not isinstance(table, dict):
        raise SoftfallInputError(f"[{name}]: must be a table, got {table!r}")
    unknown_fields(table, set(quantities) | set(extra), f"[{name}]", plain=set(extra))
    values = read_quantities(table, quantities, name)
    return values, table


def _require(values: dict, where: str, quantities: dict) -> None:
    from .units import UNITS

    for key, (kind, _) in quantities.items():
        if key not in values:
            units = " or ".join(f"[{u}]" for u in UNITS[kind])
            raise SoftfallInputError(f"{where}: missing field '{key} {units}'")


def _text(table: dict, key: str, where: str, default):
    value = table.get(key, default)
    if not isinstance(value, type(default)):
        raise SoftfallInputError(
            f"{where}.{key} = {value!r}: must be a {type(default).__name__}"
        )
    return value


def _read_soil(table, base_dir: Path) -> Soil:
    if not isinstance(table, dict):
        raise SoftfallInputError(f"[soil]: must be a table, got {table!r}")
    table = dict(table)
    set_name = table.pop("set", None)
    soil_file = table.pop("file", None)
    if set_name is None and soil_file is None:
        return soil_from_table("inline", table, "scenario file", "[soil]")
    if soil_file is not None:
        if not isinstance(soil_file, str):
            raise SoftfallInputError(f"soil.file = {soil_file!r}: must be a path string")
        sets = load_soil_file(base_dir / soil_file)
        if set_name is None and len(sets) == 1:
            set_name = next(iter(sets))
        elif set_name is None:
            raise SoftfallInputError(
                f"soil.file {soil_file!r} holds several sets; name one with soil.set: "
                f"{', '.join(sets)}"
            )
    else:
        sets = builtin_soils()
    if not isinstance(set_name, str):
        raise SoftfallInputError(f"soil.set = {set_name!r}: must be a soil set name (string)")
    return with_overrides(pick_soil(set_name, sets), table, "[soil]")


def scenario_from_dict(data: dict, base_dir: str | os.PathLike = ".",
                       name: str = "scenario") -> Scenario:
    """Build a checked :class:`Scenario` from the tables of a scenario TOML file."""
    base_dir = Path(base_dir)
    unknown_fields(data, set(_SECTIONS), "scenario", plain=set(_SECTIONS))
    _text(data, "description", "scenario", "")  # (a note for the reader, checked as text)
    rover, _ = _section(data, "rover", _ROVER)
    _require(rover, "[rover]", _ROVER)
    wheel, _ = _section(data, "wheel", _WHEEL)
    _require(wheel, "[wheel]", _WHEEL)
    drop, _ = _section(data, "drop", _DROP)
    _require(drop, "[drop]", _DROP)
    if "soil" not in data:
        raise SoftfallInputError("[soil]: missing; give set = 'NAME' or the soil's fields")
    soil = _read_soil(data["soil"], base_dir)

    environment, env_table = _section(data, "environment", _ENVIRONMENT, extra=("body",))
    if "body" in env_table and "gravity" in environment:
        raise SoftfallInputError("[environment]: give either body or 'gravity [m/s^2]', not both")
    if "gravity" in environment:
        gravity = environment["gravity"]
    else:
        body = _choice("environment.body", env_table.get("body", "earth"), GRAVITY)
        gravity = GRAVITY[body]

    model_values, model = _section(data, "model", _MODEL, extra=(
        "force_law", "memory", "soil_change", "reece_gravity_scaling", "wide_contact"))
    options = Options(
        force_law=_text(model, "force_law", "model", "triangular"),
        memory=_text(model, "memory", "model", "reset"),
        soil_change=_text(model, "soil_change", "model", "none"),
        slip=model_values.get("slip", 0.0),
        reece_gravity_scaling=_text(model, "reece_gravity_scaling", "model", False),
        wide_contact=_text(model, "wide_contact", "model", "warn"),
    )
    run_values, run_table = _section(data, "run", _RUN, extra=("max_falls",))
    max_falls = run_table.get("max_falls", Run.max_falls)
    if isinstance(max_falls, bool) or not isinstance(max_falls, int):
        raise SoftfallInputError(f"run.max_falls = {max_falls!r}: must be "
                                 f"{RULES['max_falls'].describe()}")
    run = Run(
        t_end=run_values.get("t_end", Run.t_end),
        max_falls=int(RULES["max_falls"].check("run.max_falls", max_falls)),
        rtol=run_values.get("rtol", Run.rtol),
    )
    return Scenario(
        rover=Rover(**rover),
        wheel=Wheel(**wheel),
        soil=soil,
        drop_height=drop["height"],
        gravity=gravity,
        options=options,
        run=run,
        name=_text(data, "name", "scenario", name),
    )


def load_scenario(path: str | os.PathLike) -> Scenario:
    """Read and check a scenario TOML file; soil files it names are relative to it."""
    path = Path(path)
    data = read_toml(path, "scenario")
    return scenario_from_dict(data, path.parent, name=path.stem)


def spec_base(spec: dict, path: Path, where: str, known: set[str],
              why=lambda key: "") -> Scenario:
    """The base scenario of a sweep or study spec read from `path`, once the spec's fields are
    checked: one line names a field not in `known` (with `why(key)`, where it says why it is
    refused), or a ``scenario`` that is not a path (relative to the spec)."""
    for key in spec:
        if key not in known:
            raise SoftfallInputError(f"{where}: unknown field {key!r}{why(key)}; allowed: "
                                     f"{', '.join(sorted(known))}")
    scenario = spec.get("scenario")
    if not isinstance(scenario, str):
        raise SoftfallInputError(f"{where}: scenario = {scenario!r}: must be the path of the "
                                 "base scenario (a string)")
    return load_scenario(path.parent / scenario)


# --- writing TOML ----------------------------------------------------------------------------


def _si_key(name: str, kind: str) -> str:
    """``"radius [m]"``: the field's name with the SI unit of its kind."""
    from .units import UNITS

    return f"{name} [{next(iter(UNITS[kind]))}]"


def soil_table(soil: Soil) -> dict:
    """The ``[soil]`` table of `soil`'s own fields, in SI (density-law moduli left to the law)."""
    from .soils import SOIL_QUANTITIES

    table = {"moduli": soil.moduli} if soil.moduli != "given" else {}
    for name, (kind, _) in SOIL_QUANTITIES.items():
        value = getattr(soil, name)
        if value is not None and not (soil.moduli == "density-law" and name in ("k_c", "k_phi")):
            table[_si_key(name, kind)] = value
    table.update({key: getattr(soil, key) for key in ("description", "notes", "source")
                  if getattr(soil, key)})
    return table


def scenario_to_dict(scenario: Scenario) -> dict:
    """The tables of a scenario TOML file that :func:`scenario_from_dict` reads back as `scenario`.

    Every quantity is written in SI, the soil inline (its set name is not kept) and gravity as
    a number.
    """
    def quantities(record, schema):
        return {_si_key(key, schema[key][0]) if key in schema else key: value
                for key, value in vars(record).items()}

    return {
        "name": scenario.name,
        "rover": quantities(scenario.rover, _ROVER),
        "wheel": quantities(scenario.wheel, _WHEEL),
        "soil": soil_table(scenario.soil),
        "drop": {_si_key("height", _DROP["height"][0]): scenario.drop_height},
        "environment": {_si_key("gravity", _ENVIRONMENT["gravity"][0]): scenario.gravity},
        "model": quantities(scenario.options, _MODEL),
        "run": quantities(scenario.run, _RUN),
    }


def scenario_toml(scenario: Scenario) -> str:
    """`scenario` as TOML text that :func:`load_scenario` and ``softfall run`` read back."""
    import tomli_w

    return tomli_w.dumps(scenario_to_dict(scenario))
