"""One step of Dormand and Prince's 8(5,3) pair on the quarter rover (Eqs. 25-27), its error
norm and step-size rule (scipy's DOP853, the reference engine's), and its dense output."""

import math

from numba import njit, types

from .contact import stage_force
from .dop853_tables import E3, E5, EXTENDED, FIRST, STAGES, WEIGHTED, A, B, D
from .layout import CALLED, INLINED, TABLE, VECTOR

#: The state is (z_s, z_us, v_s, v_us, soil work, damper work); the rates depend on the first
#: four only, so the inner stages of a step are formed for those.
DYNAMIC = 4


@njit(**INLINED)
def rates(z_s, z_us, v_s, v_us, p, mode, surface, pressure_coefficient, k_z, line, nodes,
          weights, out, row):
    """Eqs. (25-27) with the stage's soil force, and the rates of soil and damper work, stored
    in row `row` of `out`; returns the accelerations (a_s, a_us) and the force. (Of scalars, so
    that a step's stages pass them on in registers: the stages wait on each other.)"""
    suspension = p[2] * (z_s - z_us) + p[3] * (v_s - v_us)
    force = stage_force(z_us, p, mode, surface, pressure_coefficient, k_z, line, nodes, weights)
    # (multiplied by the inverse masses, whose divisions wait for nothing: a division's latency
    # here cost ~10% of a step)
    a_s = p[4] - suspension * (1.0 / p[0])
    a_us = p[4] + (suspension - force) * (1.0 / p[1])
    out[row, 0], out[row, 1], out[row, 2], out[row, 3] = v_s, v_us, a_s, a_us
    out[row, 4] = force * v_us
    out[row, 5] = p[3] * (v_s - v_us) * (v_s - v_us)
    return a_s, a_us, force


#: rhs's argument types (see softfall.engine.cache.parts)
RHS_TYPES = (VECTOR, VECTOR, types.int64, types.float64, types.float64, types.float64, VECTOR,
             VECTOR, VECTOR, TABLE, types.int64)


@njit(**CALLED)
def rhs(y, p, mode, surface, pressure_coefficient, k_z, line, nodes, weights, out, row):
    """:func:`rates` at the state y; returns the force."""
    return rates(y[0], y[1], y[2], y[3], p, mode, surface, pressure_coefficient, k_z, line,
                 nodes, weights, out, row)[2]


@njit(**INLINED)
def step(y, h, p, mode, surface, pressure_coefficient, k_z, line, nodes, weights, stages,
         y_new, atol, rtol):
    """A step h from y (whose rates are in row 0 of `stages`) to `y_new`: returns its error
    norm (<= 1: accept) and the force at its end (whose rates, FSAL, are row STAGES)."""
    # the stages in the order of one sum at a time (so bitwise the same), but the last stage's
    # rates are added from registers, not memory: each stage waits for the last, and this
    # shortens the wait (a case ~14% quicker); the weights that are zero are left out
    k0, k1, k2, k3 = stages[0, 0], stages[0, 1], stages[0, 2], stages[0, 3]
    z_s = z_us = end_force = 0.0
    for s in range(1, STAGES + 1):  # (the last, A's row STAGES = B, is y_new: FSAL)
        a0 = a1 = a2 = a3 = 0.0
        if s > 1:
            c = A[s, 0]
            a0, a1, a2, a3 = c * stages[0, 0], c * stages[0, 1], c * stages[0, 2], \
                c * stages[0, 3]
        for j in range(FIRST[s], s - 1):
            c = A[s, j]
            a0 += c * stages[j, 0]
            a1 += c * stages[j, 1]
            a2 += c * stages[j, 2]
            a3 += c * stages[j, 3]
        c = A[s, s - 1]
        z_s, z_us = y[0] + h * (a0 + c * k0), y[1] + h * (a1 + c * k1)
        k0, k1 = y[2] + h * (a2 + c * k2), y[3] + h * (a3 + c * k3)  # (v = z')
        k2, k3, end_force = rates(z_s, z_us, k0, k1, p, mode, surface, pressure_coefficient,
                                  k_z, line, nodes, weights, stages, s)
    y_new[0], y_new[1], y_new[2], y_new[3] = z_s, z_us, k0, k1
    for i in range(DYNAMIC, 6):
        acc = 0.0
        for j in WEIGHTED:
            acc += B[j] * stages[j, i]
        y_new[i] = y[i] + h * acc
    err5, err3 = 0.0, 0.0  # scipy's DOP853 error norm
    for i in range(6):
        acc5, acc3 = 0.0, 0.0
        for j in WEIGHTED:
            acc5 += E5[j] * stages[j, i]
            acc3 += E3[j] * stages[j, i]
        scale = 1.0 / (atol[i] + rtol * max(abs(y[i]), abs(y_new[i])))
        err5 += (acc5 * scale) ** 2
        err3 += (acc3 * scale) ** 2
    err = 0.0
    if err5 > 0.0 or err3 > 0.0:
        err = h * err5 / math.sqrt((err5 + 0.01 * err3) * 6.0)
    return err, end_force


@njit(**INLINED)
def inverse_eighth_root(err):
    """err^(-1/8), the step-size controller's factor, by three square roots (quicker than pow,
    and the next step waits for it)."""
    return 1.0 / math.sqrt(math.sqrt(math.sqrt(err)))


@njit(**INLINED)
def next_step(h, err, rejected, bound):
    """scipy's rule for the step after an accepted one of size h (no growth right after a
    rejected step), at most `bound`. Where the bound is reached (0.9 err^(-1/8) h >= bound,
    i.e. err <= reach^8), a branch sets it: the next step then need not wait for err's roots
    (~6% a case at rtol 1e-8)."""
    reach = 0.9 * h / bound
    reach *= reach
    reach *= reach
    if not rejected and 10.0 * h >= bound and err <= reach * reach:
        return bound
    return h * min(1.0 if rejected else 10.0,
                   10.0 if err == 0.0 else 0.9 * inverse_eighth_root(err))


@njit(**CALLED)
def dense_rows(y, y_new, h, stages, p, mode, surface, pressure_coefficient, k_z, line, nodes,
               weights, trial, rcont, first, last):
    """The three extra stages of DOP853 and its 7 interpolation rows, for the step y -> y_new,
    of the state's components `first` to `last` - 1 (the rows of one are the same whatever
    the others)."""
    for s in range(STAGES + 1, EXTENDED):
        for i in range(DYNAMIC):
            acc = 0.0
            for j in range(s):
                acc += A[s, j] * stages[j, i]
            trial[i] = y[i] + h * acc
        rhs(trial, p, mode, surface, pressure_coefficient, k_z, line, nodes, weights, stages, s)
    for i in range(first, last):
        delta = y_new[i] - y[i]
        rcont[0, i] = delta
        rcont[1, i] = h * stages[0, i] - delta
        rcont[2, i] = 2.0 * delta - h * (stages[0, i] + stages[STAGES, i])
        for k in range(4):
            acc = 0.0
            for j in range(EXTENDED):
                acc += D[k, j] * stages[j, i]
            rcont[3 + k, i] = h * acc


@njit(**INLINED)
def dense(theta, y0, rcont, out):
    """DOP853's dense output at ``t0 + theta h`` from its 7 interpolation rows `rcont`."""
    for i in range(6):
        value = 0.0
        for row in range(rcont.shape[0] - 1, -1, -1):
            value += rcont[row, i]
            value *= theta if (rcont.shape[0] - 1 - row) % 2 == 0 else 1.0 - theta
        out[i] = y0[i] + value


@njit(**INLINED)
def dense_slope(theta, rcont, i):
    """d/dtheta of component i of :func:`dense` (its nested product differentiated)."""
    value, slope = 0.0, 0.0
    for row in range(rcont.shape[0] - 1, -1, -1):
        value += rcont[row, i]
        if (rcont.shape[0] - 1 - row) % 2 == 0:
            slope = slope * theta + value
            value *= theta
        else:
            slope = slope * (1.0 - theta) - value
            value *= 1.0 - theta
    return slope
