"""What a running case records: its samples (with the energy audit at each) and its falls."""

import math

import numpy as np
from numba import njit, types

from .closed_forms import dwell_state, flight_state, load
from .layout import (
    CALLED,
    DWELL,
    INLINED,
    PULL_OUT,
    SERIES_DETAIL,
    TABLE,
    VECTOR,
)


@njit(**INLINED)
def sample(t, y, force, sinkage, stage, fall, impact, p, e0, audit, samples, n_samples):
    """Audit the energy at one sample (docs/model.md) and record it if there is room.

    `audit` holds the largest deviation from the energy at first contact and the largest term.
    Returns the number of samples recorded.
    """
    m_s, m_us, k_s, g = p[0], p[1], p[2], p[4]
    kinetic = 0.5 * m_s * y[2] ** 2 + 0.5 * m_us * y[3] ** 2
    spring = 0.5 * k_s * (y[0] - y[1]) ** 2
    gravity = -g * (m_s * y[0] + m_us * y[1])
    audit[1] = max(audit[1], kinetic, spring, abs(gravity), abs(y[4]), abs(y[5]), impact)
    audit[0] = max(audit[0], abs(kinetic + spring + gravity + y[4] + y[5] + impact - e0))
    if n_samples < samples.shape[0]:
        row = samples[n_samples]
        row[0], row[1], row[2], row[3], row[4], row[5] = t, y[0], y[1], y[2], y[3], force
        row[6], row[7], row[8], row[9], row[10], row[11] = (sinkage, stage, fall, y[4], y[5],
                                                            impact)
        return n_samples + 1
    return n_samples


#: interior_samples' argument types (see softfall.engine.cache.parts)
INTERIOR_SAMPLES_TYPES = (types.int64, types.float64, types.float64, types.float64,
                          types.float64, VECTOR, VECTOR, types.float64, types.float64,
                          types.float64, types.float64, VECTOR, TABLE, types.int64, VECTOR)


@njit(**CALLED)
def interior_samples(mode, t0, ta, tb, resolution, y_start, p, surface, count, impact, e0,
                     audit, samples, n_samples, state):
    """Record evenly spaced states inside the closed-form piece [ta, tb] of a dwell (mode 1) or
    a flight (mode 2) that started at t0 from y_start, SERIES_DETAIL per `resolution` of its
    length, so that plots of it are smooth (the engine needs only its ends). Returns the
    samples recorded so far and how many this piece adds to those needed."""
    parts = SERIES_DETAIL * math.ceil((tb - ta) / resolution)
    for k in range(1, parts):
        x = ta + (tb - ta) * k / parts
        if mode == 1:
            dwell_state(x, y_start, p, state)
        else:
            flight_state(x, y_start, p, state)
        force, sinkage, stage = 0.0, 0.0, PULL_OUT
        if mode == 1:
            force, sinkage, stage = load(state, p), max(state[1] - surface, 0.0), DWELL
        n_samples = sample(t0 + x, state, force, sinkage, stage, count, impact, p, e0, audit,
                           samples, n_samples)
    return n_samples, parts - 1


@njit(**CALLED)
def open_fall(row, number, t, y, surface, soil):
    """Open fall `number` in its record `row` at its touch-down (time t, state y): the speeds,
    the sinkage there (also its deepest so far), the soil work so far and its soil."""
    for i in range(row.size):
        row[i] = np.nan
    row[0], row[1], row[2], row[3] = number, t, y[3], y[2]
    row[4] = row[5] = y[1] - surface
    row[6], row[8], row[9] = t, y[4], 0.0
    row[16], row[17], row[18], row[19], row[20], row[21] = (soil[6], soil[1], soil[2], soil[0],
                                                            soil[3], soil[4])

