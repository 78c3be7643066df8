"""The paper's two drawings, redrawn: the wheel's free-body diagram with the triangular stress
(Fig. 7) and the quarter-rover model (Fig. 9).

Each function returns ``(Figure, DataFrame)`` like :mod:`softfall.plots`; the table lists the
symbols drawn and what they stand for, so the figure's CSV says what its labels mean. The
geometry is to scale where it is the model's (the contact angle follows from the sinkage by
``theta_1 = arccos(1 - z_m / r)``); masses, spring and damper are symbols.
"""

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.patches import Circle, FancyArrowPatch, Polygon, Rectangle

SOIL_COLOUR = "#d9c38c"


def _arrow(axes, start, end, colour="k", **style):
    axes.add_patch(FancyArrowPatch(start, end, arrowstyle="-|>", mutation_scale=12,
                                   color=colour, lw=1.4, zorder=3, **style))


def _dimension(axes, start, end, label, offset=(0.0, 0.0)):
    axes.add_patch(FancyArrowPatch(start, end, arrowstyle="<|-|>", mutation_scale=9,
                                   color="0.25", lw=1.0, zorder=3))
    middle = (np.add(start, end) / 2) + offset
    axes.text(*middle, label, ha="center", va="center", fontsize=11,
              bbox=dict(fc="white", ec="none", pad=1))


def wheel_free_body(radius=1.0, sinkage=0.25):
    """Fig. 7: a) the rigid wheel sunk by z_m, with its weight, the suspension's load and the
    soil's normal stress; b) the stress along the contact arc replaced by an isosceles triangle
    peaking at S_m under the wheel's centre (Eq. 15 with theta_1 = -theta_2)."""
    theta_1 = float(np.arccos(1 - sinkage / radius))
    figure = Figure(figsize=(9.0, 4.4), layout="constrained")
    left, right = figure.subplots(ncols=2, width_ratios=(1.15, 1))
    centre = np.array([0.0, radius - sinkage])  # the soil surface is y = 0
    left.add_patch(Rectangle((-1.8 * radius, -1.6 * radius), 3.6 * radius, 1.6 * radius,
                             fc=SOIL_COLOUR, ec="none", zorder=0))
    left.add_patch(Circle(centre, radius, fc="white", ec="k", lw=1.6, zorder=2))
    left.plot(*centre, "k.", zorder=3)
    angles = np.linspace(-theta_1, theta_1, 13)
    peak = 0.55 * radius
    for angle in angles:  # normal stress on the rim, triangular in theta
        stress = peak * (1 - abs(angle) / theta_1)
        rim = centre + radius * np.array([np.sin(angle), -np.cos(angle)])
        outward = np.array([np.sin(angle), -np.cos(angle)])
        if stress > 1e-9:
            _arrow(left, rim + outward * stress, rim, colour="tab:red")
    left.axhline(0.0, color="0.3", lw=1)
    _dimension(left, centre, centre + radius * np.array([-np.sin(0.9), np.cos(0.9)]), "r",
               offset=(-0.08, 0.0))
    _dimension(left, (1.25 * radius, 0.0), (1.25 * radius, -sinkage), "z_m", offset=(0.2, 0))
    for sign, name in ((1, "θ₁"), (-1, "θ₂")):
        rim = centre + radius * np.array([sign * np.sin(theta_1), -np.cos(theta_1)])
        left.plot([centre[0], rim[0]], [centre[1], rim[1]], color="0.4", lw=0.8, ls="--")
        left.text(centre[0] + sign * 0.22 * radius, centre[1] - 0.45 * radius, name,
                  ha="center", fontsize=11)
    left.plot([0, 0], [centre[1], centre[1] - radius], color="0.4", lw=0.8, ls="--")
    _arrow(left, centre + (-0.55 * radius, 0.2 * radius), centre + (-0.55 * radius, -0.3 * radius))
    left.text(-0.5 * radius, centre[1] + 0.05 * radius, "W", fontsize=11, zorder=3)
    _arrow(left, centre + (0, 1.3 * radius), centre + (0, 1.02 * radius))
    left.text(0.08 * radius, centre[1] + 1.15 * radius, "suspension", fontsize=9)
    _arrow(left, (-1.4 * radius, -1.2 * radius), (-1.4 * radius, -0.45 * radius),
           colour="tab:red")
    left.text(-1.35 * radius, -0.85 * radius, " F_z", color="tab:red", fontsize=11)
    left.text(-1.75 * radius, -1.5 * radius, "soft soil", fontsize=9)
    left.set(xlim=(-1.8 * radius, 1.8 * radius), ylim=(-1.6 * radius, 2.1 * radius),
             aspect="equal", title="a) free body of the rigid wheel")
    left.set_axis_off()

    theta = np.linspace(-theta_1, theta_1, 201)
    triangle = 1 - np.abs(theta) / theta_1
    right.add_patch(Polygon([(-np.degrees(theta_1), 0), (0, 1), (np.degrees(theta_1), 0)],
                            fc="tab:red", alpha=0.2, ec="tab:red"))
    right.plot(np.degrees(theta), triangle, color="tab:red", label="S_n(θ), Eq. (15)")
    right.annotate("S_m", (0, 1), (8, 1.02), fontsize=11)
    right.set_xticks([-np.degrees(theta_1), 0, np.degrees(theta_1)], ["θ₂ = -θ₁", "0", "θ₁"])
    right.set_yticks([0, 1], ["0", "S_m"])
    right.set(xlabel="angle from the vertical under the centre θ", ylabel="normal stress S_n",
              title="b) equivalent triangular stress", ylim=(0, 1.2))
    right.grid(alpha=0.3)
    right.legend(loc="upper right", fontsize=9)
    figure.suptitle("Fig. 7: rigid wheel on soft soil (drawn at z_m / r = "
                    f"{sinkage / radius:g}, θ₁ = {np.degrees(theta_1):.0f}°)")
    symbols = pd.DataFrame([
        ("r", "wheel radius"), ("z_m", "sinkage of the wheel's lowest point"),
        ("theta_1, theta_2", "front and rear contact angles, theta_2 = -theta_1"),
        ("S_m", "peak of the triangular normal stress, under the centre"),
        ("F_z", "the soil's vertical force on the wheel, Eqs. (16-24)"),
        ("W", "the wheel's weight m_us g (the suspension's load acts on the axle)"),
    ], columns=["symbol", "meaning"])
    return figure, symbols


def _spring(axes, x, bottom, top, turns=6, width=0.12):
    heights = np.linspace(bottom, top, 2 * turns + 3)
    xs = [x] + [x + (width if i % 2 else -width) for i in range(2 * turns + 1)] + [x]
    axes.plot(xs, heights, color="k", lw=1.3)


def _damper(axes, x, bottom, top, width=0.12):
    middle = (bottom + top) / 2
    axes.plot([x, x], [bottom, middle - 0.05], color="k", lw=1.3)
    axes.plot([x - width, x - width, x + width, x + width],
              [middle + 0.15, middle - 0.15, middle - 0.15, middle + 0.15], color="k", lw=1.3)
    axes.plot([x - 0.8 * width, x + 0.8 * width], [middle - 0.05, middle - 0.05], color="k",
              lw=2.5)
    axes.plot([x, x], [middle - 0.05, top], color="k", lw=1.3)


def quarter_rover():
    """Fig. 9: the quarter rover of Eqs. (25-26): sprung mass on a linear spring and damper
    above the rigid wheel, which meets the soil through the nonlinear spring of Eq. (24).
    Displacements ``z_s``, ``z_us`` count downward from first contact."""
    figure = Figure(figsize=(6.0, 5.6), layout="constrained")
    axes = figure.subplots()
    axes.add_patch(Rectangle((-0.6, 2.0), 1.2, 0.55, fc="#cfe0f3", ec="k", lw=1.4))
    axes.text(0, 2.27, "m_s", ha="center", va="center", fontsize=13)
    _spring(axes, -0.3, 1.05, 2.0)
    axes.text(-0.52, 1.5, "k_s", ha="right", va="center", fontsize=12)
    _damper(axes, 0.3, 1.05, 2.0)
    axes.text(0.5, 1.5, "c_s", ha="left", va="center", fontsize=12)
    axes.plot([-0.45, 0.45], [1.05, 1.05], color="k", lw=1.4)
    axes.add_patch(Circle((0, 0.6), 0.45, fc="0.85", ec="k", lw=1.4))
    axes.text(0, 0.6, "m_us", ha="center", va="center", fontsize=13)
    axes.add_patch(Rectangle((-1.2, -0.45), 2.4, 0.3, fc=SOIL_COLOUR, ec="none"))
    _spring(axes, 0.0, -0.15, 0.15, turns=3, width=0.08)
    axes.text(0.15, -0.05, "k_z, n (Eq. 24): F_z = k_z z^(n+1/2)", fontsize=9)
    for height, name in ((2.27, "z_s"), (0.6, "z_us")):
        axes.plot([0.9, 1.1], [height, height], color="0.3", lw=1)
        _arrow(axes, (1.0, height), (1.0, height - 0.4))
        axes.text(1.07, height - 0.25, name, fontsize=12)
    _arrow(axes, (-1.0, 2.5), (-1.0, 2.0))
    axes.text(-0.95, 2.3, "g", fontsize=12)
    axes.text(-1.15, -0.38, "soft soil", fontsize=9)
    axes.set(xlim=(-1.25, 1.5), ylim=(-0.5, 2.7), aspect="equal",
             title="Fig. 9: quarter-rover model (displacements positive downward)")
    axes.set_axis_off()
    symbols = pd.DataFrame([
        ("m_s", "sprung mass: a quarter of the platform"), ("m_us", "unsprung mass: the wheel"),
        ("k_s", "suspension stiffness"), ("c_s", "suspension damping"),
        ("z_s, z_us", "displacements of the two masses, downward, 0 at first contact"),
        ("k_z, n", "the soil as a nonlinear spring, F_z = k_z z^(n+1/2) (Eq. 24)"),
    ], columns=["symbol", "meaning"])
    return figure, symbols
