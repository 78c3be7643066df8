"""Where the stages end: the event functions (signed distances to a stage's boundaries), their
slopes where known, and the root finder that puts a boundary to rounding."""

import math

from numba import njit, types

from .closed_forms import (
    dwell_state,
    flight_acceleration,
    flight_jerk,
    flight_state,
    held_load_rates,
    load,
)
from .dop853 import dense, dense_slope
from .layout import CALLED, INLINED, LOAD_TOLERANCE, TABLE, VECTOR

#: Event kinds: the wheel's velocity (deepest point, apex), its depth relative to a level, the
#: load on the soil relative to a level (pull-out; sinking again), the rest margins of dwell
#: and of Wong's line; SPEED_TURN, the wheel's acceleration on the dense output (the slope of
#: its speed there, whose zero is the least speed); WHEEL_ACCELERATION, the wheel's in flight
#: (whose zeros cut a flight's pieces).
WHEEL_SPEED, WHEEL_DEPTH, LOAD, DWELL_REST, LINE_REST, WHEEL_ACCELERATION, SPEED_TURN = range(7)
#: Where a state comes from: a step's dense output, a dwell or a flight.
ON_STEP, IN_DWELL, IN_FLIGHT = 0, 1, 2
#: The value an event function is given at the start of a piece that starts on its boundary
#: (where it is zero, or rounding): the piece is not past it yet.
STAND_IN = 1e-300


@njit(**INLINED)
def line_energy(y, p, x_eq, rest):
    """Energy [J] of the two masses on Wong's line about their equilibrium (kinetic, the
    suspension's spring about its static stretch x_eq, the line's about z_eq = rest[1], of
    slope rest[0]), which never grows there: the damper only takes from it."""
    return (0.5 * p[0] * y[2] ** 2 + 0.5 * p[1] * y[3] ** 2
            + 0.5 * p[2] * (y[0] - y[1] - x_eq) ** 2 + 0.5 * rest[0] * (y[1] - rest[1]) ** 2)


@njit(**INLINED)
def event_value(kind, y, p, level, x_eq, rest):
    """Event functions of the stages, as signed distances to the boundary."""
    if kind == WHEEL_SPEED:
        return y[3]
    if kind == WHEEL_DEPTH:
        return y[1] - level
    if kind == LOAD:  # load on the soil minus `level` (pull-out, sinking again: dwell_stage)
        return load(y, p) - level
    if kind == WHEEL_ACCELERATION:
        return flight_acceleration(y, p)
    if kind == DWELL_REST:  # Cauchy-Schwarz bound on the sprung mass's oscillation, inside
        # the dwell's band: pull-out below -LOAD_TOLERANCE W, sinking again above `level`
        energy = 0.5 * p[0] * y[2] ** 2 + 0.5 * p[2] * (y[0] - y[1] - x_eq) ** 2
        bound = math.sqrt(2.0 * energy * (p[2] + p[3] ** 2 / p[0]))
        weight = (p[0] + p[1]) * p[4]
        return min(weight + LOAD_TOLERANCE * weight - bound, level - weight - bound)
    # LINE_REST: rest margin on Wong's elastic line; rest = (slope, z_eq, threshold)
    return rest[2] - line_energy(y, p, x_eq, rest)


@njit(**CALLED)
def event_slope(mode, kind, y, p):
    """Time derivative of an event function in flight or dwell, where the closed form gives it
    (Eqs. 25-26, with F = 0 in flight and v_us = 0 in dwell); NaN elsewhere (rest margins)."""
    if mode == IN_FLIGHT and kind == WHEEL_SPEED:
        return flight_acceleration(y, p)
    if mode == IN_FLIGHT and kind == WHEEL_DEPTH:
        return y[3]
    if mode == IN_FLIGHT and kind == WHEEL_ACCELERATION:
        return flight_jerk(y, p)
    if mode == IN_DWELL and kind == LOAD:
        return held_load_rates(y, p)[0]
    return math.nan


@njit(**INLINED)
def crossed(before, after, direction):
    """Whether an event went from `before` to `after` through zero in `direction` (+1: up);
    a zero after counts as crossed, a zero before as not yet."""
    return (before < 0.0 <= after) if direction > 0 else (before > 0.0 >= after)


@njit(**CALLED)
def state_at(mode, x, y0, rcont, p, out):
    """State at `x`: dense output at theta = x of a step (ON_STEP), or x seconds into a dwell or
    a flight from y0."""
    if mode == ON_STEP:
        dense(x, y0, rcont, out)
    elif mode == IN_DWELL:
        dwell_state(x, y0, p, out)
    else:
        flight_state(x, y0, p, out)


@njit(**INLINED)
def dense_bernstein(x, w, y0, rcont, i, scan):
    """The Bernstein coefficients of degree 7 of component i of a step's dense output
    (:func:`softfall.engine.dop853.dense`) on theta in [x, x + w], into column 0 of the 8 rows
    of `scan`: its nested product formed with theta and 1 - theta as the linear polynomials
    they are there. The first and last are its values at x and x + w."""
    degree = 0
    scan[0, 0] = 0.0
    for row in range(rcont.shape[0] - 1, -1, -1):
        for j in range(degree + 1):
            scan[j, 0] += rcont[row, i]
        if (rcont.shape[0] - 1 - row) % 2 == 0:
            start, end = x, x + w
        else:
            start, end = 1.0 - x, 1.0 - x - w
        scan[degree + 1, 0] = 0.0  # times a linear factor, one degree up
        share = 1.0 / (degree + 1)
        for j in range(degree + 1, 0, -1):
            scan[j, 0] = ((degree + 1 - j) * start * scan[j, 0]
                          + j * end * scan[j - 1, 0]) * share
        scan[0, 0] *= start
        degree += 1
    for j in range(degree + 1):
        scan[j, 0] += y0[i]


@njit(**INLINED)
def line_rate(form, p, slope):
    """The time derivative, on Wong's line, of a linear form of the state's deviations from
    equilibrium (v_s, v_us, the suspension's, the line's): that form, as a 4-tuple. (On the line,
    Eqs. 25-26 with the soil force of Wong's line, Eq. 8, less their equilibrium:
    a_s = (-k_s d_s - c (v_s - v_us)) / m_s, a_us = (k_s d_s + c (v_s - v_us) - S d_us) / m_us,
    d_s' = v_s - v_us, d_us' = v_us.)"""
    m_s, m_us, k_s, c = p[0], p[1], p[2], p[3]
    f_s, f_us = form[0], form[1]
    return ((c * (f_us / m_us - f_s / m_s) + form[2]),
            (c * (f_s / m_s - f_us / m_us) - form[2] + form[3]),
            (k_s * (f_us / m_us - f_s / m_s)),
            (-slope * f_us / m_us))


@njit(**CALLED)
def line_forms(p, slope, forms):
    """Into the rows of `forms`: the linear forms (:func:`line_rate`) of the second, third and
    fourth time derivatives of the wheel's speed on a Wong line of `slope` S [N/m], and in
    column 4 of the first row the fourth's sum l_i^2 / w_i over the energy's weights w (m_s,
    m_us, k_s, S): what :func:`line_speed_keeps_sign` needs, once a stage."""
    form = line_rate((0.0, 1.0, 0.0, 0.0), p, slope)
    for row in range(3):
        form = line_rate(form, p, slope)
        for i in range(4):
            forms[row, i] = form[i]
    forms[0, 4] = (form[0] ** 2 / p[0] + form[1] ** 2 / p[1] + form[2] ** 2 / p[2]
                   + form[3] ** 2 / slope)


@njit(**CALLED)
def line_speed_keeps_sign(start, y, y_new, a_start, a_end, h, p, x_eq, rest, forms):
    """Whether the wheel's speed surely keeps its sign through a step of h [s] on Wong's line
    from y (speed `start`, acceleration `a_start`) to y_new (`a_end`), so that no turn need be
    looked for inside it (:func:`first_turn`).

    On the line the two masses are a linear damped oscillator about their equilibrium (the
    suspension's static stretch x_eq, the line's z_eq = rest[1]; slope S = rest[0]), whose
    energy E about it (:func:`line_energy`) never grows. Each time derivative of the wheel's
    speed is a linear form l of the state's deviations (:func:`line_forms`): the second and
    third are known at the step's ends, and the fourth is at most sqrt(2 E sum l_i^2 / w_i)
    all through the step (Cauchy and Schwarz in the energy's weights w: m_s, m_us, k_s, S).
    Taylor's bound from each end over half the step then holds the speed (signed as the
    start's) above zero in each half, or does not say. (Of the steps on the line of random
    Wong cases whose ends' speeds have one sign, a third-order bound said nothing for 22 %,
    mostly where the sprung mass's energy dwarfs the wheel's swing; this one for 6 %, next to
    the turns.)"""
    z_eq = rest[1]
    side = 1.0 if start > 0.0 else -1.0
    if not side * y_new[3] > 0.0:
        return False
    half = 0.5 * h
    remainder = math.sqrt(2.0 * line_energy(y, p, x_eq, rest) * forms[0, 4]) * half ** 4 / 24.0
    for end in range(2):  # (from the end, back in time: odd derivatives change sign)
        state, speed, rate, back = (y, start, a_start, 1.0) if end == 0 else \
            (y_new, y_new[3], a_end, -1.0)
        deviations = (state[2], state[3], state[0] - state[1] - x_eq, state[1] - z_eq)
        second = third = 0.0
        for i in range(4):
            second += forms[0, i] * deviations[i]
            third += forms[1, i] * deviations[i]
        if not (side * speed + min(0.0, side * back * rate) * half
                + min(0.0, side * second) * half ** 2 / 2.0
                + min(0.0, side * back * third) * half ** 3 / 6.0 - remainder) > 0.0:
            return False
    return True


#: The narrowest part of a step that first_turn looks into (a pair of turns closer than this
#: is a graze of the speed on zero, seen only if the part's ends show it).
NARROWEST_PART = 2.0 ** -30


@njit(**CALLED)
def first_turn(start, y0, y_new, rcont, scan, tolerance):
    """The wheel's first turn in a step: the first point where its speed (component 3 of the
    step's dense output, `start` at the step's start, nonzero) reaches zero or passes it, as a
    bracket (lo, hi, speed at lo, speed at hi); hi > 1 if there is none.

    The step's ends alone miss a turn and its way back inside one step. Here the step is looked
    into in dyadic parts, left to right, on the Bernstein coefficients of the speed in each
    (:func:`dense_bernstein`). The polynomial lies in their convex hull, and it has at most as
    many roots inside a part as they change sign (Descartes' rule of signs in the Bernstein
    basis). So a part whose coefficients keep the start's sign holds no turn; one with a single
    change of sign holds exactly one (the bracket); one with more is halved, down to
    NARROWEST_PART. (A step with a single change over it gives the bracket [0, 1], as the signs
    at its ends.) Coefficients within the speed's `tolerance` of zero count as zero: a turn and
    back by less than the integrator resolves (a wheel at rest to rounding) is seen only where
    the step's ends show it, as before this scan."""
    side = 1.0 if start > 0.0 else -1.0
    x, w = 0.0, 1.0
    while x < 1.0:
        dense_bernstein(x, w, y0, rcont, 3, scan)
        if x == 0.0:
            scan[0, 0] = start
        changes, last = 0, 1.0
        for j in range(8):
            value = side * scan[j, 0]
            if abs(value) > tolerance and (value > 0.0) != (last > 0.0):
                changes, last = changes + 1, value
        end = side * scan[7, 0]
        if changes == 1 or (changes == 0 and end == 0.0) or (changes > 1 and w <= NARROWEST_PART
                                                             and end <= 0.0):
            # (the speed at the part's ends: its first and last coefficients, the step's own
            # at the step's end)
            g_lo, g_hi = scan[0, 0], y_new[3] if x + w == 1.0 else scan[7, 0]
            if side * g_lo > 0.0 >= side * g_hi:
                return x, x + w, g_lo, g_hi
        elif changes > 1 and w > NARROWEST_PART:
            w *= 0.5
            continue
        x += w
        while w < 1.0 and math.floor(x / (2.0 * w)) == x / (2.0 * w):
            w *= 2.0
    if side * start > 0.0 >= side * y_new[3]:  # (the ends' signs, where rounding hid it inside)
        return 0.0, 1.0, start, y_new[3]
    return 2.0, 2.0, 0.0, 0.0


#: root's argument types (see softfall.engine.cache.parts)
ROOT_TYPES = (types.int64, types.float64, types.float64, types.float64, types.float64, VECTOR,
              TABLE, VECTOR, types.int64, types.float64, types.float64, VECTOR, VECTOR,
              types.float64)


@njit(**CALLED)  # (a call: inlined, the compile is longer)
def root(mode, lo, hi, g_lo, g_hi, y0, rcont, p, kind, level, x_eq, rest, probe, tolerance):
    """The event (kind, level) between lo and hi, where it changes sign: Newton's method kept
    inside the bracket where the event's slope is known (closed forms; on the dense output the
    velocity and the depth), else Illinois' secant. Newton's points are aimed half a tolerance
    past the boundary, so that once converged the next point closes the bracket.

    Returns the end of the final bracket past the boundary (the event is then over); a zero
    counts as not yet crossed, so a piece that starts on its boundary finds the crossing inside.
    The side past the boundary is g_hi's sign, or, where g_hi is zero (a zero at the end counts
    as crossed, :func:`crossed`), the side opposite g_lo's.
    """
    past_positive = g_hi > 0.0 if g_hi != 0.0 else not g_lo > 0.0
    side = 0
    nudge = True
    newton = math.nan
    for _ in range(200):
        mid = newton + 0.5 * tolerance
        if not lo < mid < hi:
            mid = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
        if not lo + tolerance < mid < hi - tolerance:
            # the secant stalls at an end whose value is (nearly) zero: a point a tolerance
            # inside it closes the bracket if the root is that close; if it did not, or if the
            # end is a piece's start on its boundary (value STAND_IN, not to be taken for the
            # event), bisect
            near_lo = mid < 0.5 * (lo + hi)
            end = abs(g_lo if near_lo else g_hi)
            if nudge and (end == 0.0 or end > STAND_IN):
                mid = lo + tolerance if near_lo else hi - tolerance
                nudge = False
            else:
                mid = 0.5 * (lo + hi)
        else:
            nudge = True
        state_at(mode, mid, y0, rcont, p, probe)
        g_mid = (dense_slope(mid, rcont, 3) if kind == SPEED_TURN
                 else event_value(kind, probe, p, level, x_eq, rest))
        if mode == ON_STEP:
            slope = dense_slope(mid, rcont, 3 if kind == WHEEL_SPEED else 1) \
                if kind <= WHEEL_DEPTH else math.nan
        else:
            slope = event_slope(mode, kind, probe, p)
        newton = mid - g_mid / slope  # NaN: no slope, or flat
        if g_mid != 0.0 and (g_mid > 0) == past_positive:  # a zero counts as not yet crossed
            hi, g_hi = mid, g_mid
            if side == 1:
                g_lo *= 0.5
            side = 1
        else:
            lo, g_lo = mid, g_mid
            if side == -1:
                g_hi *= 0.5
            side = -1
        if hi - lo < tolerance or (hi == mid and 0.0 <= hi - newton < tolerance):
            break  # (or Newton puts the boundary within the tolerance before a point past it)
    return hi
