"""The stages the fast engine solves in closed form: flight (both masses airborne) and dwell
(the wheel held by the soil), and the turns that cut them into pieces in which no event can be
stepped over."""

import math

from numba import njit

from .layout import CALLED


@njit(**CALLED)
def load(y, p):
    """Load the wheel puts on the soil, L = m_us g + k_s (z_s - z_us) + c_s (v_s - v_us)."""
    return p[1] * p[4] + p[2] * (y[0] - y[1]) + p[3] * (y[2] - y[3])


@njit(**CALLED)
def oscillator(t, x0, w0, alpha, omega_squared):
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


@njit(**CALLED)
def flight_state(t, y0, p, out):
    """Both masses airborne: the centre of mass falls freely, the relative motion of the
    suspension is a damped oscillator (Eqs. 25-26 with F = 0); damper work from its energy."""
    m_s, m_us, k_s, c_s, g = p[0], p[1], p[2], p[3], p[4]
    total = m_s + m_us
    reduced = m_s * m_us / total
    z_com = (m_s * y0[0] + m_us * y0[1]) / total
    v_com = (m_s * y0[2] + m_us * y0[3]) / total
    x0, w0 = y0[0] - y0[1], y0[2] - y0[3]
    x, w = oscillator(t, x0, w0, c_s / (2.0 * reduced), k_s / reduced)
    z = z_com + v_com * t + 0.5 * g * t * t
    v = v_com + g * t
    out[0], out[1] = z + m_us / total * x, z - m_s / total * x
    out[2], out[3] = v + m_us / total * w, v - m_s / total * w
    out[4] = y0[4]
    out[5] = y0[5] + 0.5 * (reduced * (w0 * w0 - w * w) + k_s * (x0 * x0 - x * x))


@njit(**CALLED)
def dwell_state(t, y0, p, out):
    """Wheel held at rest: the sprung mass oscillates about its equilibrium on the spring."""
    m_s, k_s, c_s, g = p[0], p[2], p[3], p[4]
    x_eq = m_s * g / k_s
    y_rel0 = y0[0] - y0[1] - x_eq
    y_rel, w = oscillator(t, y_rel0, y0[2], c_s / (2.0 * m_s), k_s / m_s)
    out[0], out[1], out[2], out[3], out[4] = y0[1] + x_eq + y_rel, y0[1], w, 0.0, y0[4]
    out[5] = y0[5] + 0.5 * (m_s * (y0[2] * y0[2] - w * w) + k_s * (y_rel0 * y_rel0
                                                                    - y_rel * y_rel))


@njit(**CALLED)
def flight_acceleration(y, p):
    """The wheel's acceleration in flight (Eq. 26 with F = 0)."""
    return p[4] + (p[2] * (y[0] - y[1]) + p[3] * (y[2] - y[3])) / p[1]


@njit(**CALLED)
def held_load_rates(y, p):
    """With the wheel held (dwell; Eq. 25 with v_us = 0): the rate of the load,
    k_s v_s + c_s a_s, and the rate's rate."""
    m_s, k_s, c_s = p[0], p[2], p[3]
    acceleration = p[4] - (k_s * (y[0] - y[1]) + c_s * y[2]) / m_s
    rate = k_s * y[2] + c_s * acceleration
    return rate, k_s * acceleration - c_s * rate / m_s


@njit(**CALLED)
def oscillator_zeros(value, rate, alpha, omega_squared):
    """Zeros of a solution R of R'' + 2 alpha R' + omega^2 R = 0 with R(0) = `value`, R'(0) =
    `rate`: (the first after 0, the spacing of the next ones; inf: none).

    R(t) = e^(-alpha t) [R_0 C + (R_0' + alpha R_0) S] (as in :func:`oscillator`), whose zeros
    are in closed form: half a damped period apart, or at most one when overdamped.
    """
    difference = omega_squared - alpha * alpha
    growth = rate + alpha * value
    # zeros where tan(beta t) = x (overdamped: tanh), x = -R_0 beta / growth; so written, nothing
    # cancels near critical damping (as beta -> 0 both tend to the linear t = -R_0 / growth)
    beta = math.sqrt(abs(difference))
    x = 0.0 if value == 0.0 else -value * beta / growth  # (growth 0: x infinite, a quarter turn)
    if difference > 0.0:  # the first positive root of tan; one at the start is not a turn
        return (math.atan(x) + (math.pi if x <= 0.0 else 0.0)) / beta, math.pi / beta
    if difference < 0.0:
        return (math.atanh(x) / beta if 0.0 < x < 1.0 else math.inf), math.inf
    first = -value / growth if value != 0.0 else 0.0
    return (first if first > 0.0 else math.inf), math.inf


@njit(**CALLED)
def load_turns(y, p):
    """Turns of the load in a dwell that starts at y: (the first after the start, the spacing of
    the next ones; inf: none). The load's rate R = k_s v_s + c_s a_s is a combination of the
    sprung mass's oscillator state (Eq. 25 with v_us = 0), so it solves the same equation
    (:func:`oscillator_zeros`)."""
    rate, rate_rate = held_load_rates(y, p)
    return oscillator_zeros(rate, rate_rate, p[3] / (2.0 * p[0]), p[2] / p[0])


@njit(**CALLED)
def suspension_derivatives(y, p):
    """In flight, the suspension's relative motion x = z_s - z_us is a damped oscillator, x'' +
    2 alpha x' + omega^2 x = 0 with alpha = c_s / (2 mu), omega^2 = k_s / mu (Eqs. 25-26 with
    F = 0; mu the reduced mass), whose derivatives solve it too: (alpha, omega^2, x', x'', x''')
    at y."""
    m_s, m_us = p[0], p[1]
    reduced = m_s * m_us / (m_s + m_us)
    alpha, omega_squared = p[3] / (2.0 * reduced), p[2] / reduced
    x1 = y[2] - y[3]
    x2 = -2.0 * alpha * x1 - omega_squared * (y[0] - y[1])
    return alpha, omega_squared, x1, x2, -2.0 * alpha * x2 - omega_squared * x1


@njit(**CALLED)
def flight_jerk(y, p):
    """The wheel's jerk in flight, the rate of :func:`flight_acceleration`: -m_s/M x''' of the
    suspension's relative motion (:func:`suspension_derivatives`)."""
    return -p[0] / (p[0] + p[1]) * suspension_derivatives(y, p)[4]


@njit(**CALLED)
def flight_turns(y, p):
    """Turns of the wheel's acceleration in a flight that starts at y, the zeros of its jerk
    -m_s/M x''' (:func:`flight_jerk`): (the first after the start, their spacing; inf: none),
    in closed form, as x''' solves the suspension's oscillator equation
    (:func:`oscillator_zeros`)."""
    alpha, omega_squared, _, x2, x3 = suspension_derivatives(y, p)
    return oscillator_zeros(x3, -2.0 * alpha * x3 - omega_squared * x2, alpha, omega_squared)


@njit(**CALLED)
def flight_bound(y, p, touch_depth, rising):
    """A time [s] from y by which a flight leg's event has certainly come: rising, the wheel's
    highest point; falling, its touch at `touch_depth` (or a lowest point above it before).

    The suspension's relative motion (x, x') is a damped oscillator (Eqs. 25-26 with F = 0)
    whose energy E only decays, so |x'| <= sqrt(2E/mu) and |x| <= sqrt(2E/k_s). The wheel's
    speed is the centre of mass's, v_c + g t, less m_s/M x', and its depth the centre's less
    m_s/M x. Rising, it is past its highest point once v_c > m_s/M sqrt(2E/mu); falling, it
    has touched once the centre, falling freely, is m_s/M sqrt(2E/k_s) below the touch depth.
    (A leg starts at rest: a rising one at a lift-off or a lowest point, v_us <= 0; a falling
    one at its highest point, v_us >= 0.)
    """
    m_s, m_us, k_s, g = p[0], p[1], p[2], p[4]
    total = m_s + m_us
    reduced = m_s * m_us / total
    relative = y[2] - y[3]
    energy = reduced * relative * relative + k_s * (y[0] - y[1]) ** 2  # 2E
    centre = (m_s * y[2] + m_us * y[3]) / total
    if rising:
        swing = (1.0 + 1e-6) * m_s / total * math.sqrt(energy / reduced)
        return max(swing - centre, 0.0) / g
    amplitude = (1.0 + 1e-6) * math.sqrt(energy / k_s)
    reach = max(touch_depth + m_s / total * amplitude - (m_s * y[0] + m_us * y[1]) / total, 0.0)
    root = math.sqrt(centre * centre + 2.0 * g * reach)
    return 2.0 * reach / (root + centre) if centre > 0.0 else (root - centre) / g
