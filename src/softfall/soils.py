"""Soil parameter sets: data files with units and sources, and a registry to look them up.

A set is a table of ``"name [unit]"`` fields in a TOML file, one file per source (the paper's
Tables 1 and 2 ship in ``softfall/data/soils``). Users add their own sets as files of the same
form and name them in a scenario (``[soil] file = ...``) or with ``softfall soils --file``.
"""

import difflib
import os
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path

from .errors import SoftfallInputError
from .soil_change import density_law_moduli
from .units import read_quantities, read_toml, unknown_fields

#: Quantities a soil set may carry: name -> (kind of unit, rule in softfall.rules.RULES).
SOIL_QUANTITIES = {name: (kind, name) for name, kind in {
    "n": "dimensionless", "k_c": "k_c", "k_phi": "k_phi", "cohesion": "pressure",
    "friction_angle": "angle", "density": "density", "moisture": "dimensionless",
    "diameter_exponent": "dimensionless", "multipass_k1": "dimensionless",
    "multipass_k2": "dimensionless", "multipass_k3": "dimensionless", "wong_k0": "k_0",
    "wong_kuA": "k_uA",
}.items()}
SOIL_TEXT_FIELDS = {"description", "notes", "source", "moduli"}
#: The text fields a scenario's [soil] may change in a named set.
OVERRIDE_TEXT_FIELDS = {"description", "notes"}


@dataclass(frozen=True)
class Soil:
    """One soil parameter set, in SI units.

    Attributes
    ----------
    n : sinkage exponent [-]
    k_c : Bekker cohesive modulus [N/m^(n+1)]; may be negative (dry granular soils)
    k_phi : Bekker frictional modulus [N/m^(n+2)]
    cohesion : [Pa]
    density : mass density [kg/m^3], or None where the source gives none
    friction_angle : [deg], or None
    diameter_exponent : Meirion-Griffith's ``m`` of Eq. (6) [-]; 0 gives Bekker's wheel
    multipass_k1, multipass_k2, multipass_k3 : Senatore-Sandu coefficients of Eqs. (9-10), or None
    wong_k0 [N/m^3], wong_kuA [N/m^4] : Wong's unloading moduli of Eq. (8), or None
    moduli : ``"given"``, or ``"density-law"`` when ``k_c``, ``k_phi`` come from Eqs. (13-14)
    """

    name: str
    n: float
    k_c: float
    k_phi: float
    cohesion: float
    source: str = ""
    description: str = ""
    notes: str = ""
    density: float | None = None
    friction_angle: float | None = None
    moisture: float | None = None
    diameter_exponent: float = 0.0
    multipass_k1: float | None = None
    multipass_k2: float | None = None
    multipass_k3: float | None = None
    wong_k0: float | None = None
    wong_kuA: float | None = None
    moduli: str = "given"

    @property
    def has_multipass(self) -> bool:
        return None not in (self.multipass_k1, self.multipass_k2, self.multipass_k3)

    @property
    def has_wong(self) -> bool:
        return self.wong_k0 is not None and self.wong_kuA is not None


def _text_fields(table: dict, keys, where: str) -> dict:
    """The text fields `keys` that `table` gives, each checked to be a string."""
    text = {key: table[key] for key in keys if key in table}
    for key, value in text.items():
        if not isinstance(value, str):
            raise SoftfallInputError(f"{where}.{key} = {value!r}: must be a string")
    return text


def soil_from_table(name: str, table: dict, source: str = "", where: str = "") -> Soil:
    """Build a :class:`Soil` from one TOML table of ``"name [unit]"`` fields, validating each."""
    where = where or f"soil {name!r}"
    if not isinstance(table, dict):
        raise SoftfallInputError(f"{where}: must be a table of fields, got {table!r}")
    unknown_fields(table, set(SOIL_QUANTITIES) | SOIL_TEXT_FIELDS, where,
                   plain=SOIL_TEXT_FIELDS)
    values = read_quantities(table, SOIL_QUANTITIES, where)
    text = _text_fields(table, SOIL_TEXT_FIELDS, where)
    moduli = text.pop("moduli", "given")
    if moduli not in ("given", "density-law"):
        raise SoftfallInputError(
            f"{where}.moduli = {moduli!r}: must be 'given' or 'density-law'"
        )
    required = ["n", "cohesion"] + (["density"] if moduli == "density-law" else ["k_c", "k_phi"])
    for key in required:
        if key not in values:
            allowed = {"n": "[-]", "cohesion": "[Pa] or [kPa]", "density": "[kg/m^3] or [g/cm^3]",
                       "k_c": "[N/m^(n+1)] or [kN/m^(n+1)]", "k_phi": "[N/m^(n+2)] or [kN/m^(n+2)]"}
            raise SoftfallInputError(f"{where}: missing field '{key} {allowed[key]}'")
    if moduli == "density-law":
        if "k_c" in values or "k_phi" in values:
            raise SoftfallInputError(
                f"{where}: moduli = 'density-law' computes k_c and k_phi; do not give them too"
            )
        values["k_c"], values["k_phi"] = (
            float(v) for v in density_law_moduli(values["density"], values["n"])
        )
    return Soil(name=name, source=text.pop("source", source), moduli=moduli, **text, **values)


def load_soil_file(path: str | os.PathLike) -> dict[str, Soil]:
    """Read every soil set of a TOML file (top-level ``source`` string, one table per set)."""
    path = Path(path)
    data = read_toml(path, "soil file")
    source = data.pop("source", str(path))
    if not isinstance(source, str):
        raise SoftfallInputError(f"soil file {str(path)!r}: source = {source!r}: must be a "
                                 "string (where the sets come from)")
    sets = {name: soil_from_table(name, table, source, f"{path.name}: [{name}]")
            for name, table in data.items()}
    if not sets:
        raise SoftfallInputError(f"soil file {str(path)!r}: holds no soil set")
    return sets


def builtin_soils() -> dict[str, Soil]:
    """All soil sets shipped with softfall, by name."""
    sets: dict[str, Soil] = {}
    folder = resources.files("softfall").joinpath("data/soils")
    for entry in sorted(folder.iterdir(), key=lambda entry: entry.name):
        if entry.name.endswith(".toml"):
            with resources.as_file(entry) as path:
                sets.update(load_soil_file(path))
    return sets


def pick_soil(name: str, sets: dict[str, Soil]) -> Soil:
    """The set called `name`, or an error listing the valid names and the closest match."""
    if name in sets:
        return sets[name]
    close = difflib.get_close_matches(name, list(sets), n=1)
    hint = f" Did you mean {close[0]!r}?" if close else ""
    raise SoftfallInputError(
        f"soil set {name!r} is unknown.{hint} Valid names: {', '.join(sorted(sets))}"
    )


def get_soil(name: str) -> Soil:
    """The built-in soil set called `name` (see :func:`builtin_soils`)."""
    return pick_soil(name, builtin_soils())


def with_overrides(soil: Soil, table: dict, where: str) -> Soil:
    """`soil` with the ``"name [unit]"`` fields of `table` replacing its own; a soil whose
    moduli come from the density law gets them again at its new density and n (Eqs. 13-14)."""
    unknown_fields(table, set(SOIL_QUANTITIES) | OVERRIDE_TEXT_FIELDS, where,
                   plain=OVERRIDE_TEXT_FIELDS)
    values = read_quantities(table, SOIL_QUANTITIES, where)
    text = _text_fields(table, OVERRIDE_TEXT_FIELDS, where)
    if soil.moduli == "density-law":
        if "k_c" in values or "k_phi" in values:
            raise SoftfallInputError(f"{where}: soil {soil.name!r} takes k_c and k_phi from the "
                                     "density law (moduli = 'density-law'); do not give them")
        values["k_c"], values["k_phi"] = (float(v) for v in density_law_moduli(
            values.get("density", soil.density), values.get("n", soil.n)))
    return replace(soil, **values,
                   **text)
