"""Units at the edges: field names carry their unit in brackets, e.g. ``"radius [m]"``.

Inside softfall everything is SI (m, kg, s, N, Pa). Input files name a unit per field; this
module parses ``"name [unit]"`` keys and converts the value once, on the way in.
"""

import re
import stat
import tomllib
from pathlib import Path

from .errors import SoftfallInputError

#: The largest input file read [bytes]: a scenario, a spec, a soil file or plate-test data.
MAX_INPUT_BYTES = 64 * 2**20


def read_text(path, what: str) -> str:
    """The text of file `path` (UTF-8), or a clear error naming `what` it was to be (also for a
    device or a pipe, which could be read without end, and for a file past 64 MiB)."""
    path = Path(path)
    try:
        info = path.stat()
        if not stat.S_ISREG(info.st_mode) and not stat.S_ISDIR(info.st_mode):
            raise SoftfallInputError(f"{what} {str(path)!r}: not a regular file (a device or a "
                                     "pipe?); give a file")
        if info.st_size > MAX_INPUT_BYTES:
            raise SoftfallInputError(f"{what} {str(path)!r}: {info.st_size / 2**20:.0f} MiB; an "
                                     f"input file may be at most {MAX_INPUT_BYTES // 2**20} MiB")
        data = path.read_bytes()
    except FileNotFoundError:
        raise SoftfallInputError(f"{what} {str(path)!r}: no such file") from None
    except IsADirectoryError:
        raise SoftfallInputError(f"{what} {str(path)!r}: is a folder, not a file") from None
    except OSError as error:
        raise SoftfallInputError(f"{what} {str(path)!r}: cannot be read ({error.strerror})"
                                 ) from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise SoftfallInputError(
            f"{what} {str(path)!r}: not UTF-8 text (byte 0x{data[error.start]:02x} at offset "
            f"{error.start}); save it as UTF-8") from None


def read_toml(path, what: str) -> dict:
    """The tables of TOML file `path`, or a clear error naming `what` it was to be."""
    text = read_text(path, what)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise SoftfallInputError(f"{what} {str(path)!r}: not valid TOML ({error})") from None


#: For each kind of quantity, the accepted units and their factor to SI.
UNITS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "cm": 1e-2, "mm": 1e-3},
    "mass": {"kg": 1.0, "g": 1e-3},
    "time": {"s": 1.0, "ms": 1e-3},
    "acceleration": {"m/s^2": 1.0},
    "stiffness": {"N/m": 1.0, "kN/m": 1e3},
    "damping": {"N s/m": 1.0, "kN s/m": 1e3},
    "pressure": {"Pa": 1.0, "kPa": 1e3, "N/m^2": 1.0, "kN/m^2": 1e3},
    "density": {"kg/m^3": 1.0, "g/cm^3": 1e3},
    "angle": {"deg": 1.0},
    "dimensionless": {"-": 1.0},
    # Bekker moduli (docs/model.md): k_c in N/m^(n+1), k_phi in N/m^(n+2).
    "k_c": {"N/m^(n+1)": 1.0, "kN/m^(n+1)": 1e3},
    "k_phi": {"N/m^(n+2)": 1.0, "kN/m^(n+2)": 1e3},
    # Wong's unloading moduli (Eq. 8): k_A = k_0 + k_uA z_A is a pressure per length.
    "k_0": {"N/m^3": 1.0, "kN/m^3": 1e3},
    "k_uA": {"N/m^4": 1.0, "kN/m^4": 1e3},
}

_KEY = re.compile(r"[ \t]*([A-Za-z_][A-Za-z0-9_]*)[ \t]*(?:\[([^\]\n]*)\])?[ \t]*")


def split_key(key: str) -> tuple[str, str | None]:
    """Split ``"radius [m]"`` into ``("radius", "m")``; a key without brackets has unit None."""
    match = _KEY.fullmatch(key)
    if not match:
        raise SoftfallInputError(f"field {key!r}: not of the form 'name [unit]'")
    return match.group(1), (match.group(2).strip() if match.group(2) is not None else None)


def to_si(field: str, value: float, unit: str | None, kind: str) -> float:
    """Convert `value` given in `unit` to SI for a quantity of `kind`, or name what is allowed."""
    allowed = UNITS[kind]
    if unit is None:
        raise SoftfallInputError(
            f"field {field!r}: needs a unit in brackets, one of {', '.join(allowed)}"
        )
    if unit not in allowed:
        raise SoftfallInputError(
            f"field {field!r}: unit {unit!r} is not allowed here; use one of {', '.join(allowed)}"
        )
    return value * allowed[unit]


def read_quantities(table: dict, schema: dict[str, tuple[str, str]], where: str) -> dict:
    """Read the ``"name [unit]"`` fields of a TOML table into SI floats.

    `schema` maps each allowed name to ``(kind, rule)``, `kind` a key of :data:`UNITS` and
    `rule` the name of the quantity's rule in :data:`softfall.rules.RULES`, checked on the SI
    value. Keys of `table` that are not quantities (no bracket and not in `schema`) are left to
    the caller. Returns ``{name: value}``.
    """
    from .rules import FINITE, RULES

    values = {}
    for key, raw in table.items():
        name, unit = split_key(key)
        if name not in schema:
            continue
        kind, rule = schema[name]
        field = f"{where}.{key}" if where else key
        value = to_si(field, FINITE.check(field, raw), unit, kind)
        RULES[rule].check_si(field, raw, value, next(iter(UNITS[kind])))
        if name in values:
            raise SoftfallInputError(f"{where}: field {name!r} is given twice")
        values[name] = value
    return values


def unknown_fields(table: dict, known: set[str], where: str, plain=frozenset()) -> None:
    """Raise naming the first key of `table` whose name is not in `known`, with the closest one,
    or that gives a unit to a field of `plain` (a text, choice or count, read by its name)."""
    import difflib

    for key in table:
        name = split_key(key)[0]
        if name in plain and key != name:
            raise SoftfallInputError(f"{where}: field {key!r} takes no unit; write it as {name}")
        if name not in known:
            close = difflib.get_close_matches(name, sorted(known), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise SoftfallInputError(
                f"{where}: unknown field {key!r}{hint} Allowed: {', '.join(sorted(known))}"
            )
