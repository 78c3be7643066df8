"""Errors and warnings raised by softfall.

Every error about user input names the field, the value and what is allowed, so that the CLI can
print it on one line and exit with status 2.
"""


class SoftfallInputError(ValueError):
    """Bad user input: a scenario field, a soil set, a CLI argument."""


class SinkageBeyondRadiusError(SoftfallInputError):
    """The wheel sank deeper than its radius, where no force law of the model holds
    (docs/model.md)."""


class ContactAngleWarning(UserWarning):
    """The contact half-angle passed 45 degrees, past the validity of the triangular laws."""


class ExtrapolationWarning(UserWarning):
    """A fitted law (the density law, Eqs. 13-14) was used outside the range it was fitted on."""


def require_finite(field: str, value, *, positive: bool = False, nonnegative: bool = False):
    """Return `value` as float, or raise SoftfallInputError naming `field`, `value` and the rule."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SoftfallInputError(
            f"{field} = {value!r}: must be a number, got {type(value).__name__}"
        )
    value = float(value)
    if value != value or value in (float("inf"), float("-inf")):
        raise SoftfallInputError(f"{field} = {value!r}: must be a finite number")
    if positive and not value > 0:
        raise SoftfallInputError(f"{field} = {value!r}: must be > 0")
    if nonnegative and not value >= 0:
        raise SoftfallInputError(f"{field} = {value!r}: must be >= 0")
    return value


class UnloadingLineWarning(UserWarning):
    """Wong's unloading stiffness was too soft to keep the soil from giving back energy."""
