"""A case from start to end as a state machine over the stages, and many cases in one call.

A case's whole state is two arrays (softfall.engine.layout): its record `state` (stage,
time, fall, soil, surface and Wong's line, counters, energy audit) and its state vector `y`;
the stages work in a workspace beside them. :func:`start_case` sets them at first contact;
:func:`advance` carries the case through one stage (:mod:`softfall.engine.stages`), which
leaves the next stage in the record; :func:`run_case` advances until the stage is DONE;
:func:`simulate_rows` runs rows of cases.
"""

import math

from numba import njit

from .contact import shortest_period, soil_of_fall, store_soil
from .layout import (
    BAD_ARRAYS,
    CALLED,
    DONE,
    DWELL,
    ELASTIC,
    EXTRAPOLATED,
    FALL_FIELDS,
    INLINED,
    O_ERROR,
    O_FALLS,
    O_FLAGS,
    O_NEEDED,
    O_RESIDUAL,
    O_SAMPLES,
    O_TERMINATION,
    O_WORK_DAMPER,
    O_WORK_SOIL,
    PARAMETERS,
    S_AUDIT_DEVIATION,
    S_AUDIT_LARGEST,
    S_COUNT,
    S_DENSITY,
    S_E0,
    S_ERROR,
    S_FLAGS,
    S_H_LAST,
    S_K_Z,
    S_MAX_STEP,
    S_NEEDED,
    S_SAMPLES,
    S_STAGE,
    S_TERMINATION,
    SAMPLE_FIELDS,
    SINKAGE,
    STATE_SIZE,
    STEP_FRACTION,
    SUMMARY_FIELDS,
    TABLE,
    VECTOR,
    W_ATOL,
    WORK_ROWS,
)
from .records import open_fall
from .stages import dwell_stage, elastic_stage, flight_stage, sinkage_stage, tolerances

#: start_case's argument types: (p, falls, state, y, work)
START_CASE_TYPES = (VECTOR, TABLE, VECTOR, VECTOR, TABLE)


@njit(**CALLED)
def start_case(p, falls, state, y, work):
    """A case at first contact: the wheel at the surface at its drop's speed, fall 1 open."""
    m_s, m_us, g = p[0], p[1], p[4]
    v0 = math.sqrt(2.0 * g * p[7])
    state[:] = 0.0
    tolerances(p, work[W_ATOL])
    state[S_E0] = 0.5 * (m_s + m_us) * v0 * v0
    state[S_FLAGS] = EXTRAPOLATED if store_soil(state, soil_of_fall(p, 1)) else 0
    state[S_MAX_STEP] = STEP_FRACTION * shortest_period(p, state[S_K_Z])
    state[S_H_LAST] = state[S_MAX_STEP] * 1e-2  # a stage's first step: the last one, else small
    state[S_AUDIT_LARGEST] = 1e-300
    state[S_STAGE] = SINKAGE
    y[0], y[1], y[2], y[3], y[4], y[5] = 0.0, 0.0, v0, v0, 0.0, 0.0
    open_fall(falls[0], 1.0, 0.0, y, 0.0, state[S_DENSITY:S_DENSITY + 7])
    state[S_COUNT] = 1


@njit(**INLINED)  # (a call of its own would be compiled, and linked, once more)
def advance(p, nodes, weights, falls, samples, state, y, work):
    """Carry a case through its current stage, to the next (or DONE)."""
    stage = int(state[S_STAGE])
    if stage == SINKAGE:
        sinkage_stage(p, nodes, weights, falls, samples, state, y, work)
    elif stage == ELASTIC:
        elastic_stage(p, nodes, weights, falls, samples, state, y, work)
    elif stage == DWELL:
        dwell_stage(p, nodes, weights, falls, samples, state, y, work)
    else:
        flight_stage(p, nodes, weights, falls, samples, state, y, work)


@njit(**INLINED)  # (into simulate_rows: one function fewer to compile and link)
def run_case(p, nodes, weights, falls, samples, state, y, work, outcome):
    """Run one case in the given state record, state vector and workspace, advancing it until
    its stage is DONE; fills `falls`, `samples` and `outcome` (SUMMARY_FIELDS) as
    :func:`simulate_rows` says."""
    outcome[:] = 0.0
    if min(int(p[22]), falls.shape[0]) < 1 or falls.shape[1] < len(FALL_FIELDS):
        outcome[O_ERROR] = BAD_ARRAYS
        return
    start_case(p, falls, state, y, work)
    while state[S_STAGE] != DONE:
        advance(p, nodes, weights, falls, samples, state, y, work)
    outcome[O_FALLS], outcome[O_TERMINATION] = state[S_COUNT], state[S_TERMINATION]
    outcome[O_ERROR], outcome[O_FLAGS] = state[S_ERROR], state[S_FLAGS]
    outcome[O_RESIDUAL] = state[S_AUDIT_DEVIATION] / state[S_AUDIT_LARGEST]
    outcome[O_SAMPLES], outcome[O_NEEDED] = state[S_SAMPLES], state[S_NEEDED]
    outcome[O_WORK_SOIL], outcome[O_WORK_DAMPER] = y[4], y[5]


@njit(**CALLED)
def simulate_rows(parameters, nodes, weights, falls, summary, samples, state, y, work):
    """Run every row of `parameters` in turn, without the GIL (so that threads run rows side by
    side), in one state record, state vector and workspace (:func:`softfall.fast.workspace`;
    a thread's own): the engine's one entry point, for one case as for many (each compiled
    entry point holds a copy of the whole engine). Fills the first rows of each case in `falls`
    (cases x max_falls x fields; one row a fall, as many as ``summary[case, 0]``, the rest left
    as they were), its samples in `samples` (cases x rows x SAMPLE_FIELDS; of no rows: none)
    and `summary` (cases x SUMMARY_FIELDS). (Without numba's reference counts, which cost an
    atomic operation for each array at each of the forty or so stages of a case.)"""
    cases = parameters.shape[0]
    if (parameters.shape[1] < len(PARAMETERS) or nodes.shape[0] < cases
            or weights.shape[0] < cases or nodes.shape[1] != weights.shape[1]
            or falls.shape[0] < cases or summary.shape[0] < cases
            or summary.shape[1] < len(SUMMARY_FIELDS) or samples.shape[0] < cases
            or (samples.shape[1] > 0 and samples.shape[2] < len(SAMPLE_FIELDS))
            or state.shape[0] < STATE_SIZE or y.shape[0] < 6 or work.shape[0] < WORK_ROWS
            or work.shape[1] < 6):
        raise ValueError("simulate_rows: the arrays do not fit the parameter rows")
    for case in range(cases):
        run_case(parameters[case], nodes[case], weights[case], falls[case], samples[case],
                 state, y, work, summary[case])
