"""The paper's equations written out again for the tests, with no softfall code.

Each function restates one equation from the paper (numbers as printed: f = 1.4286, the density
law's cubics, Eq. 31's units) so that a test can set a simulation's per-fall table against a
hand calculation; :class:`QuarterRover` integrates Eqs. (25-27) stage by stage with scipy's
``solve_ivp`` (wheel sinking, held in dwell, on Wong's line, flying), for the first falls of a run.
Inputs are plain floats in SI units, read off a scenario's fields.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad, solve_ivp

F_TRIANGLE = 1.4286  # Eq. (19) as printed
G0 = 9.80665  # standard gravity, Eq. (31)'s kgf


def multipass(fall, slip, k_1, k_2, k_3):
    """X_n / X_o of Eqs. (9-10) for fall number `fall` (n_p = fall - 1; none before fall 1)."""
    n_p = fall - 1
    return 1.0 + ((1.0 - math.exp(-slip / k_1)) * k_2 if n_p > 0 else 0.0) + k_3 * n_p


def density_law(density, n):
    """Eqs. (13-14) at mass density [kg/m^3] in g/cm^3, to SI by Eq. (31): (k_c, k_phi)."""
    rho = density / 1000.0
    k_c = 54.1103 * rho**3 - 297.7516 * rho**2 + 533.0698 * rho - 312.9684  # kgf/cm^(n+1)
    k_phi = 6.7547 * rho**3 - 20.5060 * rho**2 + 16.4391 * rho - 1.0548  # kgf/cm^(n+2)
    return k_c * G0 * 10 ** (2 * (1 + n)), k_phi * G0 * 10 ** (2 * (2 + n))


@dataclass(frozen=True)
class FallSoil:
    """The soil of one fall by hand: Bekker moduli in SI, density, cohesion."""

    k_c: float
    k_phi: float
    density: float
    cohesion: float


def soil_of_fall(scenario, fall):
    """The soil that fall `fall` meets: Eqs. (9-14, 31) under the scenario's soil change,
    Reece's gravity scaling (k_phi times g / g0) if asked."""
    soil, options = scenario.soil, scenario.options
    change = options.soil_change
    factor = 1.0 if change == "none" else multipass(fall, options.slip, soil.multipass_k1,
                                                    soil.multipass_k2, soil.multipass_k3)
    density = (soil.density if soil.density is not None else math.nan) * factor
    if change == "density-law":
        k_c, k_phi = density_law(density, soil.n)
    else:  # none, or Reece's form with k'_c, k'_phi fixed: k_c ~ c, k_phi ~ gamma
        k_c, k_phi = soil.k_c * factor, soil.k_phi * factor
    if options.reece_gravity_scaling:
        k_phi *= scenario.gravity / G0
    return FallSoil(k_c, k_phi, density, soil.cohesion * factor)


def k_z(scenario, fall_soil):
    """Eqs. (22-23) with Eq. (5): k_z = f sqrt(r) (2r)^m (k_c + b k_phi)."""
    r, b = scenario.wheel.radius, scenario.wheel.width
    return (F_TRIANGLE * math.sqrt(r) * (2 * r) ** scenario.soil.diameter_exponent
            * (fall_soil.k_c + b * fall_soil.k_phi))


def bottom_pressure(scenario, fall_soil, s):
    """Eq. (2) with Eq. (6)'s diameter factor at the wheel's lowest point: K s^n."""
    r, b, soil = scenario.wheel.radius, scenario.wheel.width, scenario.soil
    return (fall_soil.k_c / b + fall_soil.k_phi) * (2 * r) ** soil.diameter_exponent * s**soil.n


def wheel_force(scenario, fall_soil, s):
    """The soil force [N] at sinkage s [m] by the scenario's law: Eq. (24), Eq. (17) without
    the small-angle step, or Bekker's pressure over the contact arc (adaptive quadrature)."""
    if s <= 0:
        return 0.0
    law, r, b, n = (scenario.options.force_law, scenario.wheel.radius, scenario.wheel.width,
                    scenario.soil.n)
    if law == "triangular":
        return k_z(scenario, fall_soil) * s ** (n + 0.5)
    theta_1 = math.acos(1 - s / r)
    if law == "triangular-exact":
        return 2 * b * bottom_pressure(scenario, fall_soil, s) * s / theta_1
    pressure = bottom_pressure(scenario, fall_soil, 1.0)  # K, Eq. (2) per unit s^n
    arc = quad(lambda theta: (r * (math.cos(theta) - math.cos(theta_1))) ** n * math.cos(theta),
               0.0, theta_1, epsabs=0.0, epsrel=1e-13, limit=200)[0]
    return 2 * b * r * pressure * arc


def force_slope(scenario, fall_soil, s):
    """dF/ds at s, by a fourth-order central difference (rounding ~1e-11 relative)."""
    h = 1e-4 * s
    values = [wheel_force(scenario, fall_soil, s + k * h) for k in (-2, -1, 1, 2)]
    return (values[0] - 8 * values[1] + 8 * values[2] - values[3]) / (12 * h)


def wong_line_slope(scenario, fall_soil, z_a):
    """Slope [N/m] of Wong's unloading line on the wheel from z_A: F_A k_A / p_A with
    k_A = k_0 + k_uA z_A (Eqs. 7-8), raised where it is below the secant F_A / z_A or the
    tangent dF/dz at z_A (else the line would run above the virgin curve)."""
    soil = scenario.soil
    force = wheel_force(scenario, fall_soil, z_a)
    wong = force * (soil.wong_k0 + soil.wong_kuA * z_a) / bottom_pressure(scenario, fall_soil, z_a)
    return max(wong, force / z_a, force_slope(scenario, fall_soil, z_a))


class QuarterRover:
    """Eqs. (25-27) by solve_ivp, stage by stage, for a scenario's first falls.

    State (z_s, z_us, v_s, v_us), down positive, 0 at first contact. Steps at most `max_step`
    [s] so that no short hop is stepped over. Records the depth of every stop of the wheel.
    """

    def __init__(self, scenario, max_step=1e-4, rtol=1e-12):
        rover = scenario.rover
        self.scenario = scenario
        self.m_s, self.m_us = rover.sprung_mass, rover.unsprung_mass
        self.k_s, self.c_s = rover.suspension_stiffness, rover.suspension_damping
        self.g = scenario.gravity
        self.max_step, self.rtol = max_step, rtol

    def suspension(self, y):
        return self.k_s * (y[0] - y[1]) + self.c_s * (y[2] - y[3])

    def load(self, y):
        """Load of the wheel on the soil, m_us g + suspension force."""
        return self.m_us * self.g + self.suspension(y)

    def _run(self, rhs, t, y, events, horizon):
        for event in events:
            event.terminal = True
        solution = solve_ivp(rhs, (t, t + horizon), y, method="DOP853", rtol=self.rtol,
                             atol=1e-14, max_step=self.max_step, events=events)
        assert solution.status == 1, "no stage boundary within the horizon"
        fired = next(i for i, times in enumerate(solution.t_events) if len(times))
        return fired, solution.t_events[fired][0], solution.y_events[fired][0].copy()

    def free(self, force):
        def rhs(t, y):
            suspension, f = self.suspension(y), force(y[1])
            return [y[2], y[3], self.g - suspension / self.m_s,
                    self.g + (suspension - f) / self.m_us]
        return rhs

    def sink(self, t, y, force):
        """Sinking until the wheel stops (its speed falls through zero)."""
        def stopped(t, y):
            return y[3]
        stopped.direction = -1
        _, t, y = self._run(self.free(force), t, y, [stopped], 1.0)
        y[3] = 0.0
        return t, y

    def dwell(self, t, y, force_max, horizon=1.0):
        """The wheel held: ('lift', ...) once the load falls below 0, ('sink', ...) once it
        passes F_max."""
        def rhs(t, y):
            return [y[2], 0.0, self.g - self.suspension(y) / self.m_s, 0.0]

        def lifts(t, y):
            return self.load(y)

        def sinks(t, y):
            return self.load(y) - force_max
        lifts.direction, sinks.direction = -1, 1
        fired, t, y = self._run(rhs, t, y, [lifts, sinks], horizon)
        return ("lift", "sink")[fired], t, y

    def on_line(self, t, y, line):
        """On Wong's line (depth z_A, force F_A, slope): ('lift', ...) at its release depth,
        ('sink', ...) back past z_A onto the virgin curve."""
        z_a, f_a, slope = line
        release = z_a - f_a / slope

        def lifts(t, y):
            return y[1] - release

        def sinks(t, y):
            return y[1] - z_a
        lifts.direction, sinks.direction = -1, 1
        force = self.free(lambda z: max(0.0, f_a - slope * (z_a - z)))
        fired, t, y = self._run(force, t, y, [lifts, sinks], 1.0)
        return ("lift", "sink")[fired], t, y

    def fly(self, t, y, touch_depth):
        """Both masses fly (F = 0) until the wheel comes down to `touch_depth`."""
        def apex(t, y):
            return y[3]

        def touches(t, y):
            return y[1] - touch_depth
        apex.direction, touches.direction = 1, 1
        _, t, y = self._run(self.free(lambda z: 0.0), t, y, [apex], 1.0)
        _, t, y = self._run(self.free(lambda z: 0.0), t, y, [touches], 2.0)
        return t, y

    def fall(self, t, y, fall_soil, surface, memory):
        """One fall on the virgin curve of `fall_soil`, sinkage counted from `surface`, until
        lift-off. Returns (t, y) at lift-off, the stops' depths below `surface` and Wong's
        last line (under memory 'wong')."""
        def force(z):
            return wheel_force(self.scenario, fall_soil, z - surface)
        stops, line = [], None
        while True:
            t, y = self.sink(t, y, force)
            stops.append(y[1] - surface)
            if memory == "wong":
                z_a = y[1] - surface
                line = (y[1], force(y[1]), wong_line_slope(self.scenario, fall_soil, z_a))
                what, t, y = self.on_line(t, y, line)
            else:
                what, t, y = self.dwell(t, y, force(y[1]))
            if what == "lift":
                return t, y, stops, line
            y[3] = max(y[3], 0.0)

    def first_falls(self, count):
        """Falls 1..count: [(stops, depth at lift-off, Wong's line or None), ...]."""
        scenario = self.scenario
        memory = scenario.options.memory
        v0 = math.sqrt(2 * self.g * scenario.drop_height)
        t, y = 0.0, np.array([0.0, 0.0, v0, v0])
        surface, deepest, falls = 0.0, 0.0, []
        for number in range(1, count + 1):
            fall_soil = soil_of_fall(scenario, number)
            if memory == "plastic" and number > 1:  # lands on the rigid bottom of its rut
                y[3] = 0.0
                force = wheel_force(scenario, fall_soil, y[1])
                if self.load(y) <= force:
                    what, t, y = self.dwell(t, y, force)
                    assert what == "lift", "this check's cases lift off again"
                    falls.append(([y[1]], y[1], None))
                    t, y = self.fly(t, y, deepest)
                    continue
            t, y, stops, line = self.fall(t, y, fall_soil, surface, memory)
            falls.append((stops, y[1], line))
            deepest = max(deepest, max(stops) + surface)
            if number < count:
                touch = {"reset": y[1], "plastic": deepest, "wong": y[1]}[memory]
                t, y = self.fly(t, y, touch)
                if memory == "reset":
                    surface = y[1]
        return falls
