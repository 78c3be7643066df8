"""The soil as the fast engine meets it: the soil of each fall, the wheel's force by the chosen
law, Wong's unloading line and the case's shortest natural period. The equations themselves are
:mod:`softfall.equations`'; this module picks them by a case's parameter row."""

import math

import numpy as np
from numba import njit, types

from ..equations import DENSITY_LAW_RANGE, compiled
from .layout import CALLED, INLINED, S_DENSITY, SINKAGE, TABLE, VECTOR

DENSITY_LOW, DENSITY_HIGH = DENSITY_LAW_RANGE
# the equations, compiled (numba resolves a global function, not a namespace's attribute)
fall_soil, power, contact_half_angle = compiled.fall_soil, compiled.power, \
    compiled.contact_half_angle
triangular_force, triangular_exact_force = compiled.triangular_force, \
    compiled.triangular_exact_force
arc_force, arc_slope = compiled.arc_force, compiled.arc_slope
triangular_slope, triangular_exact_slope = compiled.triangular_slope, \
    compiled.triangular_exact_slope
unloading_slope, line_force = compiled.unloading_slope, compiled.line_force
line_extended = compiled.line_extended


#: soil_of_fall's argument types (see softfall.engine.cache.parts)
SOIL_OF_FALL_TYPES = (VECTOR, types.int64)


@njit(**CALLED)
def soil_of_fall(p, fall):
    """(density, unit weight, cohesion, k_c, k_phi, K, k_z, extrapolated) of a fall of the case
    `p`: :func:`softfall.equations.fall_soil`, and whether the density law is extrapolated."""
    change = int(p[25])
    soil = fall_soil(float(fall), change != 0, change == 1, p[26] != 0, p[19], p[14], p[15],
                        p[16], p[12], p[11], p[9], p[10], p[8], p[5], p[6], p[4], p[13])
    extrapolated = change == 1 and not (DENSITY_LOW <= soil[0] <= DENSITY_HIGH)
    return soil[0], soil[1], soil[2], soil[3], soil[4], soil[5], soil[6], extrapolated


@njit(**CALLED)
def store_soil(state, soil):
    """Put a fall's soil (:func:`soil_of_fall`) into a case's state record; returns whether the
    density law was extrapolated."""
    state[S_DENSITY], state[S_DENSITY + 1], state[S_DENSITY + 2] = soil[0], soil[1], soil[2]
    state[S_DENSITY + 3], state[S_DENSITY + 4], state[S_DENSITY + 5] = soil[3], soil[4], soil[5]
    state[S_DENSITY + 6] = soil[6]
    return soil[7]


@njit(**CALLED)
def shortest_period(p, k_z):
    """Shortest natural period [s] of a case: the suspension's relative mode, or the wheel on
    the soil linearised at its static sinkage (Eq. 24), as the reference engine's."""
    m_s, m_us, k_s, g, radius, n = p[0], p[1], p[2], p[4], p[5], p[8]
    omega_squared = k_s * (1.0 / m_s + 1.0 / m_us)
    s_static = min(((m_s + m_us) * g / k_z) ** (1.0 / (n + 0.5)), radius)
    tangent = (n + 0.5) * k_z * s_static ** (n - 0.5)
    return 2.0 * math.pi / math.sqrt(max(omega_squared, tangent / m_us))


#: shortest_periods' argument types (see softfall.engine.cache.parts)
SHORTEST_PERIODS_TYPES = (TABLE, VECTOR)


@njit(**CALLED)
def shortest_periods(parameters, out):
    """:func:`shortest_period` of each row of `parameters`, at its first fall's soil."""
    for case in range(parameters.shape[0]):
        first = np.int64(1)  # (typed: a literal would compile a variant of soil_of_fall)
        out[case] = shortest_period(parameters[case], soil_of_fall(parameters[case], first)[6])


def _law_force(law, s, radius, width, n, pressure_coefficient, k_z, nodes, weights):
    """Soil force [N] at sinkage s [m] by law 0 (Eq. 24), 1 (Eq. 17) or 2 (the arc)."""
    if s <= 0.0:
        return 0.0
    if law == 0:
        return triangular_force(s, k_z, n)
    theta_1 = contact_half_angle(min(s, radius), radius)  # past r the run stops at the event
    if theta_1 == 0.0:  # s/r below rounding, as in wheel_force
        return 0.0
    if law == 1:
        return triangular_exact_force(s, theta_1, width, pressure_coefficient, n)
    return arc_force(theta_1, radius, width, pressure_coefficient, n, nodes, weights)


law_force_inlined = njit(**INLINED)(_law_force)  # in the right-hand side
law_force = njit(**CALLED)(_law_force)  # elsewhere: a call, compiled once


@njit(**INLINED)
def stage_force(z_us, p, mode, surface, pressure_coefficient, k_z, line, nodes, weights):
    """Soil force on the wheel at depth z_us in a sinkage (virgin curve) or elastic (Wong's
    line: depth z_A, force F_A, slope; carried on past its release, where the stage ends) stage.
    (Scalars rather than the soil's tuple: numba passes the mixed tuple at ~100 ns a call.)"""
    if mode == SINKAGE:
        return law_force_inlined(int(p[23]), z_us - surface, p[5], p[6], p[8],
                                 pressure_coefficient, k_z, nodes, weights)
    return line_extended(line[0], line[1], line[2], z_us)


@njit(**CALLED)
def unloading_line(p, depth, pressure_coefficient, k_z, nodes, weights):
    """Wong's unloading line on the wheel from depth z_A [m] of a case `p` (Eq. 8, slope raised
    where it would cross the virgin curve, to its secant or its tangent, in closed form):
    (F_A, slope, raised)."""
    law, radius, width, n = int(p[23]), p[5], p[6], p[8]
    force = law_force(law, depth, radius, width, n, pressure_coefficient, k_z, nodes, weights)
    if law == 0:
        tangent = triangular_slope(force, depth, n)
    else:
        theta_1 = contact_half_angle(min(depth, radius), radius)
        if law == 1:
            tangent = triangular_exact_slope(force, depth, theta_1, radius, n)
        else:
            tangent = arc_slope(theta_1, radius, width, pressure_coefficient, n, nodes, weights)
    slope, raised = unloading_slope(force, pressure_coefficient * power(depth, n), depth,
                                       p[17], p[18], tangent)
    return force, slope, raised
