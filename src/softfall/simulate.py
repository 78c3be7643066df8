"""The reference engine: the quarter rover of Eqs. (25-27) falling again and again on soft soil.

Readable rather than fast: each stage of a fall (docs/model.md, "the three stages") is integrated by
scipy's ``solve_ivp`` (DOP853) with its own right-hand side, and every stage boundary is a
terminal event located by root finding on the dense output. Steps are bounded by a twentieth of
the shortest natural period, so that an event function that crosses zero twice (a short hop) is
not stepped over; where a crossing and its return can be closer than any bound (a shallow dip
of the wheel's speed through zero while sinking), the stage is split at the turns of the
quantity and checked there.

State ``y = [z_s, z_us, v_s, v_us, W_soil, W_damper]``: displacements [m] positive downward from
the position at first contact, velocities [m/s], and the work done on the soil and in the damper
[J], integrated with the motion so that the energy audit is exact to the solver's tolerance.
"""

import math
from types import SimpleNamespace

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from .errors import CutShortWarning, SoftfallInputError, UnloadingLineWarning
from .results import (
    STAGES,
    SimulationResult,
    build_result,
    cut_short_message,
    unloading_line_message,
)
from .rules import check_damper_steps, check_run_length
from .scenario import Scenario
from .soil_change import soil_of_fall
from .wheel_force import (
    FORCE_LAWS,
    TRIANGULAR_LAWS,
    TRIANGULAR_VALID_ANGLE,
    beyond_radius,
    contact_half_angle,
    wong_unloading_line,
)

#: Stage codes in the time series.
SINKAGE, DWELL, PULL_OUT, ELASTIC = 1, 2, 3, 4

#: The wheel lifts off when the load it puts on the soil falls below -LOAD_TOLERANCE times the
#: rover's weight: a load within rounding of zero is no pull-out (it would hop by nothing).
LOAD_TOLERANCE = 1e-9

#: Steps are at most this fraction of the shortest natural period.
STEP_FRACTION = 1.0 / 20.0

#: 8 Chebyshev points on [-1, 1], and the matrix from a polynomial's values there to its
#: Chebyshev coefficients up to degree 7 (a DOP853 step's dense output: _hidden_turn).
CHEBYSHEV = np.cos(np.pi * (np.arange(8) + 0.5) / 8)
TO_CHEBYSHEV = np.linalg.inv(np.polynomial.chebyshev.chebvander(CHEBYSHEV, 7))


def _event(function, direction, terminal=True, start=None):
    """An event for solve_ivp. With `start`, the piece begins on the event's boundary: its value
    there counts as before the crossing, so that a crossing within the first step is found
    inside it rather than at the start (a root at the start is none)."""
    if start is None:
        event = function
    else:
        def event(t, y):
            return function(t, y) if t > start else -direction * 1e-300
    event.direction = direction
    event.terminal = terminal
    return event


class _ReferenceRun:
    """One simulation in progress: constants of the scenario and the state between stages."""

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        rover, wheel, options = scenario.rover, scenario.wheel, scenario.options
        self.m_s, self.m_us = rover.sprung_mass, rover.unsprung_mass
        self.k_s, self.c_s = rover.suspension_stiffness, rover.suspension_damping
        self.g = scenario.gravity
        self.weight = (self.m_s + self.m_us) * self.g
        self.load_tolerance = LOAD_TOLERANCE * self.weight
        self.radius = wheel.radius
        self.law = FORCE_LAWS[options.force_law]
        self.memory = options.memory
        self.t_end = scenario.run.t_end
        self.warnings: list[tuple[str, type]] = []
        self.falls: list[dict] = []
        self.segments: list[tuple] = []
        self.impact_loss = 0.0
        self.deepest = 0.0  # deepest sinkage below the original surface so far [m]
        self.elastic_line = None  # Wong's unloading line of the deepest sinkage so far
        self.fall_soil = self._soil(1)

        v0 = scenario.touch_speed
        length = max(wheel.radius, scenario.drop_height, 1e-3)
        speed = max(v0, math.sqrt(self.g * length))
        energy = (self.m_s + self.m_us) * speed**2
        self.rtol = scenario.run.rtol
        self.atol = self.rtol * np.array([length, length, speed, speed, energy, energy]) * 1e-2
        period = self._shortest_period()
        check_run_length("run", self.t_end, period)
        check_damper_steps("run", self.t_end, self.m_s, self.m_us, self.c_s)
        self.max_step = STEP_FRACTION * period
        self.y0 = np.array([0.0, 0.0, v0, v0, 0.0, 0.0])

    # --- physics ---------------------------------------------------------------------------

    def _soil(self, fall):
        options, wheel = self.scenario.options, self.scenario.wheel
        fall_soil = soil_of_fall(self.scenario.soil, fall, wheel.radius, wheel.width, self.g,
                                 options.soil_change, options.slip,
                                 options.reece_gravity_scaling)
        return fall_soil

    def _shortest_period(self):
        """Shortest natural period [s]: the suspension's relative mode or the wheel on the soil
        linearised at the static sinkage (Eq. 24)."""
        omega_squared = self.k_s * (1.0 / self.m_s + 1.0 / self.m_us)
        contact = self.fall_soil.contact
        s_static = min((self.weight / contact.k_z) ** (1.0 / (contact.n + 0.5)), self.radius)
        tangent = (contact.n + 0.5) * contact.k_z * s_static ** (contact.n - 0.5)
        omega_squared = max(omega_squared, tangent / self.m_us)
        return 2.0 * math.pi / math.sqrt(omega_squared)

    def suspension_force(self, y):
        """Force of spring and damper on the wheel, downward positive [N] (Eqs. 25-26)."""
        return self.k_s * (y[0] - y[1]) + self.c_s * (y[2] - y[3])

    def load(self, y):
        """Load the wheel puts on the soil, ``L = m_us g + k_s (z_s - z_us) + c_s (v_s - v_us)``."""
        return self.m_us * self.g + self.suspension_force(y)

    def virgin_force(self, depth):
        """Soil force [N] on the virgin curve at `depth` of the wheel below the surface the
        memory counts from (the law of docs/model.md with this fall's soil). Past the radius,
        where a trial stage of a step may reach (the stage ends at the radius's event), the
        force there. (The fast engine's triangular laws go on past it instead: either way only
        a step's trial stages see it.)"""
        return self.law(np.clip(depth - self.surface, 0.0, self.radius), self.fall_soil.contact)

    def _set_elastic_line(self, z_a):
        soil = self.scenario.soil
        self.elastic_line, raised = wong_unloading_line(
            self.law, self.fall_soil.contact, z_a, soil.wong_k0, soil.wong_kuA)
        if raised:
            warning = (unloading_line_message(soil.name), UnloadingLineWarning)
            if warning not in self.warnings:  # the table cannot tell it (see build_result)
                self.warnings.append(warning)

    def _rhs_free(self, force):
        m_s, m_us, g, c_s = self.m_s, self.m_us, self.g, self.c_s

        def rhs(t, y):
            suspension = self.suspension_force(y)
            f = float(force(y[1]))
            return [y[2], y[3], g - suspension / m_s, g + (suspension - f) / m_us,
                    f * y[3], c_s * (y[2] - y[3]) ** 2]

        return rhs

    def _rhs_dwell(self, t, y):
        suspension = self.suspension_force(y)
        return [y[2], 0.0, self.g - suspension / self.m_s, 0.0, 0.0,
                self.c_s * y[2] ** 2]

    # --- rest criteria ---------------------------------------------------------------------

    def _dwell_rest_margin(self, force_max):
        """Positive once the sprung mass's oscillation about equilibrium can neither pull the
        wheel out nor push it deeper: ``|L - W| <= sqrt(2 E (k_s + c_s^2/m_s))`` by
        Cauchy-Schwarz, and the oscillation energy ``E`` only decays in dwell, inside the
        dwell's band (pull-out below ``-tolerance``, sinking again above ``F_max +
        tolerance``), so that a wheel held where F_max is W to rounding comes to rest whatever
        that rounding's sign."""
        x_eq = self.m_s * self.g / self.k_s
        bound_factor = self.k_s + self.c_s**2 / self.m_s
        tolerance = self.load_tolerance

        def margin(t, y):
            energy = 0.5 * self.m_s * y[2] ** 2 + 0.5 * self.k_s * (y[0] - y[1] - x_eq) ** 2
            bound = math.sqrt(2.0 * energy * bound_factor)
            return min(self.weight + tolerance - bound,
                       force_max + tolerance - self.weight - bound)

        return margin

    def _elastic_rest_margin(self):
        """Positive once the energy about the equilibrium on Wong's elastic line is below what
        it takes to reach either end of the line (the line is a linear spring)."""
        line = self.elastic_line
        z_a, release, k_line = line.depth, line.release, line.slope
        z_eq = release + self.weight / k_line
        x_eq = self.m_s * self.g / self.k_s
        if not release < z_eq < z_a:
            return lambda t, y: -1.0
        threshold = 0.5 * k_line * min(z_a - z_eq, z_eq - release) ** 2

        def margin(t, y):
            energy = (0.5 * self.m_s * y[2] ** 2 + 0.5 * self.m_us * y[3] ** 2
                      + 0.5 * self.k_s * (y[0] - y[1] - x_eq) ** 2
                      + 0.5 * k_line * (y[1] - z_eq) ** 2)
            return threshold - energy

        return margin

    # --- stages ----------------------------------------------------------------------------

    def _integrate(self, stage, rhs, t0, y0, events, max_step=None):
        solution = solve_ivp(rhs, (t0, self.t_end), y0, method="DOP853", rtol=self.rtol,
                             atol=self.atol, max_step=max_step or self.max_step, events=events,
                             dense_output=True)
        if solution.status == -1:
            raise RuntimeError(f"integration failed at t = {solution.t[-1]:g} s: "
                               f"{solution.message}")
        self.segments.append((stage, solution.t, solution.y, self._force_of_stage(stage),
                              len(self.falls), self.impact_loss, self.surface))
        fired = None
        if solution.status == 1:
            for index, times in enumerate(solution.t_events):
                if events[index].terminal and len(times) and times[-1] == solution.t[-1]:
                    fired = index
        return solution, fired

    def _crossed_before_turn(self, solution, boundary):
        """A monotone piece that ended at a turn beyond a boundary crossed it inside its last
        step and came back before the step's end, where events are checked. `boundary(y)` is
        negative before the crossing. Locate the crossing on the dense output, cut the piece
        there and return its (t, y), else None."""
        t_turn = solution.t[-1]
        if not boundary(solution.y[:, -1]) > 0:
            return None
        t_cross = brentq(lambda s: boundary(solution.sol(s)), solution.t[-2], t_turn,
                         xtol=1e-15, rtol=4 * np.finfo(float).eps)
        y_cross = solution.sol(t_cross)
        stage, t, y, *rest = self.segments[-1]
        self.segments[-1] = (stage, np.append(t[:-1], t_cross),
                             np.column_stack([y[:, :-1], y_cross]), *rest)
        return t_cross, y_cross

    def _force_of_stage(self, stage):
        if stage == SINKAGE:
            contact, surface = self.fall_soil.contact, self.surface
            return lambda z_us, y: self.law(np.maximum(z_us - surface, 0.0), contact)
        if stage == ELASTIC:
            line = self.elastic_line
            return lambda z_us, y: line(z_us)
        if stage == DWELL:
            return lambda z_us, y: self.load(y)
        return lambda z_us, y: np.zeros_like(z_us)

    def sinkage(self, t, y, slowing=None):
        """The wheel sinking along the virgin curve, in pieces between turns of its speed (its
        acceleration's zeros; `slowing`: whether it decelerates in this piece). At a least
        speed below zero the deepest point was passed and left inside one step: a shallow dip
        through zero that no step bound resolves."""
        rhs = self._rhs_free(self.virgin_force)
        if slowing is None:
            slowing = rhs(t, y)[3] < 0
        solution, fired = self._integrate(
            SINKAGE, rhs, t, y,
            [_event(lambda t, y: y[3], -1, start=t), _event(lambda t, y: y[1] - self.surface
                                                    - self.radius, +1),
             _event(lambda t, y: rhs(t, y)[3], +1 if slowing else -1, start=t)],
        )
        t, y = solution.t[-1], solution.y[:, -1].copy()
        if fired is None:  # t_end with the wheel still sinking: the depth it reached
            self._cut_short()
            self._reach_depth(t, y)
            return None
        if fired == 2:
            crossing = self._crossed_before_turn(solution, lambda y: -y[3]) if slowing else None
            if crossing is None:
                return (lambda t, y: self.sinkage(t, y, slowing=not slowing)), t, y
            t, y, fired = crossing[0], crossing[1].copy(), 0
        depth = y[1] - self.surface
        if fired == 1 or depth >= self.radius:  # (a deepest point past it: passed in the step)
            raise beyond_radius(depth, self.radius)
        y[3] = 0.0
        self._reach_depth(t, y)
        self.deepest = max(self.deepest, y[1])
        if self.memory == "wong":
            self._set_elastic_line(y[1])
            return self.elastic, t, y
        if self.load(y) < -self.load_tolerance:
            self.falls[-1].update(dwell_start=t, dwell_end=t)
            return self.liftoff, t, y
        return self.dwell, t, y

    def _reach_depth(self, t, y):
        """The wheel at depth y[1] on the virgin curve at time t: the fall's deepest sinkage
        and its force if deeper than so far, and its contact angle checked."""
        depth, fall = y[1] - self.surface, self.falls[-1]
        if depth >= fall["sinkage_max"]:
            fall.update(sinkage_max=depth, sinkage_max_time=t,
                        force_max=float(self.virgin_force(y[1])))
        self._check_contact_angle(depth)

    def _cut_short(self):
        """The run ends at t_end with the wheel still sinking: the fall's deepest point is not
        reached (a warning)."""
        self.warnings.append((cut_short_message(len(self.falls), self.t_end), CutShortWarning))

    def _check_contact_angle(self, depth):
        """Refuse a contact past 45 degrees under a triangular law with ``wide_contact =
        'error'`` (with ``'warn'``, :func:`~softfall.results.fall_warnings` words it from the
        per-fall table)."""
        law = self.scenario.options.force_law
        angle = float(contact_half_angle(depth, self.radius))
        if (law in TRIANGULAR_LAWS and angle > TRIANGULAR_VALID_ANGLE
                and self.scenario.options.wide_contact == "error"):
            raise SoftfallInputError(
                f"fall {len(self.falls)}: contact half-angle {math.degrees(angle):.1f} deg "
                f"passes 45 deg, where the {law!r} law stops holding, and model.wide_contact "
                "= 'error'; 'bekker-arc' holds to the wheel's radius")

    def load_rate(self, y):
        """dL/dt with the wheel held: k_s v_s + c_s a_s."""
        acceleration = self.g - (self.k_s * (y[0] - y[1]) + self.c_s * y[2]) / self.m_s
        return self.k_s * y[2] + self.c_s * acceleration

    def dwell(self, t, y, rising=None):
        """The wheel held at its deepest point, in pieces between turns of the load L, so that
        L is monotone in each and neither lift-off nor sinking again can be stepped over.
        `rising` says which way L moves in this piece (from dL/dt at the start of a dwell,
        flipped at every turn)."""
        if rising is None:
            rising = self.load_rate(y) > 0
        fall = self.falls[-1]
        if np.isnan(fall["dwell_start"]):
            fall["dwell_start"] = t
        force_max = float(self.virgin_force(y[1]))
        rest = self._dwell_rest_margin(force_max)
        if rest(t, y) > 0:
            fall["dwell_end"] = t
            return self.finish("rest", t)
        # sinking again past F_max by the tolerance of pull-out below zero (level with F_max,
        # rounding could end the sinkage where it began, the wheel held under a larger load)
        sinks = force_max + self.load_tolerance
        boundaries = (lambda y: -(self.load(y) + self.load_tolerance),
                      lambda y: self.load(y) - sinks)
        solution, fired = self._integrate(
            DWELL, self._rhs_dwell, t, y,
            [_event(lambda t, y: self.load(y) + self.load_tolerance, -1),
             _event(lambda t, y: self.load(y) - sinks, +1),
             _event(rest, +1),
             _event(lambda t, y: self.load_rate(y), -1 if rising else +1, start=t)],
        )
        t, y = solution.t[-1], solution.y[:, -1].copy()
        fall["dwell_end"] = t
        if fired is None:
            return None
        if fired == 3:
            for index, boundary in enumerate(boundaries):
                crossing = self._crossed_before_turn(solution, boundary)
                if crossing is not None:
                    (t, y), fired = crossing, index
                    fall["dwell_end"] = t
                    break
            else:
                return (lambda t, y: self.dwell(t, y, rising=not rising)), t, y
        return (self.liftoff, self.sinkage, lambda t, y: self.finish("rest", t))[fired], t, y

    def elastic(self, t, y):
        """On Wong's elastic line, the wheel moving up (from its deepest point)."""
        return self._elastic(t, y, ascending=True)

    def elastic_down(self, t, y):
        """On Wong's elastic line, the wheel moving down (from a touch or its highest point)."""
        return self._elastic(t, y, ascending=False)

    def _elastic(self, t, y, ascending):
        """The line is split at every turn of the wheel, also one inside a step
        (:meth:`_hidden_turn`), so z_us is monotone in each piece and each boundary event
        starts strictly on one side of zero and can cross only once."""
        rest = self._elastic_rest_margin()
        if rest(t, y) > 0:
            return self.finish("rest", t)
        line = self.elastic_line
        if ascending:
            events = [_event(lambda t, y: y[1] - line.release, -1, start=t),
                      _event(lambda t, y: y[3], +1, start=t)]
        else:
            events = [_event(lambda t, y: y[1] - line.depth, +1, start=t),
                      _event(lambda t, y: y[3], -1, start=t)]
        # the line is a spring, often stiffer than the virgin curve: its period bounds the step
        line_period = 2.0 * math.pi / math.sqrt((line.slope + self.k_s) / self.m_us)
        solution, fired = self._integrate(ELASTIC, self._rhs_free(line.extended), t, y,
                                          [*events, _event(rest, +1)],
                                          min(self.max_step, STEP_FRACTION * line_period))
        hidden = self._hidden_turn(solution)
        if hidden is not None:
            solution, fired = hidden, 1
        t, y = solution.t[-1], solution.y[:, -1].copy()
        if fired is None:
            if not ascending:  # t_end with the wheel still going down the line
                self._cut_short()
                self._deepest_on_line(t, y)
            return None
        if fired == 2:
            return self.finish("rest", t)
        if fired == 1:
            crossing = self._crossed_before_turn(
                solution, (lambda y: line.release - y[1]) if ascending else
                (lambda y: y[1] - line.depth))
            if crossing is not None:
                (t, y), fired = crossing, 0
        if ascending:
            return (self.liftoff, self.elastic_down)[fired], t, y
        if fired == 0:
            return self.sinkage, t, y
        self._deepest_on_line(t, y)  # the deepest point of a swing on the line
        return self.elastic, t, y

    def _deepest_on_line(self, t, y):
        """The wheel at depth y[1] on Wong's line at time t: the fall's deepest sinkage and its
        force if deeper than so far."""
        fall = self.falls[-1]
        if y[1] > fall["sinkage_max"]:
            fall.update(sinkage_max=y[1], sinkage_max_time=t,
                        force_max=float(self.elastic_line(y[1])))

    def liftoff(self, t, y):
        """The wheel leaves the soil: the fall's contact ends and the soil of the next fall is
        set (Eqs. 9-14 with one more previous fall)."""
        fall = self.falls[-1]
        fall.update(liftoff_time=t, rut_depth=y[1])
        self.fall_soil = self._soil(len(self.falls) + 1)
        if self.memory == "reset":
            touch_depth = y[1]
        elif self.memory == "plastic":
            touch_depth = self.deepest
        else:
            touch_depth = self.elastic_line.release
        return self.flight(t, y, touch_depth)

    def flight(self, t, y, touch_depth):
        """Both masses fly (F = 0), in pieces between turns of the wheel, so that z_us is
        monotone in each: up to its highest point, then down to the touch or to a lowest point
        above the soil, and so on. Each piece is cut at its first turn, also one inside a step
        (:meth:`_hidden_turn`): the touch event then starts strictly below zero and can cross
        only once, and a touch passed and left inside the step that ends a piece at its turn is
        found there (:meth:`_crossed_before_turn`)."""
        free = self._rhs_free(lambda z: 0.0)
        fall, liftoff_depth = self.falls[-1], y[1]
        while True:
            ascent, fired = self._integrate(PULL_OUT, free, t, y,
                                            [_event(lambda t, y: y[3], +1, start=t)])
            hidden = self._hidden_turn(ascent)
            if hidden is None and fired is None:
                return None
            ascent = hidden or ascent
            t, y = ascent.t[-1], ascent.y[:, -1].copy()
            if np.isnan(fall["flight_apex"]) or liftoff_depth - y[1] > fall["flight_apex"]:
                fall.update(flight_apex=liftoff_depth - y[1], flight_apex_time=t)
            descent, fired = self._integrate(
                PULL_OUT, free, t, y,
                [_event(lambda t, y: y[1] - touch_depth, +1, start=t),
                 _event(lambda t, y: y[3], -1, start=t)])
            hidden = self._hidden_turn(descent)
            if hidden is not None:
                descent, fired = hidden, 1
            t, y = descent.t[-1], descent.y[:, -1].copy()
            if fired is None:
                return None
            if fired == 1:
                crossing = self._crossed_before_turn(descent, lambda y: y[1] - touch_depth)
                if crossing is None:
                    continue
                t, y = crossing
            return self.touch, t, y

    def _hidden_turn(self, piece):
        """The first turn of the wheel (a zero its speed crosses) inside a step of the flight
        or line `piece` and before its end: the piece cut there (as its t, y and dense output
        ``sol``; the recorded segment cut too), or None. Events see only a step's ends, so a
        turn and its way back inside one step (a hop of nanometres off a stiff Wong line, a
        graze of the speed on zero on the line) shows them one sign. In each step the dense
        output of DOP853 is a polynomial of degree 7, which its values at 8 Chebyshev points
        give exactly, as Chebyshev coefficients c_k. Where ``|c_0| > sum |c_k|`` (k >= 1) it
        has no root in the step (``|T_k| <= 1``); else its real roots are the candidates, each
        kept where the speed changes sign across it (a turn at the piece's start or end, which
        brackets of 1e-7 of the step about it do not fit inside the step, is none)."""
        for i, step in enumerate(piece.sol.interpolants):
            a, b = piece.t[i], piece.t[i + 1]
            coefficients = TO_CHEBYSHEV @ step(0.5 * (a + b) + 0.5 * (b - a) * CHEBYSHEV)[3]
            if abs(coefficients[0]) > np.abs(coefficients[1:]).sum():
                continue
            roots = np.polynomial.chebyshev.chebroots(coefficients)
            for x in np.sort(roots[np.abs(roots.imag) < 1e-6].real):
                low, high = (a + 0.5 * (b - a) * (x + 1.0 + side) for side in (-2e-7, 2e-7))
                if not (a < low and high < b and step(low)[3] * step(high)[3] < 0):
                    continue
                t_turn = brentq(lambda s, step=step: step(s)[3], low, high, xtol=1e-15,
                                rtol=4 * np.finfo(float).eps)
                cut = SimpleNamespace(t=np.append(piece.t[:i + 1], t_turn),
                                      y=np.column_stack([piece.y[:, :i + 1], step(t_turn)]),
                                      sol=piece.sol)
                stage, _, _, *rest = self.segments[-1]
                self.segments[-1] = (stage, cut.t, cut.y, *rest)
                return cut
        return None

    def touch(self, t, y):
        """The wheel touches the soil: a new fall starts."""
        if len(self.falls) >= self.scenario.run.max_falls:
            return self.finish("max_falls", t)
        if self.memory == "reset":
            self.surface = y[1]
        self._open_fall(t, y)
        if self.memory == "reset":
            return self.sinkage, t, y
        if self.memory == "wong":
            return self.elastic_down, t, y
        # plastic: the wheel lands on the rigid bottom of its rut, an inelastic impact.
        loss = 0.5 * self.m_us * y[3] ** 2
        self.impact_loss += loss
        self.falls[-1]["impact_loss"] = loss
        y = y.copy()
        y[3] = 0.0
        load = self.load(y)
        if load < -self.load_tolerance:
            self.falls[-1].update(dwell_start=t, dwell_end=t)
            return self.liftoff, t, y
        if load > float(self.virgin_force(y[1])):
            return self.sinkage, t, y
        return self.dwell, t, y

    def _open_fall(self, t, y):
        soil = self.fall_soil
        self.falls.append(dict(
            fall=len(self.falls) + 1, touch_time=t, wheel_speed_touch=y[3],
            body_speed_touch=y[2], sinkage_touch=y[1] - self.surface,
            sinkage_max=y[1] - self.surface, sinkage_max_time=t, force_max=np.nan,
            work_soil_start=y[4], impact_loss=0.0, dwell_start=np.nan, dwell_end=np.nan,
            liftoff_time=np.nan, flight_apex=np.nan, flight_apex_time=np.nan, rut_depth=np.nan,
            k_z=soil.contact.k_z, unit_weight=soil.unit_weight, cohesion=soil.cohesion,
            density=soil.density, k_c=soil.k_c, k_phi=soil.k_phi,
        ))

    def finish(self, reason, t):
        self.reason, self.t_stop = reason, t
        return None

    def run(self) -> SimulationResult:
        self.surface = 0.0
        self.reason, self.t_stop = "t_end", self.t_end
        self._open_fall(0.0, self.y0)
        step = (self.sinkage, 0.0, self.y0)
        while step is not None:
            stage, t, y = step
            step = stage(t, y)
        return build_result(self.scenario, self._series(), self.falls, self.reason,
                            self.warnings, "reference")

    def _series(self) -> pd.DataFrame:
        """The samples of every stage, with the sinkage counted from the stage's surface (0 while
        airborne) and the soil force of the stage (the reaction holding the wheel in dwell)."""
        pieces = []
        for stage, t, y, force, fall, impact, surface in self.segments:
            z_us = y[1]
            soil_force = np.broadcast_to(np.asarray(force(z_us, y), dtype=float), t.shape)
            sinkage = (np.zeros_like(z_us) if stage == PULL_OUT
                       else np.maximum(z_us - surface, 0.0))
            pieces.append(pd.DataFrame({
                "time [s]": t, "z_s [m]": y[0], "z_us [m]": z_us, "v_s [m/s]": y[2],
                "v_us [m/s]": y[3], "soil_force [N]": soil_force, "sinkage [m]": sinkage,
                "stage": STAGES[stage], "fall": fall, "soil_work [J]": y[4],
                "damper_work [J]": y[5], "impact": impact,
            }))
        return pd.concat(pieces, ignore_index=True)


ENGINES = ("fast", "reference")


def simulate(scenario: Scenario, engine: str = "fast") -> SimulationResult:
    """Simulate repeated falls of the scenario's quarter rover on its soil.

    Ends at ``scenario.run.t_end``, after ``max_falls`` falls, or when the rover has come to
    rest (docs/model.md); ``result.termination`` says which. `engine` is ``"fast"``
    (:mod:`softfall.fast`: compiled, closed-form flight and dwell) or ``"reference"`` (this
    module: scipy, readable, the check); both return the same result object.
    """
    if engine == "fast":
        from .fast import simulate_fast

        return simulate_fast(scenario)
    if engine != "reference":
        raise SoftfallInputError(f"engine = {engine!r}: must be one of {', '.join(ENGINES)}")
    return _ReferenceRun(scenario).run()
