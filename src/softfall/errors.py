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


class UnloadingLineWarning(UserWarning):
    """Wong's unloading stiffness was too soft to keep the soil from giving back energy."""


class CutShortWarning(UserWarning):
    """The run ended at ``t_end`` with the wheel still sinking: its last fall's deepest point
    was not reached, and its ``sinkage_max`` and ``force_max`` are those it had reached."""
