"""``result.plot``: the figures of one result, as pandas' plot accessor gives a DataFrame's.

Each method draws one figure and returns its matplotlib Axes; ``axes.figure`` is the Figure,
which ``savefig`` writes and which a notebook shows once matplotlib's inline support is on
(``%matplotlib inline``, or any import of pyplot). The displacement and force figures are
those of :mod:`softfall.plots` (the paper's Figs. 10-15), titled after the result's scenario;
the energy figure is drawn here, as :mod:`softfall.plots` has none for one result.
"""

from matplotlib.axes import Axes
from matplotlib.figure import Figure

from . import plots

#: The energy terms drawn by :meth:`ResultPlots.energy`, with their labels.
ENERGY_TERMS = {"kinetic [J]": "kinetic", "spring [J]": "spring", "gravity [J]": "gravity",
                "soil_work [J]": "work on the soil", "damper_work [J]": "work in the damper",
                "impact_loss [J]": "lost at touch-downs", "total [J]": "sum"}


class ResultPlots:
    """The figures of a :class:`~softfall.results.SimulationResult` (``result.plot``)."""

    def __init__(self, result):
        self._result = result

    def _titled(self, figure: Figure, what: str) -> Axes:
        axes = figure.axes[0]
        axes.set_title(f"{what}: {self._result.scenario.name}")
        return axes

    def displacements(self, body_offset: float = 0.2) -> Axes:
        """Sprung-mass and wheel displacement against time, with each fall's points 1-4
        (touch, deepest, lift-off, apex) as in the paper's Figs. 10-11; the sprung mass is also
        drawn `body_offset` [m] above the wheel."""
        figure, _ = plots.displacements(self._result, 0, "", body_offset)
        return self._titled(figure, "displacements")

    def force_time(self) -> Axes:
        """Soil force on the wheel against time (the paper's Figs. 12-13)."""
        figure, _ = plots.force_time(self._result, 0, "")
        return self._titled(figure, "soil force")

    def force_sinkage(self) -> Axes:
        """Soil force against sinkage while sinking, each fall's work shaded (Figs. 14-15)."""
        figure, _ = plots.force_sinkage(self._result, 0, "")
        return self._titled(figure, "force against sinkage")

    def energy(self) -> Axes:
        """The energy audit against time: every term and their sum, which stays at the energy
        of first contact (the residual is ``result.energy_residual``)."""
        energy = self._result.energy
        figure = Figure(figsize=(8.0, 4.2), layout="constrained")
        axes = figure.subplots()
        for column, label in ENERGY_TERMS.items():
            total = column == "total [J]"
            axes.plot(energy["time [s]"], energy[column], label=label,
                      color="k" if total else None, lw=2 if total else None)
        axes.set(xlabel="time t [s]", ylabel="energy [J]")
        axes.legend(fontsize=8, ncols=2)
        axes.grid(alpha=0.3)
        return self._titled(figure, "energy audit")
