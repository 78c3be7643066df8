"""The fast engine: the same model as :mod:`.simulate`, compiled with numba.

What differs from the reference engine is only how the equations are solved:

* flight and dwell are linear, so they are solved in closed form (the centre of mass falls
  freely while the suspension's relative motion is a damped oscillator; in dwell the sprung mass
  alone is one), and the damper's work is the oscillator's loss of energy, exactly;
* sinkage and Wong's elastic stage are integrated by Dormand and Prince's 8(5,3) pair with its
  7th-order dense output (Hairer, Norsett & Wanner, *Solving ODEs I*, II.10), the method of the
  reference engine, with the same error control; the first step after a touch-down is sized
  for the force's s^(n+1/2) onset, which is not smooth, instead of being found by rejections;
* every stage boundary is a root of its event function, found by Newton's method kept inside
  the sign change's bracket where the slope is known (the closed forms; the dense output's
  velocity and depth, from its polynomial), else by the Illinois method; steps are bounded by a
  twentieth of the shortest natural period (on Wong's line, of the line's own), as in the
  reference engine, so that a short hop is not stepped over; while sinking, the wheel's speed is
  also checked at its least value inside a step, as a shallow dip through zero can be shorter
  than any bound;
* closed-form stages are searched in pieces that can hold at most one crossing of each
  boundary: in dwell, from turn to turn of the load (the load's rate solves the sprung mass's
  oscillator equation, so its zeros are in closed form, half a damped period apart); in
  flight, pieces certified to hold at most one zero of the wheel's velocity, by the
  oscillator's energy bounds: while the velocity keeps its sign, or its acceleration does (then
  its ends show every crossing).

One case is one call of :func:`simulate_case` on a row of parameters (:data:`PARAMETERS`);
:func:`simulate_rows` runs many rows without the GIL, for threads to share out.
"""

import math

import numpy as np
from numba import njit
from scipy.integrate._ivp import dop853_coefficients as _dop853

#: Row layout of a case's parameters (SI; options as codes).
PARAMETERS = (
    "sprung_mass", "unsprung_mass", "suspension_stiffness", "suspension_damping", "gravity",
    "radius", "width", "drop_height", "n", "k_c", "k_phi", "cohesion", "density",
    "diameter_exponent", "multipass_k1", "multipass_k2", "multipass_k3", "wong_k0", "wong_kuA",
    "slip", "t_end", "rtol", "max_falls", "force_law", "memory", "soil_change",
    "reece_gravity_scaling", "wide_contact_error",
)
P = {name: index for index, name in enumerate(PARAMETERS)}
LAWS = ("triangular", "triangular-exact", "bekker-arc")
MEMORIES = ("reset", "plastic", "wong")
SOIL_CHANGES = ("none", "density-law", "reece")

#: Per-fall record layout, the keys the reference engine records.
FALL_FIELDS = (
    "fall", "touch_time", "wheel_speed_touch", "body_speed_touch", "sinkage_touch",
    "sinkage_max", "sinkage_max_time", "force_max", "work_soil_start", "impact_loss",
    "dwell_start", "dwell_end", "liftoff_time", "flight_apex", "flight_apex_time", "rut_depth",
    "k_z", "unit_weight", "cohesion", "density", "k_c", "k_phi",
)

#: Columns of the recorded samples.
SAMPLE_FIELDS = ("time", "z_s", "z_us", "v_s", "v_us", "soil_force", "sinkage", "stage",
                 "fall", "soil_work", "damper_work", "impact")

TERMINATIONS = ("t_end", "max_falls", "rest")
#: Error codes of a case (0: none). "step_budget": the run took more than :data:`MAX_STEPS`
#: steps and pieces; "bad_arrays": the arrays it was given cannot hold its falls.
ERRORS = ("none", "sinkage_beyond_radius", "contact_past_45_degrees", "step_budget",
          "bad_arrays")
BEYOND_RADIUS, WIDE_CONTACT_ERROR, STEP_BUDGET, BAD_ARRAYS = 1, 2, 3, 4  # codes of ERRORS
#: Flight pieces are certified to show every event at their ends (see the flight stage), but
#: no shorter than this fraction of a twentieth of the suspension's period: where the wheel's
#: speed and acceleration both vanish at once, a hop shorter than that may pass unseen.
SHORTEST_PIECE = 1e-6
#: Most integration steps and closed-form pieces a case may take: a guard, far above what a
#: run within softfall.rules.MAX_PERIODS needs (20 steps a period), against a run that cannot end.
MAX_STEPS = 20_000_000
#: Warning flags (bits).
WIDE_CONTACT, EXTRAPOLATED, LINE_RAISED = 1, 2, 4

SINKAGE, DWELL, PULL_OUT, ELASTIC = 1, 2, 3, 4
#: Event kind of :func:`_root` (beside those of :func:`_event_value`): the wheel's acceleration
#: on the dense output, i.e. the slope of its speed there, whose zero is the least speed.
SPEED_TURN = 6
TRIANGLE_FACTOR = 1.4286
STANDARD_GRAVITY = 9.80665
DENSITY_LOW, DENSITY_HIGH = 1500.0, 1800.0
STEP_FRACTION = 1.0 / 20.0
LOAD_TOLERANCE = 1e-9  # as the reference engine's
#: The value an event function is given at the start of a piece that starts on its boundary
#: (where it is zero, or rounding): the piece is not past it yet.
STAND_IN = 1e-300
#: A recorded series has this many samples per twentieth of the closed-form oscillator's period
#: (flight, dwell), so that it plots smoothly; the engine itself needs only the pieces' ends.
SERIES_DETAIL = 4

#: Compiled once, cached on disk. The small helpers that take arrays (the right-hand side and
#: its force law, the closed forms, events, samples, the dense output) are inlined: as calls,
#: each array passed costs atomic reference-count updates, which took about half of the run time
#: (and contended between threads in a batch). Inlining makes the compile longer (about a minute,
#: once). "contract" lets a * b + c be one fused multiply-add (one rounding instead of two, where
#: the CPU has it): each stage of a step waits on the last, and this shortens the wait (~9% a case).
COMPILED = dict(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})

# Dormand-Prince 8(5,3), the method of the reference engine (scipy's DOP853): its coefficient
# tables are taken from scipy as data, so that both engines integrate with the same method.
_A, _B = _dop853.A, _dop853.B
_E3, _E5, _D = _dop853.E3, _dop853.E5, _dop853.D
STAGES, EXTENDED = _dop853.N_STAGES, _dop853.N_STAGES_EXTENDED
#: The state is (z_s, z_us, v_s, v_us, soil work, damper work); the rates depend on the first
#: four only, so the inner stages of a step are formed for those.
DYNAMIC = 4


# --- soil and force (the same equations as pressure_sinkage, soil_change, wheel_force) -------


@njit(**COMPILED)
def _soil_of_fall(p, fall):
    """(density, unit weight, cohesion, k_c, k_phi, K, k_z, extrapolated) of a fall: Eqs.
    (9-14, 30-31) and (22-23), as :func:`softfall.soil_change.soil_of_fall`."""
    change = int(p[25])
    previous = fall - 1.0
    factor = 1.0
    if change != 0:
        slip_term = (1.0 - math.exp(-p[19] / p[14])) * p[15] if previous > 0 else 0.0
        factor = 1.0 + slip_term + p[16] * previous
    n, width, radius, gravity = p[8], p[6], p[5], p[4]
    density = p[12] * factor
    cohesion = p[11] * factor
    extrapolated = False
    if change == 1:  # density law, Eqs. (13-14) in g/cm^3 and kgf/cm^..., converted by (31)
        rho = density / 1000.0
        k_c = (((54.1103 * rho - 297.7516) * rho + 533.0698) * rho - 312.9684) \
            * STANDARD_GRAVITY * 10.0 ** (2.0 * (1.0 + n))
        k_phi = (((6.7547 * rho - 20.5060) * rho + 16.4391) * rho - 1.0548) \
            * STANDARD_GRAVITY * 10.0 ** (2.0 * (2.0 + n))
        extrapolated = not (DENSITY_LOW <= density <= DENSITY_HIGH)
    else:
        k_c, k_phi = p[9] * factor, p[10] * factor
    if p[26] != 0:
        k_phi *= gravity / STANDARD_GRAVITY
    diameter = (2.0 * radius) ** p[13]
    pressure_coefficient = (k_c / width + k_phi) * diameter
    k_z = TRIANGLE_FACTOR * math.sqrt(radius) * diameter * (k_c + width * k_phi)
    return (density, density * gravity, cohesion, k_c, k_phi, pressure_coefficient, k_z,
            extrapolated)


@njit(**COMPILED)
def shortest_period(p, k_z):
    """Shortest natural period [s] of a case: the suspension's relative mode, or the wheel on
    the soil linearised at its static sinkage (Eq. 24), as the reference engine's."""
    m_s, m_us, k_s, g, radius, n = p[0], p[1], p[2], p[4], p[5], p[8]
    omega_squared = k_s * (1.0 / m_s + 1.0 / m_us)
    s_static = min(((m_s + m_us) * g / k_z) ** (1.0 / (n + 0.5)), radius)
    tangent = (n + 0.5) * k_z * s_static ** (n - 0.5)
    return 2.0 * math.pi / math.sqrt(max(omega_squared, tangent / m_us))


@njit(**COMPILED)
def shortest_periods(parameters, out):
    """:func:`shortest_period` of each row of `parameters`, at its first fall's soil."""
    for case in range(parameters.shape[0]):
        out[case] = shortest_period(parameters[case], _soil_of_fall(parameters[case], 1)[6])


@njit(**COMPILED, inline="always")
def _power(x, exponent):
    """x^exponent for x > 0. The force law is on the integrator's critical path (each stage
    waits for the last), so the half-integer exponents of n = 0, 1/2, 1, 3/2 are formed from a
    square root and a product, about 2.5 times quicker than exp and log."""
    twice = 2.0 * exponent
    if twice == 1.0:
        return math.sqrt(x)
    if twice == 2.0:
        return x
    if twice == 3.0:
        return x * math.sqrt(x)
    if twice == 4.0:
        return x * x
    return math.exp(exponent * math.log(x))


def _force_law(law, s, radius, width, n, pressure_coefficient, k_z, nodes, weights):
    """Soil force [N] at sinkage s [m] by law 0 (Eq. 24), 1 (Eq. 17) or 2 (the arc)."""
    if s <= 0.0:
        return 0.0
    if law == 0:
        return k_z * _power(s, n + 0.5)
    theta_1 = math.acos(1.0 - min(s, radius) / radius)  # past r the run stops at the event
    if theta_1 == 0.0:  # s/r below rounding, as in wheel_force
        return 0.0
    if law == 1:
        return 2.0 * width * pressure_coefficient * _power(s, n + 1.0) / theta_1
    total = 0.0
    for i in range(nodes.size):
        x = nodes[i]
        u = 0.5 * (1.0 + x)
        half_gap = theta_1 * (1.0 - x) / 4.0
        smooth = 2.0 * math.sin(theta_1 * (1.0 + u) / 2.0) * (theta_1 / 4.0) * (
            math.sin(half_gap) / half_gap)
        total += weights[i] * _power(radius * smooth, n) * math.cos(theta_1 * u)
    return width * radius * pressure_coefficient * theta_1 * total


_force_inlined = njit(**COMPILED, inline="always")(_force_law)  # in the right-hand side
_force = njit(**COMPILED)(_force_law)  # elsewhere: a call, compiled once


# --- closed forms ----------------------------------------------------------------------------


@njit(**COMPILED, inline="always")
def _oscillator(t, x0, w0, alpha, omega_squared):
    """Damped oscillator x'' + 2 alpha x' + omega^2 x = 0 from (x0, w0): (x, x') at t.

    ``x = e^(-alpha t) [x0 C + (w0 + alpha x0) S]``, ``x' = e^(-alpha t) [w0 C - (alpha w0 +
    omega^2 x0) S]`` with C, S the cos/sin (or cosh/sinh) pair of ``beta^2 = |omega^2 -
    alpha^2|``, ``S = sin(beta t)/beta``; exact through critical damping, and without overflow
    over long overdamped pieces (past beta t = 20, cosh = sinh = e^(beta t)/2 to double
    precision, which is folded into the decay).
    """
    difference = omega_squared - alpha * alpha
    beta = math.sqrt(abs(difference))
    phase = beta * t
    decay = math.exp(-alpha * t)
    if phase < 1e-4:
        series = phase * phase
        sign = 1.0 if difference > 0 else -1.0
        c = 1.0 - sign * series / 2.0
        s = t * (1.0 - sign * series / 6.0)
    elif difference > 0:
        c, s = math.cos(phase), math.sin(phase) / beta
    elif phase < 20.0:
        c, s = math.cosh(phase), math.sinh(phase) / beta
    else:
        decay, c = 1.0, 0.5 * math.exp(phase - alpha * t)
        s = c / beta
    return (decay * (x0 * c + (w0 + alpha * x0) * s),
            decay * (w0 * c - (alpha * w0 + omega_squared * x0) * s))


@njit(**COMPILED, inline="always")
def _flight_state(t, y0, p, out):
    """Both masses airborne: the centre of mass falls freely, the relative motion of the
    suspension is a damped oscillator (Eqs. 25-26 with F = 0); damper work from its energy."""
    m_s, m_us, k_s, c_s, g = p[0], p[1], p[2], p[3], p[4]
    total = m_s + m_us
    reduced = m_s * m_us / total
    z_com = (m_s * y0[0] + m_us * y0[1]) / total
    v_com = (m_s * y0[2] + m_us * y0[3]) / total
    x0, w0 = y0[0] - y0[1], y0[2] - y0[3]
    x, w = _oscillator(t, x0, w0, c_s / (2.0 * reduced), k_s / reduced)
    z = z_com + v_com * t + 0.5 * g * t * t
    v = v_com + g * t
    out[0], out[1] = z + m_us / total * x, z - m_s / total * x
    out[2], out[3] = v + m_us / total * w, v - m_s / total * w
    out[4] = y0[4]
    out[5] = y0[5] + 0.5 * (reduced * (w0 * w0 - w * w) + k_s * (x0 * x0 - x * x))


@njit(**COMPILED, inline="always")
def _dwell_state(t, y0, p, out):
    """Wheel held at rest: the sprung mass oscillates about its equilibrium on the spring."""
    m_s, k_s, c_s, g = p[0], p[2], p[3], p[4]
    x_eq = m_s * g / k_s
    y_rel0 = y0[0] - y0[1] - x_eq
    y_rel, w = _oscillator(t, y_rel0, y0[2], c_s / (2.0 * m_s), k_s / m_s)
    out[0], out[1], out[2], out[3], out[4] = y0[1] + x_eq + y_rel, y0[1], w, 0.0, y0[4]
    out[5] = y0[5] + 0.5 * (m_s * (y0[2] * y0[2] - w * w) + k_s * (y_rel0 * y_rel0
                                                                    - y_rel * y_rel))


@njit(**COMPILED, inline="always")
def _inverse_eighth_root(err):
    """err^(-1/8), the step-size controller's factor, by three square roots (quicker than pow,
    and the next step waits for it)."""
    return 1.0 / math.sqrt(math.sqrt(math.sqrt(err)))


# --- the run ---------------------------------------------------------------------------------


@njit(**COMPILED, inline="always")
def _load(y, p):
    """Load the wheel puts on the soil, L = m_us g + k_s (z_s - z_us) + c_s (v_s - v_us)."""
    return p[1] * p[4] + p[2] * (y[0] - y[1]) + p[3] * (y[2] - y[3])


@njit(**COMPILED, inline="always")
def _stage_force(z_us, p, mode, surface, pressure_coefficient, k_z, line, nodes, weights):
    """Soil force on the wheel at depth z_us in a sinkage (virgin curve) or elastic (Wong's
    line) stage. (Scalars rather than the soil's tuple: numba passes the mixed tuple at ~100 ns
    a call.)"""
    if mode == SINKAGE:
        return _force_inlined(int(p[23]), z_us - surface, p[5], p[6], p[8],
                              pressure_coefficient, k_z, nodes, weights)
    return max(0.0, line[1] - line[2] * (line[0] - z_us))


@njit(**COMPILED, inline="always")
def _rates(z_s, z_us, v_s, v_us, p, mode, surface, pressure_coefficient, k_z, line, nodes,
           weights, out, row):
    """Eqs. (25-27) with the stage's soil force, and the rates of soil and damper work, stored
    in row `row` of `out`; returns the accelerations (a_s, a_us) and the force. (Of scalars, so
    that a step's stages pass them on in registers: the stages wait on each other.)"""
    suspension = p[2] * (z_s - z_us) + p[3] * (v_s - v_us)
    force = _stage_force(z_us, p, mode, surface, pressure_coefficient, k_z, line, nodes, weights)
    # (multiplied by the inverse masses, whose divisions wait for nothing: a division's latency
    # here cost ~10% of a step)
    a_s = p[4] - suspension * (1.0 / p[0])
    a_us = p[4] + (suspension - force) * (1.0 / p[1])
    out[row, 0], out[row, 1], out[row, 2], out[row, 3] = v_s, v_us, a_s, a_us
    out[row, 4] = force * v_us
    out[row, 5] = p[3] * (v_s - v_us) * (v_s - v_us)
    return a_s, a_us, force


@njit(**COMPILED, inline="always")
def _rhs(y, p, mode, surface, pressure_coefficient, k_z, line, nodes, weights, out, row):
    """:func:`_rates` at the state y; returns the force."""
    return _rates(y[0], y[1], y[2], y[3], p, mode, surface, pressure_coefficient, k_z, line,
                  nodes, weights, out, row)[2]


@njit(**COMPILED)
def _dense_rows(y, y_new, h, stages, p, stage, surface, pressure_coefficient, k_z, line, nodes,
                weights, trial, rcont):
    """The three extra stages of DOP853 and its 7 interpolation rows, for the step y -> y_new."""
    for s in range(STAGES + 1, EXTENDED):
        for i in range(DYNAMIC):
            acc = 0.0
            for j in range(s):
                acc += _A[s, j] * stages[j, i]
            trial[i] = y[i] + h * acc
        _rhs(trial, p, stage, surface, pressure_coefficient, k_z, line, nodes, weights, stages, s)
    for i in range(6):
        delta = y_new[i] - y[i]
        rcont[0, i] = delta
        rcont[1, i] = h * stages[0, i] - delta
        rcont[2, i] = 2.0 * delta - h * (stages[0, i] + stages[STAGES, i])
        for k in range(4):
            acc = 0.0
            for j in range(EXTENDED):
                acc += _D[k, j] * stages[j, i]
            rcont[3 + k, i] = h * acc


@njit(**COMPILED, inline="always")
def _dense(theta, h, y0, rcont, out):
    """DOP853's dense output at ``t0 + theta h`` from its 7 interpolation rows `rcont`."""
    for i in range(6):
        value = 0.0
        for row in range(rcont.shape[0] - 1, -1, -1):
            value += rcont[row, i]
            value *= theta if (rcont.shape[0] - 1 - row) % 2 == 0 else 1.0 - theta
        out[i] = y0[i] + value


@njit(**COMPILED, inline="always")
def _dense_slope(theta, rcont, i):
    """d/dtheta of component i of :func:`_dense` (its nested product differentiated)."""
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


@njit(**COMPILED, inline="always")
def _event_value(kind, y, p, level, x_eq, rest):
    """Event functions of the stages, as signed distances to the boundary."""
    if kind == 0:  # wheel velocity (max sinkage, apex)
        return y[3]
    if kind == 1:  # wheel depth relative to `level`
        return y[1] - level
    if kind == 2:  # load on the soil minus `level` (0: pull-out; F_max: sinks again)
        return _load(y, p) - level
    if kind == 3:  # dwell rest margin, Cauchy-Schwarz bound on the sprung mass's oscillation
        energy = 0.5 * p[0] * y[2] ** 2 + 0.5 * p[2] * (y[0] - y[1] - x_eq) ** 2
        bound = math.sqrt(2.0 * energy * (p[2] + p[3] ** 2 / p[0]))
        weight = (p[0] + p[1]) * p[4]
        return min(weight - bound, level - weight - bound)
    # kind 4: rest margin on Wong's elastic line; rest = (slope, z_eq, threshold)
    energy = (0.5 * p[0] * y[2] ** 2 + 0.5 * p[1] * y[3] ** 2
              + 0.5 * p[2] * (y[0] - y[1] - x_eq) ** 2 + 0.5 * rest[0] * (y[1] - rest[1]) ** 2)
    return rest[2] - energy


@njit(**COMPILED, inline="always")
def _held_load_rates(y, p):
    """With the wheel held (dwell; Eq. 25 with v_us = 0): the rate of the load,
    k_s v_s + c_s a_s, and the rate's rate."""
    m_s, k_s, c_s = p[0], p[2], p[3]
    acceleration = p[4] - (k_s * (y[0] - y[1]) + c_s * y[2]) / m_s
    rate = k_s * y[2] + c_s * acceleration
    return rate, k_s * acceleration - c_s * rate / m_s


@njit(**COMPILED, inline="always")
def _event_slope(mode, kind, y, p):
    """Time derivative of an event function in flight (mode 2) or dwell (mode 1), where the
    closed form gives it (Eqs. 25-26, with F = 0 in flight and v_us = 0 in dwell); NaN elsewhere
    (dense output, rest margins)."""
    if mode == 2 and kind == 0:  # the wheel's acceleration in flight
        return p[4] + (p[2] * (y[0] - y[1]) + p[3] * (y[2] - y[3])) / p[1]
    if mode == 2 and kind == 1:
        return y[3]
    if mode == 1 and kind == 2:
        return _held_load_rates(y, p)[0]
    return math.nan


@njit(**COMPILED, inline="always")
def _load_turns(y, p):
    """Turns of the load in a dwell that starts at y: (the first after the start, the spacing of
    the next ones; inf: none).

    The load's rate R = k_s v_s + c_s a_s is a combination of the sprung mass's oscillator state
    (Eq. 25 with v_us = 0), so it solves the same equation: R(t) = e^(-alpha t) [R_0 C + (R_0' +
    alpha R_0) S] (as in :func:`_oscillator`), whose zeros are in closed form: half a damped
    period apart, or at most one when overdamped.
    """
    alpha = p[3] / (2.0 * p[0])
    difference = p[2] / p[0] - alpha * alpha
    rate, rate_rate = _held_load_rates(y, p)
    growth = rate_rate + alpha * rate
    # zeros where tan(beta t) = x (overdamped: tanh), x = -R_0 beta / growth; so written, nothing
    # cancels near critical damping (as beta -> 0 both tend to the linear t = -R_0 / growth)
    beta = math.sqrt(abs(difference))
    x = 0.0 if rate == 0.0 else -rate * beta / growth  # (growth 0: x infinite, a quarter turn)
    if difference > 0.0:  # the first positive root of tan; one at the start is not a turn
        return (math.atan(x) + (math.pi if x <= 0.0 else 0.0)) / beta, math.pi / beta
    if difference < 0.0:
        return (math.atanh(x) / beta if 0.0 < x < 1.0 else math.inf), math.inf
    first = -rate / growth if rate != 0.0 else 0.0
    return (first if first > 0.0 else math.inf), math.inf


@njit(**COMPILED, inline="always")
def _state_at(mode, x, y0, h, rcont, p, out):
    """State at `x`: dense output at theta = x of a step h (mode 0), or x seconds into a dwell
    (mode 1) or a flight (mode 2) from y0."""
    if mode == 0:
        _dense(x, h, y0, rcont, out)
    elif mode == 1:
        _dwell_state(x, y0, p, out)
    else:
        _flight_state(x, y0, p, out)


@njit(**COMPILED)  # a call: inlined at its eight sites, the compile took 94 s instead of 56 s
def _root(mode, lo, hi, g_lo, g_hi, y0, h, rcont, p, kind, level, x_eq, rest, probe,
          tolerance):
    """The event (kind, level) between lo and hi, where it changes sign: Newton's method kept
    inside the bracket where the event's slope is known (closed forms; on the dense output the
    velocity and the depth), else Illinois' secant. Newton's points are aimed half a tolerance
    past the boundary, so that once converged the next point closes the bracket.

    Returns the end of the final bracket past the boundary (the event is then over); a zero
    counts as not yet crossed, so a piece that starts on its boundary finds the crossing inside.
    """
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
        _state_at(mode, mid, y0, h, rcont, p, probe)
        g_mid = (_dense_slope(mid, rcont, 3) if kind == SPEED_TURN
                 else _event_value(kind, probe, p, level, x_eq, rest))
        if mode == 0:
            slope = _dense_slope(mid, rcont, 3 if kind == 0 else 1) if kind <= 1 else math.nan
        else:
            slope = _event_slope(mode, kind, probe, p)
        newton = mid - g_mid / slope  # NaN: no slope, or flat
        if g_mid != 0.0 and (g_mid > 0) == (g_hi > 0):  # a zero counts as not yet crossed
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


@njit(**COMPILED, inline="always")
def _sample(t, y, force, sinkage, stage, fall, impact, p, e0, audit, samples, n_samples):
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


@njit(**COMPILED, inline="always")
def _soil_record(row, soil):
    row[16], row[17], row[18], row[19], row[20], row[21] = (soil[6], soil[1], soil[2], soil[0],
                                                            soil[3], soil[4])


@njit(**COMPILED)
def _interior_samples(mode, t0, ta, tb, resolution, y_start, p, surface, count, impact, e0, audit,
                      samples, n_samples, state):
    """Record evenly spaced states inside the closed-form piece [ta, tb] of a dwell (mode 1) or
    a flight (mode 2) that started at t0 from y_start, SERIES_DETAIL per `resolution` of its
    length, so that plots of it are smooth (the engine needs only its ends). Returns the
    samples recorded so far and how many this piece adds to those needed."""
    parts = SERIES_DETAIL * math.ceil((tb - ta) / resolution)
    for k in range(1, parts):
        x = ta + (tb - ta) * k / parts
        if mode == 1:
            _dwell_state(x, y_start, p, state)
        else:
            _flight_state(x, y_start, p, state)
        force, sinkage, stage = 0.0, 0.0, PULL_OUT
        if mode == 1:
            force, sinkage, stage = _load(state, p), max(state[1] - surface, 0.0), DWELL
        n_samples = _sample(t0 + x, state, force, sinkage, stage, count, impact, p, e0, audit,
                            samples, n_samples)
    return n_samples, parts - 1


@njit(**COMPILED)
def simulate_case(p, nodes, weights, falls, samples):
    """Run one case; fills `falls` (max_falls x len(FALL_FIELDS)) and, if it has rows,
    `samples` (rows x len(SAMPLE_FIELDS)).

    Returns ``(falls recorded, termination code, error code, warning flags, energy residual,
    samples recorded, samples needed)``.
    """
    m_s, m_us, k_s, g, radius = p[0], p[1], p[2], p[4], p[5]
    law, memory, max_falls, t_end = int(p[23]), int(p[24]), int(p[22]), p[20]
    rtol = p[21]
    weight = (m_s + m_us) * g
    x_eq = m_s * g / k_s
    v0 = math.sqrt(2.0 * g * p[7])
    length = max(radius, p[7], 1e-3)
    speed = max(v0, math.sqrt(g * length))
    energy_scale = (m_s + m_us) * speed * speed
    atol = np.array([length, length, speed, speed, energy_scale, energy_scale]) * rtol * 1e-2
    e0 = 0.5 * (m_s + m_us) * v0 * v0

    # the run's table must hold its falls: never write outside it, whatever the row says
    max_falls = min(max_falls, falls.shape[0])
    if max_falls < 1 or falls.shape[1] < len(FALL_FIELDS):
        return 0, 0, BAD_ARRAYS, 0, 0.0, 0, 0, 0.0
    soil = _soil_of_fall(p, 1)
    flags = EXTRAPOLATED if soil[7] else 0
    n = p[8]
    max_step = STEP_FRACTION * shortest_period(p, soil[6])
    steps = 0  # integration steps and closed-form pieces, against MAX_STEPS
    # closed-form stages: pieces as long as their events allow (see the loops); flight pieces at
    # least a twentieth of its oscillator's period, dwell pieces from turn to turn of the load.
    # The twentieths are also the resolution of a recorded series
    flight_step = STEP_FRACTION * 2.0 * math.pi / math.sqrt(k_s * (1.0 / m_s + 1.0 / m_us))
    dwell_step = STEP_FRACTION * 2.0 * math.pi / math.sqrt(k_s / m_s)
    total, reduced = m_s + m_us, m_s * m_us / (m_s + m_us)

    y = np.array([0.0, 0.0, v0, v0, 0.0, 0.0])
    trial = np.empty(6)
    t = 0.0
    count = 0
    surface = 0.0
    deepest = 0.0
    line = np.zeros(3)  # Wong's unloading line: depth z_A, force F_A, slope
    impact = 0.0
    termination, error = 0, 0
    n_samples, needed = 0, 0
    audit = np.array([0.0, 1e-300])
    stage = SINKAGE
    rest = np.zeros(3)
    ascending = True
    y_start = np.empty(6)
    ga, gb = np.empty(3), np.empty(3)
    h_last = max_step * 1e-2  # first step of a stage: the last accepted one, else small
    stages = np.empty((EXTENDED, 6))
    rcont = np.empty((7, 6))
    y_new = np.empty(6)
    probe = np.empty(6)

    # open fall 1
    falls[0, :] = np.nan
    falls[0, 0], falls[0, 1], falls[0, 2], falls[0, 3] = 1.0, 0.0, v0, v0
    falls[0, 4], falls[0, 5], falls[0, 6], falls[0, 8], falls[0, 9] = 0.0, 0.0, 0.0, 0.0, 0.0
    _soil_record(falls[0], soil)
    count = 1

    while True:
        # ---------------------------------------------------------------- sample helper inline
        if stage == SINKAGE or stage == ELASTIC:
            # Dormand-Prince with error control; events located on the dense output.
            if stage == ELASTIC:
                z_a, release = line[0], line[0] - line[1] / line[2]
                z_eq = release + weight / line[2]
                if release < z_eq < z_a:
                    rest[0], rest[1] = line[2], z_eq
                    rest[2] = 0.5 * line[2] * min(z_a - z_eq, z_eq - release) ** 2
                else:
                    rest[0], rest[1], rest[2] = line[2], z_eq, -1e300
                if _event_value(4, y, p, 0.0, x_eq, rest) > 0:
                    termination = 2
                    break
            stage_step = max_step
            if stage == ELASTIC:  # Wong's line is a spring, often stiffer than the virgin curve
                stage_step = min(max_step, STEP_FRACTION * 2.0 * math.pi
                                 / math.sqrt((line[2] + k_s) / m_us))
            h = min(h_last, stage_step)
            if stage == SINKAGE and y[1] <= surface and y[3] > 0.0:
                # touch-down: F ~ k_z s^q (q = n + 1/2) is not smooth at s = 0; a first step
                # whose soil impulse, k_z v^q h^(q+1) / (q+1), is rtol of the wheel's momentum
                q = n + 0.5
                h = min(h, (rtol * m_us * (q + 1.0) / (soil[6] * y[3] ** (q - 1.0)))
                        ** (1.0 / (q + 1.0)))
            force = _rhs(y, p, stage, surface, soil[5], soil[6], line, nodes, weights,
                         stages, 0)
            if t > 0.0:  # each piece opens with its first state, as in the reference engine
                n_samples = _sample(t, y, force, max(y[1] - surface, 0.0), stage, count, impact,
                                    p, e0, audit, samples, n_samples)
                needed += 1
            fired = -1
            first_step, rejected = True, False
            while True:
                steps += 1
                if t >= t_end or steps > MAX_STEPS:
                    if steps > MAX_STEPS:
                        error = STEP_BUDGET
                    break
                h = min(h, stage_step, t_end - t)
                # the stages in the order of one sum at a time (so bitwise the same), but the
                # last stage's rates are added from registers, not memory: each stage waits for
                # the last, and this shortens the wait (a case ~14% quicker)
                k0, k1, k2, k3 = stages[0, 0], stages[0, 1], stages[0, 2], stages[0, 3]
                for s in range(1, STAGES):
                    a0 = a1 = a2 = a3 = 0.0
                    for j in range(s - 1):
                        c = _A[s, j]
                        a0 += c * stages[j, 0]
                        a1 += c * stages[j, 1]
                        a2 += c * stages[j, 2]
                        a3 += c * stages[j, 3]
                    c = _A[s, s - 1]
                    z_s, z_us = y[0] + h * (a0 + c * k0), y[1] + h * (a1 + c * k1)
                    k0, k1 = y[2] + h * (a2 + c * k2), y[3] + h * (a3 + c * k3)  # (v = z')
                    k2, k3, _ = _rates(z_s, z_us, k0, k1, p, stage, surface, soil[5], soil[6],
                                       line, nodes, weights, stages, s)
                for i in range(6):
                    acc = 0.0
                    for j in range(STAGES):
                        acc += _B[j] * stages[j, i]
                    y_new[i] = y[i] + h * acc
                end_force = _rhs(y_new, p, stage, surface, soil[5], soil[6], line, nodes,
                                 weights, stages, STAGES)
                err5, err3 = 0.0, 0.0  # scipy's DOP853 error norm
                for i in range(6):
                    acc5, acc3 = 0.0, 0.0
                    for j in range(STAGES + 1):
                        acc5 += _E5[j] * stages[j, i]
                        acc3 += _E3[j] * stages[j, i]
                    scale = 1.0 / (atol[i] + rtol * max(abs(y[i]), abs(y_new[i])))
                    err5 += (acc5 * scale) ** 2
                    err3 += (acc3 * scale) ** 2
                err = 0.0
                if err5 > 0.0 or err3 > 0.0:
                    err = h * err5 / math.sqrt((err5 + 0.01 * err3) * 6.0)
                if not err <= 1.0:
                    h *= max(0.2, 0.9 * _inverse_eighth_root(err)) if err == err else 0.2
                    rejected = True
                    continue
                dense_ready = False
                # events of the step: (kind, level, direction); earliest root wins
                best = 2.0
                for candidate in range(3):
                    if stage == SINKAGE:
                        if candidate == 0:
                            kind, level, direction = 0, 0.0, -1
                        elif candidate == 1:
                            kind, level, direction = 1, surface + radius, 1
                        else:
                            continue
                    elif candidate == 2:
                        kind, level, direction = 4, 0.0, 1
                    elif ascending:  # release from the line, or the wheel's highest point
                        kind, level, direction = 1, line[0] - line[1] / line[2], -1
                        if candidate == 1:
                            kind, level, direction = 0, 0.0, 1
                    else:  # back onto the virgin curve, or the wheel's deepest point
                        kind, level, direction = 1, line[0], 1
                        if candidate == 1:
                            kind, level, direction = 0, 0.0, -1
                    g0 = _event_value(kind, y, p, level, x_eq, rest)
                    g1 = _event_value(kind, y_new, p, level, x_eq, rest)
                    if g0 == 0.0 and first_step:
                        g0 = -direction * STAND_IN  # a piece starts on its boundary, not past it
                    crossed = (g0 < 0.0 <= g1) if direction > 0 else (g0 > 0.0 >= g1)
                    if not crossed:
                        continue
                    if not dense_ready:
                        _dense_rows(y, y_new, h, stages, p, stage, surface, soil[5], soil[6],
                                    line, nodes, weights, trial, rcont)
                        dense_ready = True
                    root = _root(0, 0.0, 1.0, g0, g1, y, h, rcont, p, kind, level, x_eq, rest,
                                 probe, 1e-15)
                    if root < best:
                        best, fired = root, candidate
                if stage == SINKAGE and fired != 0 and stages[0, 3] < 0.0 <= stages[STAGES, 3]:
                    # the wheel's speed is least inside the step: if below zero there, the
                    # deepest point was passed and left inside it (a shallow dip through zero,
                    # which no step bound resolves), as the reference engine checks too
                    if not dense_ready:
                        _dense_rows(y, y_new, h, stages, p, stage, surface, soil[5], soil[6],
                                    line, nodes, weights, trial, rcont)
                        dense_ready = True
                    turn = _root(0, 0.0, 1.0, h * stages[0, 3], h * stages[STAGES, 3], y, h,
                                 rcont, p, SPEED_TURN, 0.0, x_eq, rest, probe, 1e-15)
                    _dense(turn, h, y, rcont, probe)
                    if probe[3] < 0.0:
                        root = _root(0, 0.0, turn, max(y[3], STAND_IN), probe[3], y, h, rcont, p,
                                     0, 0.0, x_eq, rest, probe, 1e-15)
                        if root < best:
                            best, fired = root, 0
                if stage == ELASTIC and fired == 1:
                    # a turn beyond the line's end: the end was passed and left in this step
                    boundary = line[0] - line[1] / line[2] if ascending else line[0]
                    _dense(best, h, y, rcont, probe)
                    if (probe[1] > boundary) != ascending and probe[1] != boundary:
                        best = _root(0, 0.0, best, y[1] - boundary, probe[1] - boundary, y, h,
                                     rcont, p, 1, boundary, x_eq, rest, probe, 1e-15)
                        fired = 0
                if best <= 1.0:
                    _dense(best, h, y, rcont, y_new)
                    t_new = t + best * h
                else:
                    t_new = t + h
                    fired = -1
                if fired >= 0:  # f at the event's state; else FSAL: the last stage is f(y_new)
                    force = _rhs(y_new, p, stage, surface, soil[5], soil[6], line, nodes, weights,
                                 stages, STAGES)
                else:
                    force = end_force
                t = t_new
                for i in range(6):
                    y[i] = y_new[i]
                    stages[0, i] = stages[STAGES, i]
                n_samples = _sample(t, y, force, max(y[1] - surface, 0.0), stage, count, impact,
                                    p, e0, audit, samples, n_samples)
                needed += 1
                if fired >= 0:
                    break
                first_step = False
                h_last = h
                # scipy's rule (no growth right after a rejected step). Where the bound is
                # reached (0.9 err^(-1/8) h >= stage_step, i.e. err <= reach^8), a branch sets
                # it: the next step then need not wait for err's roots (~6% a case at rtol 1e-8)
                reach = 0.9 * h / stage_step
                reach *= reach
                reach *= reach
                if not rejected and 10.0 * h >= stage_step and err <= reach * reach:
                    h = stage_step
                else:
                    h *= min(1.0 if rejected else 10.0,
                             10.0 if err == 0.0 else 0.9 * _inverse_eighth_root(err))
                rejected = False
            if fired < 0:
                break  # t_end
            if stage == SINKAGE:
                if fired == 1:
                    error = BEYOND_RADIUS
                    break
                y[3] = 0.0
                depth = y[1] - surface
                if depth >= falls[count - 1, 5] or math.isnan(falls[count - 1, 7]):
                    falls[count - 1, 5], falls[count - 1, 6] = depth, t
                    falls[count - 1, 7] = _force(law, depth, radius, p[6], n, soil[5], soil[6],
                                                 nodes, weights)
                if law != 2 and depth > radius * (1.0 - math.cos(math.pi / 4)):
                    if p[27] != 0:
                        error = WIDE_CONTACT_ERROR
                        break
                    flags |= WIDE_CONTACT
                deepest = max(deepest, y[1])
                if memory == 2:
                    # Wong's unloading line from z_A, slope raised where it would cross the curve
                    z_a = y[1]
                    f_a = _force(law, z_a, radius, p[6], n, soil[5], soil[6], nodes, weights)
                    p_a = soil[5] * z_a ** n
                    wong_slope = f_a * (p[17] + p[18] * z_a) / p_a
                    step = 1e-6 * z_a
                    tangent_a = (3.0 * f_a - 4.0 * _force(law, z_a - step, radius, p[6], n,
                                                          soil[5], soil[6], nodes, weights)
                                 + _force(law, z_a - 2 * step, radius, p[6], n, soil[5],
                                          soil[6], nodes, weights)) / (2.0 * step)
                    floor = max(f_a / z_a, tangent_a)
                    if wong_slope < floor:
                        flags |= LINE_RAISED
                    line[0], line[1], line[2] = z_a, f_a, max(wong_slope, floor)
                    stage = ELASTIC
                    ascending = True
                    continue
                if _load(y, p) < -LOAD_TOLERANCE * weight:
                    falls[count - 1, 10] = t
                    falls[count - 1, 11] = t
                    stage = PULL_OUT
                else:
                    stage = DWELL
                    continue
            else:  # ELASTIC: each piece runs between turns of the wheel, z_us monotone in it
                if fired == 2:
                    termination = 2
                    break
                if fired == 1:
                    if not ascending and y[1] > falls[count - 1, 5]:
                        falls[count - 1, 5], falls[count - 1, 6] = y[1], t
                        falls[count - 1, 7] = max(0.0, line[1] - line[2] * (line[0] - y[1]))
                    ascending = not ascending
                    continue
                if not ascending:
                    stage = SINKAGE
                    continue
                stage = PULL_OUT
        if stage == DWELL:
            if math.isnan(falls[count - 1, 10]):
                falls[count - 1, 10] = t
            force_max = _force(law, y[1] - surface, radius, p[6], n, soil[5], soil[6], nodes,
                               weights)
            if _event_value(3, y, p, force_max, x_eq, rest) > 0:
                falls[count - 1, 11] = t
                termination = 2
                break
            n_samples = _sample(t, y, _load(y, p), max(y[1] - surface, 0.0), stage, count,
                                impact, p, e0, audit, samples, n_samples)
            needed += 1
            fired = -1
            t0 = t
            y_start[:] = y
            ta = 0.0
            ga[0] = _event_value(2, y, p, -LOAD_TOLERANCE * weight, x_eq, rest)
            ga[1] = _event_value(2, y, p, force_max, x_eq, rest)
            ga[2] = _event_value(3, y, p, force_max, x_eq, rest)
            # pieces from turn to turn of the load, so that L is monotone in each
            turn, turn_spacing = _load_turns(y, p)
            while fired < 0 and t0 + ta < t_end:
                steps += 1
                if steps > MAX_STEPS:
                    error = STEP_BUDGET
                    break
                tb = min(turn, t_end - t0)
                if tb == turn:
                    turn += turn_spacing
                _dwell_state(tb, y_start, p, probe)
                gb[0] = _event_value(2, probe, p, -LOAD_TOLERANCE * weight, x_eq, rest)
                gb[1] = _event_value(2, probe, p, force_max, x_eq, rest)
                gb[2] = _event_value(3, probe, p, force_max, x_eq, rest)
                best = 1e300
                for candidate in range(3):
                    direction = -1 if candidate == 0 else 1
                    crossed = ((ga[candidate] > 0.0 >= gb[candidate]) if direction < 0
                               else (ga[candidate] < 0.0 <= gb[candidate]))
                    if not crossed:
                        continue
                    level = -LOAD_TOLERANCE * weight if candidate == 0 else force_max
                    kind = 3 if candidate == 2 else 2
                    hi = _root(1, ta, tb, ga[candidate], gb[candidate], y_start, 0.0, rcont, p,
                               kind, level, x_eq, rest, trial, 1e-15 * max(1.0, t0))
                    if hi < best:
                        best, fired = hi, candidate
                t_stop = best if fired >= 0 else tb
                if samples.shape[0] > 0:
                    n_samples, added = _interior_samples(1, t0, ta, t_stop, dwell_step, y_start,
                                                         p, surface, count, impact, e0, audit,
                                                         samples, n_samples, trial)
                    needed += added
                # the piece's end: `probe`, unless an event came first (no helper here: numba
                # keeps the reference counts of arrays passed through nested inlined helpers,
                # which cost ~10% of a run)
                if fired < 0:
                    for i in range(6):
                        y[i] = probe[i]
                else:
                    _dwell_state(t_stop, y_start, p, y)
                n_samples = _sample(t0 + t_stop, y, _load(y, p), max(y[1] - surface, 0.0), DWELL,
                                    count, impact, p, e0, audit, samples, n_samples)
                t = t0 + t_stop
                needed += 1
                ta = t_stop
                for i in range(3):
                    ga[i] = gb[i]
            falls[count - 1, 11] = t
            if fired < 0:
                break  # t_end
            if fired == 1:
                stage = SINKAGE
                continue
            if fired == 2:
                termination = 2
                break
            stage = PULL_OUT
        if stage == PULL_OUT:
            # lift-off: the fall's contact ends, the soil of the next fall is set
            falls[count - 1, 12] = t
            falls[count - 1, 15] = y[1]
            soil = _soil_of_fall(p, count + 1)
            if soil[7]:
                flags |= EXTRAPOLATED
            if memory == 0:
                touch_depth = y[1]
            elif memory == 1:
                touch_depth = deepest
            else:
                touch_depth = line[0] - line[1] / line[2]
            # in pieces between turns of the wheel (z_us monotone in each): up to its highest
            # point, then down to the touch or a lowest point above the soil, and so on
            landed, rising = False, True
            while not landed:
                t0, ta, fired = t, 0.0, -1
                n_samples = _sample(t, y, 0.0, 0.0, PULL_OUT, count, impact, p, e0, audit,
                                    samples, n_samples)
                needed += 1
                if not rising and y[1] >= touch_depth:
                    landed = True  # a highest point not above the touch depth touches there
                    break
                y_start[:] = y
                while fired < 0 and t0 + ta < t_end:
                    steps += 1
                    if steps > MAX_STEPS:
                        error = STEP_BUDGET
                        break
                    # A piece is certified to hold at most one zero of v_us, so that its ends
                    # show every event (the apex; the touch or a lowest point). Bounds from the
                    # suspension's oscillator (Eqs. 25-26 with F = 0), whose energy only decays:
                    # |w| <= speed, |w'| and |w''| likewise, so |a_us'| <= `change`. Either the
                    # centre of mass's speed, g t + const, stays farther than `swing` from 0
                    # (v_us keeps its sign), or a_us keeps its sign for |a_us| / change (v_us is
                    # monotone), or v_us does while |v_us| - |a_us| t - change t^2 / 2 > 0.
                    # (A twentieth of a period, the bound before, let a hop of 0.5 um and 0.7 ms
                    # in and out of the rut pass between a piece's ends.)
                    relative = y[2] - y[3]
                    energy = reduced * relative * relative + k_s * (y[0] - y[1]) ** 2  # 2E
                    speed = math.sqrt(energy / reduced)
                    swing = (1.0 + 1e-6) * m_s / total * speed
                    jerk = (k_s * speed + p[3] * math.sqrt(energy * (k_s + p[3] * p[3] / reduced))
                            / reduced) / reduced
                    centre = (m_s * y[2] + m_us * y[3]) / total
                    if centre > swing or jerk == 0.0:  # (no oscillation: free fall with the body)
                        # v_us keeps its sign from here on, so the piece may run until the
                        # wheel must have touched: |w| <= amplitude puts it within
                        # m_s/M amplitude of the centre, which falls freely. (Not to t_end:
                        # a piece scaled by t_end made the touch's root depend on it.)
                        amplitude = math.sqrt(energy / k_s)
                        reach = max(touch_depth + m_s / total * amplitude
                                    - (m_s * y[0] + m_us * y[1]) / total, 0.0)
                        root = math.sqrt(centre * centre + 2.0 * g * reach)
                        by_then = (2.0 * reach / (root + centre) if centre > 0.0
                                   else (root - centre) / g)
                        piece = max(flight_step, (1.0 + 1e-6) * by_then)
                    else:
                        piece = (-swing - centre) / g if centre < -swing else 0.0
                        change = (1.0 + 1e-6) * m_s / total * jerk
                        accel, velocity = abs(_event_slope(2, 0, y, p)), abs(y[3])
                        spread = accel + math.sqrt(accel * accel + 2.0 * change * velocity)
                        piece = max(piece, accel / change,
                                    2.0 * velocity / spread if spread > 0.0 else 0.0,
                                    SHORTEST_PIECE * flight_step)
                    tb = min(ta + piece, t_end - t0)
                    _flight_state(tb, y_start, p, probe)
                    best = 1e300
                    for candidate in range(2):
                        if rising:
                            if candidate == 1:
                                continue
                            kind, level, direction = 0, 0.0, 1
                        elif candidate == 0:
                            kind, level, direction = 1, touch_depth, 1
                        else:
                            kind, level, direction = 0, 0.0, -1
                        g_a = _event_value(kind, y, p, level, x_eq, rest)
                        g_b = _event_value(kind, probe, p, level, x_eq, rest)
                        if g_a == 0.0 and ta == 0.0:
                            g_a = -direction * STAND_IN  # a piece starts on its boundary
                        crossed = (g_a < 0.0 <= g_b) if direction > 0 else (g_a > 0.0 >= g_b)
                        if not crossed:
                            continue
                        hi = _root(2, ta, tb, g_a, g_b, y_start, 0.0, rcont, p, kind, level,
                                   x_eq, rest, trial, 1e-15 * max(1.0, t0))
                        if hi < best:
                            best, fired = hi, candidate
                    t_stop = best if fired >= 0 else tb
                    if fired == 1 and not rising:
                        # a lowest point: if below the touch depth, the touch was passed and
                        # left inside this interval; it is found between its start and the turn
                        _flight_state(t_stop, y_start, p, trial)
                        if trial[1] > touch_depth:
                            t_stop = _root(2, ta, t_stop, y[1] - touch_depth,
                                           trial[1] - touch_depth, y_start, 0.0, rcont, p, 1,
                                           touch_depth, x_eq, rest, trial, 1e-15 * max(1.0, t0))
                            fired = 0
                    if samples.shape[0] > 0:
                        n_samples, added = _interior_samples(2, t0, ta, t_stop, flight_step,
                                                             y_start, p, surface, count, impact,
                                                             e0, audit, samples, n_samples, trial)
                        needed += added
                    if fired < 0:  # the piece's end, as in dwell
                        for i in range(6):
                            y[i] = probe[i]
                    else:
                        _flight_state(t_stop, y_start, p, y)
                    n_samples = _sample(t0 + t_stop, y, 0.0, 0.0, PULL_OUT, count, impact, p, e0,
                                        audit, samples, n_samples)
                    t = t0 + t_stop
                    needed += 1
                    ta = t_stop
                if fired < 0:
                    break  # t_end
                if rising:
                    if math.isnan(falls[count - 1, 13]) or (
                            falls[count - 1, 15] - y[1] > falls[count - 1, 13]):
                        falls[count - 1, 13] = falls[count - 1, 15] - y[1]
                        falls[count - 1, 14] = t
                    rising = False
                elif fired == 0:
                    landed = True
                else:
                    rising = True
            if not landed:
                break  # t_end
            # touch: a new fall
            if count >= max_falls:
                termination = 1
                break
            if memory == 0:
                surface = y[1]
            row_index = count
            falls[row_index, :] = np.nan
            falls[row_index, 0], falls[row_index, 1] = count + 1.0, t
            falls[row_index, 2], falls[row_index, 3] = y[3], y[2]
            falls[row_index, 4] = y[1] - surface
            falls[row_index, 5], falls[row_index, 6] = y[1] - surface, t
            falls[row_index, 8], falls[row_index, 9] = y[4], 0.0
            _soil_record(falls[row_index], soil)
            count += 1
            if memory == 0:
                stage = SINKAGE
            elif memory == 2:
                stage = ELASTIC
                ascending = False
            else:
                loss = 0.5 * m_us * y[3] ** 2
                impact += loss
                falls[row_index, 9] = loss
                y[3] = 0.0
                load = _load(y, p)
                if load < -LOAD_TOLERANCE * weight:
                    falls[row_index, 10], falls[row_index, 11] = t, t
                    stage = PULL_OUT
                elif load > _force(law, y[1], radius, p[6], n, soil[5], soil[6], nodes,
                                   weights):
                    stage = SINKAGE
                else:
                    stage = DWELL
    return count, termination, error, flags, audit[0] / audit[1], n_samples, needed, y[4]


@njit(**COMPILED)
def simulate_rows(parameters, nodes, weights, falls, summary):
    """Run every row of `parameters` in turn, without the GIL (so that threads run rows side by
    side); fills `falls` (cases x max_falls x fields) and `summary` (cases x 6: falls,
    termination, error, flags, residual, final soil work)."""
    cases = parameters.shape[0]
    if (parameters.shape[1] < len(PARAMETERS) or nodes.shape[0] < cases
            or weights.shape[0] < cases or nodes.shape[1] != weights.shape[1]
            or falls.shape[0] < cases or summary.shape[0] < cases or summary.shape[1] < 6):
        raise ValueError("simulate_rows: the arrays do not fit the parameter rows")
    empty = np.empty((0, len(SAMPLE_FIELDS)))
    for case in range(cases):
        result = simulate_case(parameters[case], nodes[case], weights[case], falls[case], empty)
        summary[case, 0], summary[case, 1], summary[case, 2] = result[0], result[1], result[2]
        summary[case, 3], summary[case, 4], summary[case, 5] = result[3], result[4], result[7]


# --- the Python side -------------------------------------------------------------------------


def load_engine() -> None:
    """Load the compiled engine from the disk cache (the first time: compile it, about a minute) by
    running a few microseconds of the bundled paper scenario."""
    from pathlib import Path

    from .scenario import load_scenario

    scenario = load_scenario(Path(__file__).parent / "data" / "scenarios" / "paper.toml")
    row = parameters_of(scenario)
    row[P["t_end"]] = 1e-6
    nodes, weights = quadrature(scenario.soil.n, scenario.options.force_law)
    simulate_rows(row[None, :], nodes[None, :], weights[None, :],
                  np.empty((1, scenario.run.max_falls, len(FALL_FIELDS))), np.empty((1, 6)))


def quadrature(n: float, law: str):
    """Gauss-Jacobi nodes and weights for the arc law (zeros of length 1 for the others)."""
    from .wheel_force import ARC_QUADRATURE_NODES, jacobi_rule

    if law != "bekker-arc":
        return np.zeros(ARC_QUADRATURE_NODES), np.zeros(ARC_QUADRATURE_NODES)
    return jacobi_rule(float(n), ARC_QUADRATURE_NODES)


def parameters_of(scenario) -> np.ndarray:
    """A scenario as one row of :data:`PARAMETERS`."""
    from .scenario import numeric_fields

    options = scenario.options
    values = {name: np.nan if value is None else value
              for name, (_, value) in numeric_fields(scenario).items() if name in P}
    values.update(
        force_law=LAWS.index(options.force_law), memory=MEMORIES.index(options.memory),
        soil_change=SOIL_CHANGES.index(options.soil_change),
        reece_gravity_scaling=float(options.reece_gravity_scaling),
        wide_contact_error=float(options.wide_contact == "error"),
    )
    return np.array([values[name] for name in PARAMETERS], dtype=float)


def check_run_lengths(rows: np.ndarray, where) -> None:
    """Refuse, before any run starts, a row whose ``t_end`` spans more than
    :data:`softfall.rules.MAX_PERIODS` of its shortest natural period; `where(i)` names row i."""
    from .rules import MAX_PERIODS, check_run_length

    periods = np.empty(len(rows))
    shortest_periods(rows, periods)
    t_end = rows[:, P["t_end"]]
    with np.errstate(invalid="ignore"):
        bad = ~(t_end <= MAX_PERIODS * periods)
    if bad.any():
        index = int(np.argmax(bad))
        check_run_length(where(index), float(t_end[index]), float(periods[index]))


def _line_raised(flags: int, scenario) -> list:
    """``(message, category)`` of the one warning a run's flags tell that its per-fall table
    does not (the others come from the table: :func:`softfall.results.fall_warnings`)."""
    from .errors import UnloadingLineWarning
    from .results import unloading_line_message

    if flags & LINE_RAISED:
        return [(unloading_line_message(scenario.soil.name), UnloadingLineWarning)]
    return []


def raise_for(error: int, scenario, falls) -> None:
    """Raise the clear error a run's error code stands for (`falls`: its per-fall records, the
    last the fall it stopped in), worded as the reference engine words it."""
    from .errors import SoftfallInputError
    from .wheel_force import beyond_radius, contact_half_angle

    if error == BEYOND_RADIUS:
        raise beyond_radius(scenario.wheel.radius, scenario.wheel.radius)
    if error == WIDE_CONTACT_ERROR:
        fall, depth = int(falls[-1, 0]), float(falls[-1, FALL_FIELDS.index("sinkage_max")])
        angle = math.degrees(float(contact_half_angle(depth, scenario.wheel.radius)))
        raise SoftfallInputError(
            f"fall {fall}: contact half-angle {angle:.1f} deg passes 45 deg, where the "
            f"{scenario.options.force_law!r} law stops holding, and model.wide_contact = "
            "'error'; 'bekker-arc' holds to the wheel's radius")
    if error == STEP_BUDGET:
        raise SoftfallInputError(
            f"the run took more than {MAX_STEPS:.3g} integration steps before t_end = "
            f"{scenario.run.t_end:g} s (a stiff Wong line or soil): lower t_end or max_falls")
    if error == BAD_ARRAYS:
        raise SoftfallInputError(f"run.max_falls = {scenario.run.max_falls}: the engine was "
                                 "given no room for the falls")


def simulate_fast(scenario, samples: int = 4096):
    """The fast engine behind :func:`softfall.simulate` (``engine="fast"``)."""
    from .results import build_result

    row = parameters_of(scenario)
    check_run_lengths(row[None, :], lambda _: "run")
    nodes, weights = quadrature(scenario.soil.n, scenario.options.force_law)
    falls = np.full((scenario.run.max_falls, len(FALL_FIELDS)), np.nan)
    while True:
        buffer = np.empty((samples, len(SAMPLE_FIELDS)))
        count, termination, error, flags, _, recorded, needed, _ = simulate_case(
            row, nodes, weights, falls, buffer)
        if needed <= samples or error:
            break
        samples = needed + 16
    raise_for(error, scenario, falls[:max(count, 1)])
    first = np.zeros((1, len(SAMPLE_FIELDS)))  # the state at first contact
    first[0, 3:5] = scenario.touch_speed
    first[0, 7:9] = SINKAGE, 1
    data = np.vstack([first, buffer[:recorded]])
    return build_result(scenario, dict(zip(SAMPLE_FIELDS, data.T, strict=True)),
                        dict(zip(FALL_FIELDS, falls[:count].T, strict=True)),
                        TERMINATIONS[termination], _line_raised(flags, scenario), "fast")
