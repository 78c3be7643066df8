"""The stages of a fall, each a function that carries a case's state (softfall.engine.layout:
the state record, the state vector y and a workspace) to the stage's end and sets the next
stage: sinkage on the virgin curve and Wong's elastic line (integrated), dwell and flight
(closed forms), and the touch-down that opens a fall."""

import math

from numba import njit, types

from .closed_forms import (
    dwell_state,
    flight_acceleration,
    flight_bound,
    flight_state,
    flight_turns,
    load,
    load_turns,
)
from .contact import law_force, line_force, soil_of_fall, store_soil, unloading_line
from .dop853 import dense, dense_rows, inverse_eighth_root, next_step, rhs, step
from .dop853_tables import EXTENDED, STAGES
from .events import (
    DWELL_REST,
    IN_DWELL,
    IN_FLIGHT,
    LINE_REST,
    LOAD,
    ON_STEP,
    SPEED_TURN,
    STAND_IN,
    WHEEL_ACCELERATION,
    WHEEL_DEPTH,
    WHEEL_SPEED,
    crossed,
    event_value,
    first_turn,
    line_forms,
    line_speed_keeps_sign,
    root,
    state_at,
)
from .layout import (
    BEYOND_RADIUS,
    CALLED,
    CUT_SINKING,
    DONE,
    DWELL,
    ELASTIC,
    EXTRAPOLATED,
    F_APEX,
    F_APEX_TIME,
    F_DWELL_END,
    F_DWELL_START,
    F_FORCE_MAX,
    F_IMPACT_LOSS,
    F_LIFTOFF_TIME,
    F_RUT_DEPTH,
    F_SINKAGE_MAX,
    F_SINKAGE_MAX_TIME,
    INLINED,
    LINE_RAISED,
    LOAD_TOLERANCE,
    MAX_FALLS,
    MAX_STEPS,
    PULL_OUT,
    REST,
    S_ASCENDING,
    S_AUDIT_DEVIATION,
    S_COUNT,
    S_DEEPEST,
    S_DENSITY,
    S_E0,
    S_ERROR,
    S_FLAGS,
    S_H_LAST,
    S_IMPACT,
    S_K_Z,
    S_LINE_DEPTH,
    S_MAX_STEP,
    S_NEEDED,
    S_PRESSURE_COEFFICIENT,
    S_REST,
    S_SAMPLES,
    S_STAGE,
    S_STEPS,
    S_SURFACE,
    S_TERMINATION,
    S_TIME,
    SINKAGE,
    STEP_BUDGET,
    STEP_FRACTION,
    TABLE,
    VECTOR,
    W_ATOL,
    W_FORMS,
    W_GA,
    W_GB,
    W_NEW,
    W_PROBE,
    W_RCONT,
    W_SCAN,
    W_STAGES,
    W_START,
    W_TRIAL,
    W_Y,
    WIDE_CONTACT,
    WIDE_CONTACT_ERROR,
)
from .records import interior_samples, open_fall, sample

#: A stage function's argument types: (p, nodes, weights, falls, samples, state, y, work)
STAGE_TYPES = (VECTOR, VECTOR, VECTOR, TABLE, TABLE, VECTOR, VECTOR, TABLE)


@njit(**INLINED)
def finish(state, termination=0, error=0):
    """End the run: how it ended (TERMINATIONS; 0: t_end) and its error (0: none, or kept)."""
    state[S_STAGE] = DONE
    state[S_TERMINATION] = termination
    if error:
        state[S_ERROR] = error


@njit(**CALLED)
def tolerances(p, atol):
    """DOP853's absolute tolerances of a case's state vector, into `atol`: rtol/100 of its
    scales (length, speed, energy) from its drop and wheel."""
    m_s, m_us, g, radius, rtol = p[0], p[1], p[4], p[5], p[21]
    length = max(radius, p[7], 1e-3)
    speed = max(math.sqrt(2.0 * g * p[7]), math.sqrt(g * length))
    energy_scale = (m_s + m_us) * speed * speed
    atol[0], atol[1], atol[2], atol[3] = length, length, speed, speed
    atol[4], atol[5] = energy_scale, energy_scale
    for i in range(6):
        atol[i] = atol[i] * rtol * 1e-2  # (as (scales * rtol) * 1e-2)


@njit(**CALLED)
def step_event(stage, candidate, ascending, surface, radius, line):
    """Event `candidate` of an integrated stage: (kind, level, direction). Sinkage: the deepest
    point (0), the radius reached (1). Wong's line: its end (0: the release rising, z_A
    sinking), rest (2); the wheel's turn on it (1) is :func:`step_events`'. (A sinkage step
    that :func:`still_sinking` clears skips these: the two must change together.)"""
    if stage == SINKAGE:
        if candidate == 0:
            return WHEEL_SPEED, 0.0, -1
        return WHEEL_DEPTH, surface + radius, 1
    if candidate == 2:
        return LINE_REST, 0.0, 1
    if ascending:  # release from the line
        return WHEEL_DEPTH, line[0] - line[1] / line[2], -1
    return WHEEL_DEPTH, line[0], 1  # back onto the virgin curve


@njit(**INLINED)
def still_sinking(y_new, surface, radius, stages):
    """Whether a sinkage step surely holds none of :func:`step_events`' events: the wheel still
    sinks at its end, above the radius's depth, and its speed has no least value inside the
    step. (Decided inline, so that most steps need not pass their arrays to step_events: a
    few per cent of a case. It must follow step_event's levels and step_events' rules.)"""
    return (y_new[3] > 0.0 and y_new[1] - (surface + radius) < 0.0
            and not stages[0, 3] < 0.0 <= stages[STAGES, 3])


@njit(**CALLED)
def step_events(stage, ascending, first_step, y, y_new, h, p, surface, pressure_coefficient,
                k_z, line, nodes, weights, x_eq, rest, stages, trial, probe, rcont, scan, atol,
                forms):
    """The earliest event inside an accepted step y -> y_new of an integrated stage, located on
    the dense output (whose 7 rows it leaves in `rcont`): (theta, candidate; theta > 1 and -1
    if none). On Wong's line, the wheel's first turn in the step (:func:`first_turn`, which
    sees a turn and its way back inside one step too) unless its speed surely keeps its sign
    (:func:`line_speed_keeps_sign`), and before it, where z_us is monotone, the line's end or
    rest, each of which the signs at that piece's ends then show. (Views of arrays are made by
    the caller, once: each made here, at every step, would cost an atomic reference count, and
    these took a third of a run.)"""
    dense_ready = False
    best, fired, end = 2.0, -1, y_new
    if stage == ELASTIC:
        start = y[3]
        if start == 0.0:  # a piece starts at a turn: its speed's sign is the stage's
            start = STAND_IN if not ascending else -STAND_IN
        if not line_speed_keeps_sign(start, y, y_new, stages[0, 3], stages[STAGES, 3], h, p,
                                     x_eq, rest, forms):
            dense_rows(y, y_new, h, stages, p, stage, surface, pressure_coefficient, k_z, line,
                       nodes, weights, trial, rcont, 3, 4)  # (the speed's rows first)
            lo, hi, g_lo, g_hi = first_turn(start, y, y_new, rcont, scan, atol[3])
            if hi <= 1.0:
                dense_rows(y, y_new, h, stages, p, stage, surface, pressure_coefficient, k_z,
                           line, nodes, weights, trial, rcont, 0, 6)
                dense_ready = True
                best = root(ON_STEP, lo, hi, g_lo, g_hi, y, rcont, p, WHEEL_SPEED, 0.0, x_eq,
                            rest, probe, 1e-15)
                fired = 1
                state_at(ON_STEP, best, y, rcont, p, trial)  # (the turn's state)
                end = trial
    for candidate in range(2):
        if stage == ELASTIC and candidate == 1:
            candidate = 2  # (1 is the turn)
        kind, level, direction = step_event(stage, candidate, ascending, surface, p[5], line)
        g0 = event_value(kind, y, p, level, x_eq, rest)
        g1 = event_value(kind, end, p, level, x_eq, rest)
        if g0 == 0.0 and first_step:
            g0 = -direction * STAND_IN  # a piece starts on its boundary, not past it
        if not crossed(g0, g1, direction):
            continue
        if not dense_ready:
            dense_rows(y, y_new, h, stages, p, stage, surface, pressure_coefficient, k_z, line,
                       nodes, weights, trial, rcont, 0, 6)
            dense_ready = True
        at = root(ON_STEP, 0.0, min(best, 1.0), g0, g1, y, rcont, p, kind, level, x_eq, rest,
                  probe, 1e-15)
        if at < best:
            best, fired = at, candidate
    if stage == SINKAGE and fired != 0 and stages[0, 3] < 0.0 <= stages[STAGES, 3]:
        # the wheel's speed is least inside the step: if below zero there, the deepest point
        # was passed and left inside it (a shallow dip through zero, which no step bound
        # resolves), as the reference engine checks too
        if not dense_ready:
            dense_rows(y, y_new, h, stages, p, stage, surface, pressure_coefficient, k_z, line,
                       nodes, weights, trial, rcont, 0, 6)
        turn = root(ON_STEP, 0.0, 1.0, h * stages[0, 3], h * stages[STAGES, 3], y, rcont, p,
                    SPEED_TURN, 0.0, x_eq, rest, probe, 1e-15)
        dense(turn, y, rcont, probe)
        if probe[3] < 0.0:
            at = root(ON_STEP, 0.0, turn, max(y[3], STAND_IN), probe[3], y, rcont, p,
                      WHEEL_SPEED, 0.0, x_eq, rest, probe, 1e-15)
            if at < best:
                best, fired = at, 0
    return best, fired


@njit(**CALLED)
def integrate(p, nodes, weights, samples, state, state_vector, work):
    """Carry a sinkage or elastic stage by DOP853 with error control, from the state's time to
    the stage's first event or t_end: returns the event's candidate (:func:`step_event`), or -1
    at t_end or when the step budget ran out (then the state's error says so)."""
    stage, ascending = int(state[S_STAGE]), state[S_ASCENDING] != 0
    t, surface, count, impact = state[S_TIME], state[S_SURFACE], state[S_COUNT], state[S_IMPACT]
    pressure_coefficient, k_z, e0 = state[S_PRESSURE_COEFFICIENT], state[S_K_Z], state[S_E0]
    n_samples, needed, steps = int(state[S_SAMPLES]), int(state[S_NEEDED]), int(state[S_STEPS])
    stages, rcont = work[W_STAGES:W_STAGES + EXTENDED], work[W_RCONT:W_RCONT + 7]
    y, y_new, trial, probe, atol = work[W_Y], work[W_NEW], work[W_TRIAL], work[W_PROBE], \
        work[W_ATOL]
    scan, forms = work[W_SCAN:W_SCAN + 8], work[W_FORMS:W_FORMS + 3]
    audit = state[S_AUDIT_DEVIATION:S_AUDIT_DEVIATION + 2]
    line, rest = state[S_LINE_DEPTH:S_LINE_DEPTH + 3], state[S_REST:S_REST + 3]
    for i in range(6):  # (a copy: the state vector's stores then wait on nothing else's)
        y[i] = state_vector[i]
    m_us, k_s, t_end, rtol = p[1], p[2], p[20], p[21]
    x_eq = p[0] * p[4] / k_s
    stage_step = state[S_MAX_STEP]
    if stage == ELASTIC:  # Wong's line is a spring, often stiffer than the virgin curve
        stage_step = min(stage_step, STEP_FRACTION * 2.0 * math.pi / math.sqrt((line[2] + k_s)
                                                                              / m_us))
    h_last = state[S_H_LAST]
    h = min(h_last, stage_step)
    if stage == SINKAGE and y[1] <= surface and y[3] > 0.0:
        # touch-down: F ~ k_z s^q (q = n + 1/2) is not smooth at s = 0; a first step whose soil
        # impulse, k_z v^q h^(q+1) / (q+1), is rtol of the wheel's momentum
        q = p[8] + 0.5
        h = min(h, (rtol * m_us * (q + 1.0) / (k_z * y[3] ** (q - 1.0))) ** (1.0 / (q + 1.0)))
    force = rhs(y, p, stage, surface, pressure_coefficient, k_z, line, nodes, weights, stages, 0)
    if t > 0.0:  # each piece opens with its first state, as in the reference engine
        n_samples = sample(t, y, force, max(y[1] - surface, 0.0), stage, count, impact, p, e0,
                           audit, samples, n_samples)
        needed += 1
    fired = -1
    first_step, rejected = True, False
    while True:
        steps += 1
        if t >= t_end or steps > MAX_STEPS:
            if steps > MAX_STEPS:
                state[S_ERROR] = STEP_BUDGET
            break
        h = min(h, stage_step, t_end - t)
        err, end_force = step(y, h, p, stage, surface, pressure_coefficient, k_z, line, nodes,
                              weights, stages, y_new, atol, rtol)
        if not err <= 1.0:
            h *= max(0.2, 0.9 * inverse_eighth_root(err)) if err == err else 0.2
            rejected = True
            continue
        if stage == SINKAGE and still_sinking(y_new, surface, p[5], stages):
            best, fired = 2.0, -1
        else:
            best, fired = step_events(stage, ascending, first_step, y, y_new, h, p, surface,
                                      pressure_coefficient, k_z, line, nodes, weights, x_eq,
                                      rest, stages, trial, probe, rcont, scan, atol, forms)
        if fired >= 0:  # the event's state, and f there; else FSAL: the last stage is f(y_new)
            dense(best, y, rcont, y_new)
            force = rhs(y_new, p, stage, surface, pressure_coefficient, k_z, line, nodes,
                        weights, stages, STAGES)
            t += best * h
        else:
            force = end_force
            t += h
        for i in range(6):
            y[i] = y_new[i]
            stages[0, i] = stages[STAGES, i]
        n_samples = sample(t, y, force, max(y[1] - surface, 0.0), stage, count, impact, p, e0,
                           audit, samples, n_samples)
        needed += 1
        if fired >= 0:
            break
        first_step = False
        h_last = h
        h = next_step(h, err, rejected, stage_step)
        rejected = False
    for i in range(6):
        state_vector[i] = y[i]
    state[S_TIME], state[S_SAMPLES], state[S_NEEDED], state[S_STEPS] = t, n_samples, needed, \
        steps
    state[S_H_LAST] = h_last
    return fired


@njit(**CALLED)
def reach_depth(p, nodes, weights, record, state, depth):
    """The wheel `depth` [m] below its fall's surface on the virgin curve, at the state's time:
    the fall's deepest sinkage and its force (in its `record`) if deeper than the record's, and
    its contact half-angle checked (past 45 degrees under a triangular law: flagged, or the
    run's error under wide_contact = 'error'). Returns whether the run goes on."""
    law, radius = int(p[23]), p[5]
    if depth >= record[F_SINKAGE_MAX] or math.isnan(record[F_FORCE_MAX]):
        record[F_SINKAGE_MAX], record[F_SINKAGE_MAX_TIME] = depth, state[S_TIME]
        record[F_FORCE_MAX] = law_force(law, depth, radius, p[6], p[8],
                                        state[S_PRESSURE_COEFFICIENT], state[S_K_Z], nodes,
                                        weights)
    if law != 2 and depth > radius * (1.0 - math.cos(math.pi / 4)):
        if p[27] != 0:
            finish(state, error=WIDE_CONTACT_ERROR)
            return False
        state[S_FLAGS] = int(state[S_FLAGS]) | WIDE_CONTACT
    return True


@njit(**CALLED)
def sinkage_stage(p, nodes, weights, falls, samples, state, y, work):
    """The wheel sinks on the virgin curve to its deepest point; then Wong's line (memory
    "wong"), pull-out (the load pulls the wheel up) or dwell."""
    fired = integrate(p, nodes, weights, samples, state, y, work)
    record = falls[int(state[S_COUNT]) - 1]
    if fired < 0:
        if state[S_ERROR] == 0:  # t_end with the wheel still sinking: the depth it reached
            state[S_FLAGS] = int(state[S_FLAGS]) | CUT_SINKING
            reach_depth(p, nodes, weights, record, state, y[1] - state[S_SURFACE])
        finish(state)
        return
    if fired == 1 or y[1] - state[S_SURFACE] >= p[5]:
        # (the deepest point past the radius: the step that holds it passed the radius and came
        # back above it before its end, where the radius's event is checked)
        finish(state, error=BEYOND_RADIUS)
        return
    t, surface = state[S_TIME], state[S_SURFACE]
    pressure_coefficient, k_z = state[S_PRESSURE_COEFFICIENT], state[S_K_Z]
    y[3] = 0.0
    if not reach_depth(p, nodes, weights, record, state, y[1] - surface):
        return
    state[S_DEEPEST] = max(state[S_DEEPEST], y[1])
    if int(p[24]) == 2:  # Wong's unloading line from z_A
        force, slope, raised = unloading_line(p, y[1], pressure_coefficient, k_z, nodes, weights)
        if raised:
            state[S_FLAGS] = int(state[S_FLAGS]) | LINE_RAISED
        state[S_LINE_DEPTH], state[S_LINE_DEPTH + 1], state[S_LINE_DEPTH + 2] = y[1], force, slope
        state[S_STAGE], state[S_ASCENDING] = ELASTIC, 1.0
    elif load(y, p) < -LOAD_TOLERANCE * (p[0] + p[1]) * p[4]:
        record[F_DWELL_START] = record[F_DWELL_END] = t
        state[S_STAGE] = PULL_OUT
    else:
        state[S_STAGE] = DWELL


@njit(**CALLED)
def elastic_stage(p, nodes, weights, falls, samples, state, y, work):
    """On Wong's line (F_A at z_A, falling to zero at the release depth) between turns of the
    wheel, z_us monotone in each: to rest on it, back onto the virgin curve past z_A, or off it
    at the release depth (pull-out)."""
    line, rest = state[S_LINE_DEPTH:S_LINE_DEPTH + 3], state[S_REST:S_REST + 3]
    z_a, release = line[0], line[0] - line[1] / line[2]
    z_eq = release + (p[0] + p[1]) * p[4] / line[2]
    rest[0], rest[1] = line[2], z_eq
    # the rest margin (kind LINE_REST): energy below that of reaching either end of the line
    rest[2] = 0.5 * line[2] * min(z_a - z_eq, z_eq - release) ** 2 if release < z_eq < z_a \
        else -1e300
    line_forms(p, line[2], work[W_FORMS:W_FORMS + 3])
    if event_value(LINE_REST, y, p, 0.0, p[0] * p[4] / p[2], rest) > 0:
        finish(state, REST)
        return
    fired = integrate(p, nodes, weights, samples, state, y, work)
    ascending = state[S_ASCENDING] != 0
    record = falls[int(state[S_COUNT]) - 1]
    cut = fired < 0 and not ascending and state[S_ERROR] == 0
    if cut:  # t_end with the wheel still going down the line
        state[S_FLAGS] = int(state[S_FLAGS]) | CUT_SINKING
    if (fired == 1 or cut) and not ascending and y[1] > record[F_SINKAGE_MAX]:
        # the deepest point of a swing on the line (or the depth it reached by t_end)
        record[F_SINKAGE_MAX], record[F_SINKAGE_MAX_TIME] = y[1], state[S_TIME]
        record[F_FORCE_MAX] = line_force(line[0], line[1], line[2], y[1])
    if fired < 0 or fired == 2:
        finish(state, REST if fired == 2 else 0)
    elif fired == 1:
        state[S_ASCENDING] = 0.0 if ascending else 1.0
    else:
        state[S_STAGE] = PULL_OUT if ascending else SINKAGE


@njit(**CALLED)
def dwell_stage(p, nodes, weights, falls, samples, state, y, work):
    """The wheel held by the soil while the sprung mass oscillates on it (closed form), in
    pieces from turn to turn of the load (so that the load is monotone in each): until it
    pulls the wheel out (load below zero), sinks it again (load above the virgin curve's force
    F_max there), each past a tolerance of 1e-9 of the weight, or provably never does either
    (rest)."""
    t, surface, count, impact = state[S_TIME], state[S_SURFACE], state[S_COUNT], state[S_IMPACT]
    e0, n_samples = state[S_E0], int(state[S_SAMPLES])
    needed, steps = int(state[S_NEEDED]), int(state[S_STEPS])
    audit = state[S_AUDIT_DEVIATION:S_AUDIT_DEVIATION + 2]
    trial, probe, y_start = work[W_TRIAL], work[W_PROBE], work[W_START]
    ga, gb, rcont = work[W_GA], work[W_GB], work[W_RCONT:W_RCONT + 7]
    rest = state[S_REST:S_REST + 3]
    record, t_end = falls[int(count) - 1], p[20]
    x_eq, pull = p[0] * p[4] / p[2], -LOAD_TOLERANCE * (p[0] + p[1]) * p[4]
    dwell_step = STEP_FRACTION * 2.0 * math.pi / math.sqrt(p[2] / p[0])
    if math.isnan(record[F_DWELL_START]):
        record[F_DWELL_START] = t
    force_max = law_force(int(p[23]), y[1] - surface, p[5], p[6], p[8],
                          state[S_PRESSURE_COEFFICIENT], state[S_K_Z], nodes, weights)
    # it sinks again once the load passes F_max by the tolerance that pull-out has below zero:
    # level with F_max, rounding could start the sinkage decelerating, end it where it began
    # and leave the wheel held under a load above F_max
    sinks = force_max - pull
    if event_value(DWELL_REST, y, p, sinks, x_eq, rest) > 0:
        record[F_DWELL_END] = t
        finish(state, REST)
        return
    n_samples = sample(t, y, load(y, p), max(y[1] - surface, 0.0), DWELL, count, impact, p, e0,
                       audit, samples, n_samples)
    needed += 1
    fired = -1
    t0, ta = t, 0.0
    for i in range(6):
        y_start[i] = y[i]
    ga[0] = event_value(LOAD, y, p, pull, x_eq, rest)
    ga[1] = event_value(LOAD, y, p, sinks, x_eq, rest)
    ga[2] = event_value(DWELL_REST, y, p, sinks, x_eq, rest)
    turn, turn_spacing = load_turns(y, p)
    # (ta against t_end - t0, as the pieces end there: t0 + (t_end - t0) may be below t_end)
    while fired < 0 and ta < t_end - t0:
        steps += 1
        if steps > MAX_STEPS:
            state[S_ERROR] = STEP_BUDGET
            break
        tb = min(turn, t_end - t0)
        if tb == turn:
            turn += turn_spacing
        dwell_state(tb, y_start, p, probe)
        gb[0] = event_value(LOAD, probe, p, pull, x_eq, rest)
        gb[1] = event_value(LOAD, probe, p, sinks, x_eq, rest)
        gb[2] = event_value(DWELL_REST, probe, p, sinks, x_eq, rest)
        best = 1e300
        for candidate in range(3):  # pull-out, sinking again, rest
            if not crossed(ga[candidate], gb[candidate], -1 if candidate == 0 else 1):
                continue
            hi = root(IN_DWELL, ta, tb, ga[candidate], gb[candidate], y_start, rcont, p,
                      DWELL_REST if candidate == 2 else LOAD, pull if candidate == 0
                      else sinks, x_eq, rest, trial, 1e-15 * max(1.0, t0))
            if hi < best:
                best, fired = hi, candidate
        t_stop = best if fired >= 0 else tb
        if samples.shape[0] > 0:
            n_samples, added = interior_samples(IN_DWELL, t0, ta, t_stop, dwell_step, y_start,
                                                p, surface, count, impact, e0, audit, samples,
                                                n_samples, trial)
            needed += added
        # the piece's end: `probe`, unless an event came first (no helper here: numba keeps the
        # reference counts of arrays passed through nested inlined helpers, ~10% of a run)
        if fired < 0:
            for i in range(6):
                y[i] = probe[i]
        else:
            dwell_state(t_stop, y_start, p, y)
        n_samples = sample(t0 + t_stop, y, load(y, p), max(y[1] - surface, 0.0), DWELL, count,
                           impact, p, e0, audit, samples, n_samples)
        t = t0 + t_stop
        needed += 1
        ta = t_stop
        for i in range(3):
            ga[i] = gb[i]
    record[F_DWELL_END] = t
    state[S_TIME], state[S_SAMPLES], state[S_NEEDED], state[S_STEPS] = t, n_samples, needed, \
        steps
    if fired < 0 or fired == 2:
        finish(state, REST if fired == 2 else 0)
    else:
        state[S_STAGE] = SINKAGE if fired == 1 else PULL_OUT


@njit(**CALLED)
def may_cross_twice(v_a, v_b, a_a, a_b, length):
    """Whether the wheel's speed may cross zero twice in a flight piece of `length` [s] in which
    its acceleration is monotone, from (v_a, a_a) to (v_b, a_b): only where the acceleration
    changes sign (an extremum of the speed inside), the speed has the same sign at both ends and
    the extremum may reach zero. With |a| <= |a_a| before the extremum and <= |a_b| after it, the
    extremum is within |a_a| and |a_b| times the length of the ends' speeds."""
    if not a_a * a_b < 0.0:
        return False
    if a_a < 0.0:  # a least speed inside
        return v_a >= 0.0 and v_b >= 0.0 and max(v_a + a_a * length, v_b - a_b * length) <= 0.0
    return v_a <= 0.0 and v_b <= 0.0 and min(v_a + a_a * length, v_b - a_b * length) >= 0.0


#: flight_leg's argument types (see softfall.engine.cache.parts)
FLIGHT_LEG_TYPES = (VECTOR, TABLE, VECTOR, VECTOR, TABLE, types.float64, types.boolean)


@njit(**CALLED)
def flight_leg(p, samples, state, y, work, touch_depth, rising):
    """One leg of a flight (closed form): rising, to the wheel's highest point (returns 0);
    falling, to the touch at `touch_depth` (0) or a lowest point above it (1). -1: t_end, or
    the step budget ran out.

    The leg is cut into pieces in which no event can be stepped over: at the turns of the
    wheel's acceleration (the zeros of its jerk, in closed form: :func:`flight_turns`), and at
    the acceleration's zero between them (at most one, as it is monotone there; found as a
    root) where the speed might otherwise cross zero twice (:func:`may_cross_twice`). So the
    speed has at most one zero in a piece, which the signs at the piece's ends show. While the
    speed keeps its sign the depth is monotone and crosses the touch depth at most once; if the
    speed's zero (a lowest point) is below the touch depth, the touch came before it and is
    found there. The pieces end too where the leg's event has certainly come
    (:func:`flight_bound`), so that no root's bracket reaches t_end. (A twentieth of a period,
    the bound once, let a hop of 0.5 um and 0.7 ms in and out of the rut pass between a piece's
    ends.)"""
    t, surface, count, impact = state[S_TIME], state[S_SURFACE], state[S_COUNT], state[S_IMPACT]
    e0, n_samples = state[S_E0], int(state[S_SAMPLES])
    needed, steps = int(state[S_NEEDED]), int(state[S_STEPS])
    audit = state[S_AUDIT_DEVIATION:S_AUDIT_DEVIATION + 2]
    trial, probe, y_start = work[W_TRIAL], work[W_PROBE], work[W_START]
    rest, rcont = state[S_REST:S_REST + 3], work[W_RCONT:W_RCONT + 7]
    t_end, x_eq = p[20], p[0] * p[4] / p[2]
    flight_step = STEP_FRACTION * 2.0 * math.pi / math.sqrt(p[2] * (1.0 / p[0] + 1.0 / p[1]))
    t0, ta, fired = t, 0.0, -1
    for i in range(6):
        y_start[i] = y[i]
    turn, turn_spacing = flight_turns(y, p)
    bound = flight_bound(y, p, touch_depth, rising)
    accel_a = flight_acceleration(y, p)
    # (ta against t_end - t0, as the pieces end there: t0 + (t_end - t0) may be below t_end)
    while fired < 0 and ta < t_end - t0:
        steps += 1
        if steps > MAX_STEPS:
            state[S_ERROR] = STEP_BUDGET
            break
        tb = min(turn, bound if bound > ta else math.inf, t_end - t0)
        flight_state(tb, y_start, p, probe)
        accel_b = flight_acceleration(probe, p)
        if may_cross_twice(y[3], probe[3], accel_a, accel_b, tb - ta):
            # the piece ends at the acceleration's zero, the speed's extremum
            tb = root(IN_FLIGHT, ta, tb, accel_a, accel_b, y_start, rcont, p,
                      WHEEL_ACCELERATION, 0.0, x_eq, rest, trial, 1e-15 * max(1.0, t0))
            flight_state(tb, y_start, p, probe)
            accel_b = flight_acceleration(probe, p)
        elif tb == turn:
            turn += turn_spacing
        best = 1e300
        for candidate in range(1 if rising else 2):
            if rising:
                kind, level, direction = WHEEL_SPEED, 0.0, 1
            elif candidate == 0:
                kind, level, direction = WHEEL_DEPTH, touch_depth, 1
            else:
                kind, level, direction = WHEEL_SPEED, 0.0, -1
            g_a = event_value(kind, y, p, level, x_eq, rest)
            g_b = event_value(kind, probe, p, level, x_eq, rest)
            if g_a == 0.0 and ta == 0.0:
                g_a = -direction * STAND_IN  # a piece starts on its boundary
            if not crossed(g_a, g_b, direction):
                continue
            hi = root(IN_FLIGHT, ta, tb, g_a, g_b, y_start, rcont, p, kind, level, x_eq, rest,
                      trial, 1e-15 * max(1.0, t0))
            if hi < best:
                best, fired = hi, candidate
        t_stop = best if fired >= 0 else tb
        if fired == 1 and not rising:
            # a lowest point: if below the touch depth, the touch was passed and left inside
            # this interval; it is found between its start and the turn
            flight_state(t_stop, y_start, p, trial)
            if trial[1] > touch_depth:
                t_stop = root(IN_FLIGHT, ta, t_stop, y[1] - touch_depth, trial[1] - touch_depth,
                              y_start, rcont, p, WHEEL_DEPTH, touch_depth, x_eq, rest, trial,
                              1e-15 * max(1.0, t0))
                fired = 0
        if samples.shape[0] > 0:
            n_samples, added = interior_samples(IN_FLIGHT, t0, ta, t_stop, flight_step, y_start,
                                                p, surface, count, impact, e0, audit, samples,
                                                n_samples, trial)
            needed += added
        if fired < 0:  # the piece's end, as in dwell
            for i in range(6):
                y[i] = probe[i]
        else:
            flight_state(t_stop, y_start, p, y)
        n_samples = sample(t0 + t_stop, y, 0.0, 0.0, PULL_OUT, count, impact, p, e0, audit,
                           samples, n_samples)
        t = t0 + t_stop
        needed += 1
        ta, accel_a = t_stop, accel_b
    state[S_TIME], state[S_SAMPLES], state[S_NEEDED], state[S_STEPS] = t, n_samples, needed, \
        steps
    return fired


@njit(**CALLED)
def flight_stage(p, nodes, weights, falls, samples, state, y, work):
    """Lift-off: the fall's contact ends and the soil of the next fall is set; then the flight,
    leg by leg (up to a highest point, down to the touch or a lowest point above the soil, and
    so on), and the touch-down that opens the next fall."""
    count, memory = int(state[S_COUNT]), int(p[24])
    record = falls[count - 1]
    record[F_LIFTOFF_TIME], record[F_RUT_DEPTH] = state[S_TIME], y[1]
    if store_soil(state, soil_of_fall(p, count + 1)):
        state[S_FLAGS] = int(state[S_FLAGS]) | EXTRAPOLATED
    if memory == 0:
        touch_depth = y[1]
    elif memory == 1:
        touch_depth = state[S_DEEPEST]
    else:
        line = state[S_LINE_DEPTH:S_LINE_DEPTH + 3]
        touch_depth = line[0] - line[1] / line[2]
    rising = True
    while True:
        state[S_SAMPLES] = sample(state[S_TIME], y, 0.0, 0.0, PULL_OUT, count, state[S_IMPACT], p,
                                  state[S_E0], state[S_AUDIT_DEVIATION:S_AUDIT_DEVIATION + 2],
                                  samples, int(state[S_SAMPLES]))
        state[S_NEEDED] += 1
        if not rising and y[1] >= touch_depth:
            break  # a highest point not above the touch depth touches there
        fired = flight_leg(p, samples, state, y, work, touch_depth, rising)
        if fired < 0:
            finish(state)
            return
        if rising:
            if math.isnan(record[F_APEX]) or record[F_RUT_DEPTH] - y[1] > record[F_APEX]:
                record[F_APEX], record[F_APEX_TIME] = record[F_RUT_DEPTH] - y[1], state[S_TIME]
            rising = False
        elif fired == 0:
            break
        else:
            rising = True
    touch_down(p, nodes, weights, falls, state, y)


@njit(**CALLED)
def touch_down(p, nodes, weights, falls, state, y):
    """The wheel touches the soil: a new fall opens, on the surface the memory gives; with
    plastic memory the wheel's momentum is lost into the soil (an impact) and it is held,
    sinks or is pulled out at once by the load."""
    count, memory = int(state[S_COUNT]), int(p[24])
    if count >= min(int(p[22]), falls.shape[0]):
        finish(state, MAX_FALLS)
        return
    if memory == 0:
        state[S_SURFACE] = y[1]
    record = falls[count]
    open_fall(record, count + 1.0, state[S_TIME], y, state[S_SURFACE],
              state[S_DENSITY:S_DENSITY + 7])
    state[S_COUNT] = count + 1
    if memory == 0:
        state[S_STAGE] = SINKAGE
    elif memory == 2:
        state[S_STAGE], state[S_ASCENDING] = ELASTIC, 0.0
    else:
        loss = 0.5 * p[1] * y[3] ** 2
        state[S_IMPACT] += loss
        record[F_IMPACT_LOSS] = loss
        y[3] = 0.0
        held = load(y, p)
        if held < -LOAD_TOLERANCE * (p[0] + p[1]) * p[4]:
            record[F_DWELL_START] = record[F_DWELL_END] = state[S_TIME]
            state[S_STAGE] = PULL_OUT
        elif held > law_force(int(p[23]), y[1], p[5], p[6], p[8], state[S_PRESSURE_COEFFICIENT],
                              state[S_K_Z], nodes, weights):
            state[S_STAGE] = SINKAGE
        else:
            state[S_STAGE] = DWELL
