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
    energy = (0.5 * p[0] * y[2] ** 2 + 0.5 * p[1] * y[3] ** 2
              + 0.5 * p[2] * (y[0] - y[1] - x_eq) ** 2 + 0.5 * rest[0] * (y[1] - rest[1]) ** 2)
    return rest[2] - energy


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
