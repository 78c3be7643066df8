"""Mutation check: does the test suite notice wrong physics?

Each mutation below changes one physical rule or one sign or exponent of one of the paper's
equations, as a text substitution in a copy of the project (src, tests, examples,
pyproject.toml in a temporary folder). The copy's package is imported through PYTHONPATH, with
its own numba cache, and the tests chosen for the mutation run there with ``pytest -x``. A
mutation whose pattern is not found (as often as stated) stops the check: it would test
nothing. Prints a table of caught and survived mutations, with the test that caught each.

    python tools/mutation_check.py                  # every mutation (about an hour)
    python tools/mutation_check.py --list           # the mutations and their tests
    python tools/mutation_check.py --only fast-triangle-factor eq2-bekker-b

Equations mutated (the paper's numbering): 1-8, 9-10 (11-12 are their slip-free case), 13-14
with 31, 16-17 (the arc law and its triangle closed form), 18, 19, 20 (the bottom pressure with
its diameter factor), 22-24 (21 is 24 with 23 substituted), 25-26 (27-29 restate them as a state
space), 32; Eq. (30) has no code of its own (cohesion cancels from k_z), so it is mutated only
through Eqs. 13-14 and 31. Also the model's rules: gravity scaling, dwell, rest, Wong's line and
its raising rule, plastic memory.

A mutation of the equations (``src/softfall/equations.py``, written once for both engines) or
of the fast engine (``src/softfall/engine/``) recompiles the engine, 20-50 s; the
others share one compiled, unmutated engine. Not part of CI; run it before changing the tests
that guard the physics. Exit status 1 if any mutation survived or a run went wrong.
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
COPIED = ("src", "tests", "examples", "pyproject.toml")

REFERENCE, EQUATIONS = "src/softfall/simulate.py", "src/softfall/equations.py"
ENGINE = "src/softfall/engine/"
STAGES, EVENTS = ENGINE + "stages.py", ENGINE + "events.py"
DOP853, CLOSED_FORMS = ENGINE + "dop853.py", ENGINE + "closed_forms.py"
PLATE, FIT = "src/softfall/pressure_sinkage.py", "src/softfall/fit.py"

#: Test files run for each kind of mutation, the purpose-written checks first.
THROUGH_SIMULATION = ["tests/test_physics_checks.py", "tests/test_simulate.py"]
SOIL_TESTS = ["tests/test_physics_checks.py", "tests/test_soil_change.py"]
WHEEL_TESTS = ["tests/test_physics_checks.py", "tests/test_wheel_force.py"]
PLATE_TESTS = ["tests/test_pressure_sinkage.py", "tests/test_fit.py"]


@dataclass(frozen=True)
class Mutation:
    """`name`: what is wrong; `edits`: (file, pattern, replacement, times the pattern occurs)."""

    name: str
    what: str
    edits: tuple
    tests: tuple


def _m(name, what, edits, tests):
    return Mutation(name, what, tuple(edits), tuple(dict.fromkeys(tests)))  # (each test once)


MUTATIONS = [
    # --- the list ------------------------------------------------------------------
    _m("gravity-scaling-dropped", "Reece's gravity scaling of k_phi dropped (both engines)",
       [(EQUATIONS, "k_phi *= gravity / STANDARD_GRAVITY", "k_phi *= 1.0", 1)],
       THROUGH_SIMULATION + SOIL_TESTS),
    _m("eq6-diameter-half-m", "Eq. 6/20: (2r)^m -> (2r)^(m/2) in the bottom pressure",
       [(EQUATIONS, "(k_c / width + k_phi) * (2.0 * radius) ** m",
         "(k_c / width + k_phi) * (2.0 * radius) ** (m / 2)", 1)],
       THROUGH_SIMULATION + WHEEL_TESTS),
    _m("fast-dwell-sinks-at-1.5-fmax", "dwell: sinks again only above 1.5 F_max (fast engine)",
       [(STAGES, "    sinks = force_max - pull\n", "    sinks = 1.5 * force_max - pull\n", 1)],
       THROUGH_SIMULATION),
    _m("reference-dwell-sinks-at-1.5-fmax",
       "dwell: sinks again only above 1.5 F_max (reference engine)",
       [(REFERENCE, "sinks = force_max + self.load_tolerance",
         "sinks = 1.5 * force_max + self.load_tolerance", 1)],
       THROUGH_SIMULATION),
    _m("reference-dwell-sinks-level-with-f-max",
       "dwell: sinking again level with F_max, without the load tolerance (reference engine)",
       [(REFERENCE, "sinks = force_max + self.load_tolerance", "sinks = force_max", 1)],
       ["tests/test_engine_edges.py"]),
    _m("reference-force-raises-past-the-radius",
       "reference: the force law evaluated past the radius in a trial stage (raises there)",
       [(REFERENCE, "np.clip(depth - self.surface, 0.0, self.radius)",
         "np.maximum(depth - self.surface, 0.0)", 1)],
       ["tests/test_engine_edges.py"]),
    _m("fast-rest-without-damper-term", "rest bound sqrt(2 E k_s), without c_s^2/m_s (fast)",
       [(EVENTS, "(p[2] + p[3] ** 2 / p[0])", "(p[2])", 1)], THROUGH_SIMULATION),
    _m("reference-rest-without-damper-term",
       "rest bound sqrt(2 E k_s), without c_s^2/m_s (reference engine)",
       [(REFERENCE, "self.k_s + self.c_s**2 / self.m_s", "self.k_s", 1)], THROUGH_SIMULATION),
    _m("triangle-factor-sqrt2", "Eq. 19: f = 1.4286 -> sqrt(2) (both engines)",
       [(EQUATIONS, "TRIANGLE_FACTOR = 1.4286", "TRIANGLE_FACTOR = 1.4142135623730951", 1)],
       THROUGH_SIMULATION + WHEEL_TESTS),
    # --- the equations, written once for both engines: Eqs. 2, 5-14, 17-18, 22-24, 31 ----
    _m("gravity-scaling-inverted", "gravity scaling g/g0 -> g0/g",
       [(EQUATIONS, "k_phi *= gravity / STANDARD_GRAVITY", "k_phi *= STANDARD_GRAVITY / gravity",
         1)], SOIL_TESTS + THROUGH_SIMULATION),
    _m("eq2-kc-times-b", "Eq. 2/20: k_c/b -> k_c b in the bottom pressure",
       [(EQUATIONS, "(k_c / width + k_phi)", "(k_c * width + k_phi)", 1)],
       THROUGH_SIMULATION + WHEEL_TESTS),
    _m("eq22-diameter-half-m", "Eq. 22: (2r)^m -> (2r)^(m/2) in G",
       [(EQUATIONS, "(2.0 * radius) ** m / width", "(2.0 * radius) ** (m / 2) / width", 1)],
       WHEEL_TESTS + THROUGH_SIMULATION),
    _m("eq5-contact-scale-exponent", "Eq. 5: c k'_c = b^(n-1) k_c -> b^(1-n) k_c (contact)",
       [(EQUATIONS, "scale = width ** (n - 1.0)", "scale = width ** (1.0 - n)", 1)],
       WHEEL_TESTS + THROUGH_SIMULATION),
    _m("eq22-b-exponent", "Eq. 22: / b^(n-1) -> / b^(n+1)",
       [(EQUATIONS, "/ width ** (n - 1.0)", "/ width ** (n + 1.0)", 1)],
       WHEEL_TESTS + THROUGH_SIMULATION),
    _m("eq22-sqrt-r", "Eq. 22: sqrt(r) -> r in G",
       [(EQUATIONS, "f * np.sqrt(radius) *", "f * radius *", 1)],
       WHEEL_TESTS + THROUGH_SIMULATION),
    _m("eq23-sign", "Eq. 23: c k'_c + gamma b k'_phi -> c k'_c - gamma b k'_phi",
       [(EQUATIONS, "(k_c_prime_c + width * k_phi_prime_gamma)",
         "(k_c_prime_c - width * k_phi_prime_gamma)", 1)], WHEEL_TESTS + THROUGH_SIMULATION),
    _m("eq23-b-dropped", "Eq. 23: c k'_c + gamma b k'_phi -> c k'_c + gamma k'_phi",
       [(EQUATIONS, "(k_c_prime_c + width * k_phi_prime_gamma)",
         "(k_c_prime_c + k_phi_prime_gamma)", 1)], THROUGH_SIMULATION + WHEEL_TESTS),
    _m("eq24-exponent", "Eq. 24: s^(n+1/2) -> s^(n+1)",
       [(EQUATIONS, "k_z * power(sinkage, n + 0.5)", "k_z * power(sinkage, n + 1.0)", 1)],
       THROUGH_SIMULATION + WHEEL_TESTS),
    _m("eq17-exponent", "Eq. 17: 2 b S_m s / theta_1 -> 2 b S_m s theta_1",
       [(EQUATIONS, "power(sinkage, n + 1.0) / theta_1", "power(sinkage, n + 1.0) * theta_1",
         1)], THROUGH_SIMULATION + WHEEL_TESTS),
    _m("fast-rest-inside-f-max-itself",
       "dwell: rest asks the load to stay below F_max, not the band up to F_max + 1e-9 W (fast)",
       [(EVENTS, "return min(weight + LOAD_TOLERANCE * weight - bound, level - weight - bound)",
         "return min(weight - bound, level - LOAD_TOLERANCE * weight - weight - bound)", 1)],
       ["tests/test_engine_edges.py"]),
    _m("reference-rest-inside-f-max-itself",
       "dwell: rest asks the load to stay below F_max, not the band up to F_max + 1e-9 W "
       "(reference)",
       [(REFERENCE, "force_max + tolerance - self.weight - bound)",
         "force_max - self.weight - bound)", 1)],
       ["tests/test_engine_edges.py"]),
    _m("eq18-half-angle", "Eq. 18: theta_1 = acos(1 - s/r) -> acos(1 - s/(2r))",
       [(EQUATIONS, "np.sqrt(np.maximum(0.5 * sinkage / radius, 0.0))",
         "np.sqrt(np.maximum(0.25 * sinkage / radius, 0.0))", 1)],
       THROUGH_SIMULATION + WHEEL_TESTS),
    _m("arc-pressure-exponent", "arc law: p ~ (depth)^n -> (depth)^(n+1)",
       [(EQUATIONS, "power(radius * smooth, n) * np.cos",
         "power(radius * smooth, n + 1.0) * np.cos", 1)], THROUGH_SIMULATION + WHEEL_TESTS),
    _m("eq8-kuA-over-zA", "Eq. 8 on the wheel: k_0 + k_uA z_A -> k_0 + k_uA / z_A",
       [(EQUATIONS, "(k_0 + k_ua * depth_a)", "(k_0 + k_ua / depth_a)", 1)],
       THROUGH_SIMULATION),
    _m("wong-line-eq8-sign", "Eq. 8 on the wheel: k_0 + k_uA z_A -> k_0 - k_uA z_A",
       [(EQUATIONS, "(k_0 + k_ua * depth_a)", "(k_0 - k_ua * depth_a)", 1)],
       THROUGH_SIMULATION),
    _m("wong-raise-dropped", "Wong's line: slope raising rule dropped",
       [(EQUATIONS, "floor = max(force_a / depth_a, tangent)", "floor = 0.0 * tangent", 1)],
       THROUGH_SIMULATION),
    _m("wong-raise-secant-only", "Wong's line raised to the secant only, not the tangent",
       [(EQUATIONS, "floor = max(force_a / depth_a, tangent)", "floor = force_a / depth_a", 1)],
       THROUGH_SIMULATION),
    _m("eq9-k3-sign", "Eqs. 9-12: + k_3 n_p -> - k_3 n_p",
       [(EQUATIONS, "+ k_3 * previous_passes", "- k_3 * previous_passes", 1)],
       SOIL_TESTS + THROUGH_SIMULATION),
    _m("eq9-slip-k1-exponent", "Eqs. 9-10: exp(-i_p/k_1) -> exp(-i_p k_1)",
       [(EQUATIONS, "np.exp(-slip / k_1)", "np.exp(-slip * k_1)", 1)],
       SOIL_TESTS + THROUGH_SIMULATION),
    _m("eq9-slip-sign", "Eqs. 9-10: 1 - exp(-i_p/k_1) -> 1 - exp(+i_p/k_1)",
       [(EQUATIONS, "np.exp(-slip / k_1)", "np.exp(slip / k_1)", 1)],
       SOIL_TESTS + THROUGH_SIMULATION),
    _m("eq9-slip-on-first-fall", "slip term applied to the untouched soil too",
       [(EQUATIONS, "(previous_passes > 0)", "(previous_passes >= 0)", 1)],
       SOIL_TESTS + THROUGH_SIMULATION),
    _m("eq11-cohesion-unchanged", "Eq. 12: cohesion not compacted",
       [(EQUATIONS, "density * factor, cohesion * factor", "density * factor, cohesion", 1)],
       SOIL_TESTS + THROUGH_SIMULATION),
    _m("eq13-sign", "Eq. 13: -297.7516 rho^2 -> +297.7516 rho^2",
       [(EQUATIONS, "(54.1103, -297.7516,", "(54.1103, 297.7516,", 1)],
       SOIL_TESTS + THROUGH_SIMULATION),
    _m("eq14-sign", "Eq. 14: -20.5060 rho^2 -> +20.5060 rho^2",
       [(EQUATIONS, "(6.7547, -20.5060,", "(6.7547, 20.5060,", 1)],
       SOIL_TESTS + THROUGH_SIMULATION),
    _m("eq13-density-unit", "Eqs. 13-14: density in kg/m^3 / 1000 -> / 100",
       [(EQUATIONS, "rho = density / 1000.0", "rho = density / 100.0", 1)],
       SOIL_TESTS + THROUGH_SIMULATION),
    _m("eq31-exponent", "Eq. 31: u_c = g0 10^(2(1+n)) -> g0 10^(1+n)",
       [(EQUATIONS, "10.0 ** (2.0 * (1.0 + n))", "10.0 ** (1.0 + n)", 1)],
       SOIL_TESTS + THROUGH_SIMULATION),
    _m("eq31-phi-exponent", "Eq. 31: u_phi = g0 10^(2(2+n)) -> g0 10^(2+n)",
       [(EQUATIONS, "10.0 ** (2.0 * (2.0 + n))", "10.0 ** (2.0 + n)", 1)],
       SOIL_TESTS + THROUGH_SIMULATION),
    # --- each engine's own: Eqs. 25-27, the load, the model's rules ------------------------
    _m("eq7-line-sign", "Eq. 7 on the wheel: F_A - S (z_A - z) -> F_A + S (z_A - z)",
       [(EQUATIONS, "force_a - slope * (depth_a - sinkage)",
         "force_a + slope * (depth_a - sinkage)", 1)], THROUGH_SIMULATION),
    _m("fast-eq25-suspension-sign", "Eq. 25: g - F_susp/m_s -> g + F_susp/m_s (fast)",
       [(DOP853, "a_s = p[4] - suspension * (1.0 / p[0])", "a_s = p[4] + suspension * "
         "(1.0 / p[0])", 1)], THROUGH_SIMULATION),
    _m("fast-eq26-soil-sign", "Eq. 26: (F_susp - F) -> (F_susp + F) (fast)",
       [(DOP853, "a_us = p[4] + (suspension - force) * (1.0 / p[1])",
         "a_us = p[4] + (suspension + force) * (1.0 / p[1])", 1)], THROUGH_SIMULATION),
    _m("fast-load-damper-sign", "load: + c_s (v_s - v_us) -> - c_s (v_s - v_us) (fast)",
       [(CLOSED_FORMS, "return p[1] * p[4] + p[2] * (y[0] - y[1]) + p[3] * (y[2] - y[3])",
         "return p[1] * p[4] + p[2] * (y[0] - y[1]) - p[3] * (y[2] - y[3])", 1)],
       THROUGH_SIMULATION),
    _m("fast-plastic-counts-from-the-rut",
       "plastic memory: sinkage after a landing counted from the rut, as under reset (fast)",
       [(STAGES, "    if memory == 0:\n        state[S_SURFACE] = y[1]",
         "    if memory <= 1:\n        state[S_SURFACE] = y[1]", 1)], THROUGH_SIMULATION),
    _m("fast-flight-skips-a-turn", "flight: every other turn of the wheel's acceleration "
       "skipped (fast)",
       [(STAGES, "        elif tb == turn:\n            turn += turn_spacing",
         "        elif tb == turn:\n            turn += 2.0 * turn_spacing", 1)],
       ["tests/test_engine_edges.py"]),
    _m("fast-flight-never-cut-at-the-least-speed",
       "flight: a piece never cut where its speed might dip through zero and back (fast)",
       [(STAGES, "v_b >= 0.0 and max(v_a + a_a * length, v_b - a_b * length) <= 0.0",
         "v_b >= 0.0 and max(v_a + a_a * length, v_b - a_b * length) <= 0.0 and False", 1)],
       ["tests/test_fast.py"]),
    _m("fast-flight-unbounded", "flight: no bound on the leg's event time (fast)",
       [(CLOSED_FORMS, "    if rising:\n        swing",
         "    if rising or not rising:\n        return math.inf\n    if rising:\n        swing",
         1)], ["tests/test_hardening.py"]),
    _m("fast-root-zero-end-taken-as-the-start",
       "events: a root whose function is zero exactly at the bracket's end taken from g_hi's "
       "sign (rising: every point below the zero past it) (fast)",
       [(EVENTS, "past_positive = g_hi > 0.0 if g_hi != 0.0 else not g_lo > 0.0",
         "past_positive = g_hi > 0.0", 1)],
       ["tests/test_engine_edges.py"]),
    _m("fast-dwell-sinks-level-with-f-max",
       "dwell: sinking again level with F_max, without the load tolerance (fast)",
       [(STAGES, "    sinks = force_max - pull\n", "    sinks = force_max\n", 1)],
       ["tests/test_engine_edges.py"]),
    _m("fast-line-clipped-in-the-step",
       "Wong's line clipped at zero in the right-hand side: a kink in the step across the "
       "release (fast)",
       [(ENGINE + "contact.py", "    return line_extended(line[0], line[1], line[2], z_us)\n",
         "    return line_force(line[0], line[1], line[2], z_us)\n", 1)],
       ["tests/test_physics_checks.py"]),
    _m("reference-line-clipped-in-the-step",
       "Wong's line clipped at zero in the right-hand side: a kink in the step across the "
       "release (reference)",
       [(REFERENCE, "self._rhs_free(line.extended)", "self._rhs_free(line)", 1)],
       ["tests/test_physics_checks.py"]),
    _m("fast-deepest-point-past-the-radius-unchecked",
       "sinkage: a deepest point past the radius taken as a stop, its step having come back "
       "above the radius (fast)",
       [(STAGES, "    if fired == 1 or y[1] - state[S_SURFACE] >= p[5]:\n",
         "    if fired == 1:\n", 1)],
       ["tests/test_engine_edges.py"]),
    _m("reference-flight-blind-inside-a-step",
       "flight: a turn inside one step not looked for, so a hop there is flown through "
       "(reference)",
       [(REFERENCE, "            if abs(coefficients[0]) > np.abs(coefficients[1:]).sum():\n",
         "            if True:\n", 1)],
       ["tests/test_engine_edges.py"]),
    _m("reference-line-blind-inside-a-step",
       "Wong's line: a turn inside one step not looked for, so a z_A crossed twice in it is "
       "missed (reference)",
       [(REFERENCE, "        hidden = self._hidden_turn(solution)\n        if hidden is not None:\n"
         "            solution, fired = hidden, 1\n", "", 1)],
       ["tests/test_engine_edges.py"]),
    _m("fast-line-turn-by-the-step-ends",
       "Wong's line: a step with several changes of sign of its speed's coefficients not "
       "halved, so a turn and back inside it is missed (fast)",
       [(EVENTS, "        elif changes > 1 and w > NARROWEST_PART:\n",
         "        elif False:\n", 1)],
       ["tests/test_fast.py", "tests/test_engine_edges.py"]),
    _m("fast-line-descartes-any-change",
       "Wong's line: a part with two changes of sign taken for one turn (fast)",
       [(EVENTS, "if changes == 1 or (changes == 0", "if changes >= 1 or (changes == 0", 1)],
       ["tests/test_fast.py", "tests/test_engine_edges.py"]),
    _m("fast-turns-in-rounding",
       "Wong's line: coefficients within the speed's tolerance taken for turns (fast)",
       [(EVENTS, "if abs(value) > tolerance and", "if value != 0.0 and", 1)],
       ["tests/test_fast.py", "tests/test_engine_edges.py"]),
    _m("fast-line-damper-rate-sign",
       "Wong's line: the damper's part of a derivative's form with the wrong sign (fast)",
       [(EVENTS, "return ((c * (f_us / m_us - f_s / m_s) + form[2]),",
         "return ((c * (f_s / m_s - f_us / m_us) + form[2]),", 1)],
       ["tests/test_fast.py"]),
    _m("fast-line-never-looked-into",
       "Wong's line: every step taken as clear of turns but by its ends (fast)",
       [(STAGES, "        if not line_speed_keeps_sign(",
         "        if False and not line_speed_keeps_sign(", 1)],
       ["tests/test_engine_edges.py"]),
    _m("bernstein-factor-sign",
       "the Bernstein coefficients of 1 - theta on a part of a step with a wrong end (fast)",
       [(EVENTS, "start, end = 1.0 - x, 1.0 - x - w", "start, end = 1.0 - x, 1.0 - x + w", 1)],
       ["tests/test_fast.py", "tests/test_engine_edges.py"]),
    _m("reference-flight-turn-at-the-second-root",
       "flight: a piece cut at the last turn inside a step, not the first (reference)",
       [(REFERENCE, "for x in np.sort(roots[np.abs(roots.imag) < 1e-6].real):",
         "for x in np.sort(roots[np.abs(roots.imag) < 1e-6].real)[::-1]:", 1)],
       ["tests/test_engine_edges.py"]),
    _m("fast-sinkage-step-misses-the-dip",
       "sinkage: a step taken as eventless though the wheel's speed is least inside it (fast)",
       [(STAGES, "            and not stages[0, 3] < 0.0 <= stages[STAGES, 3])", ")", 1)],
       ["tests/test_fast.py"]),
    _m("fast-sinkage-step-misses-the-radius",
       "sinkage: a step taken as eventless though the wheel went past its radius (fast)",
       [(STAGES, "y_new[3] > 0.0 and y_new[1] - (surface + radius) < 0.0", "y_new[3] > 0.0", 1)],
       ["tests/test_simulate.py"]),
    _m("fast-cut-short-depth-unrecorded",
       "t_end with the wheel still sinking: the depth reached not recorded (fast)",
       [(STAGES, "            reach_depth(p, nodes, weights, record, state, y[1] - "
         "state[S_SURFACE])\n", "", 1)],
       ["tests/test_engine_edges.py"]),
    _m("reference-cut-short-line-unrecorded",
       "t_end with the wheel still going down Wong's line: the depth reached not recorded "
       "(reference)",
       [(REFERENCE, "                self._cut_short()\n"
         "                self._deepest_on_line(t, y)\n", "                self._cut_short()\n",
         1)],
       ["tests/test_engine_edges.py"]),
    _m("arc-slope-without-the-cosine-term",
       "the arc law's slope (Wong's raised line) without the derivative of its cosine",
       [(EQUATIONS, " - theta_1 * u * np.sin(theta_1 * u))", ")", 1)], WHEEL_TESTS),
    _m("triangular-exact-slope-angle-sign",
       "Eq. 17's slope (Wong's raised line): - theta_1'/theta_1 -> + theta_1'/theta_1",
       [(EQUATIONS, "(n + 1.0) / sinkage - 1.0 / (theta_1", "(n + 1.0) / sinkage + 1.0 / (theta_1",
         1)], WHEEL_TESTS),
    _m("eq25-suspension-sign", "Eq. 25: g - F_susp/m_s -> g + F_susp/m_s (reference)",
       [(REFERENCE, "g - suspension / m_s, g + (suspension - f) / m_us",
         "g + suspension / m_s, g + (suspension - f) / m_us", 1)], THROUGH_SIMULATION),
    _m("eq26-soil-sign", "Eq. 26: (F_susp - F) -> (F_susp + F) (reference)",
       [(REFERENCE, "g + (suspension - f) / m_us", "g + (suspension + f) / m_us", 1)],
       THROUGH_SIMULATION),
    _m("reference-load-without-wheel-weight", "load without the wheel's weight m_us g",
       [(REFERENCE, "return self.m_us * self.g + self.suspension_force(y)",
         "return self.suspension_force(y)", 1)], THROUGH_SIMULATION),
    _m("reference-plastic-counts-from-the-rut",
       "plastic memory: sinkage after a landing counted from the rut, as under reset (reference)",
       [(REFERENCE, 'if self.memory == "reset":\n            self.surface = y[1]',
         'if self.memory in ("reset", "plastic"):\n            self.surface = y[1]', 1)],
       THROUGH_SIMULATION),
    _m("eq32-triangle-half", "Eq. 32: F_max z_m / 2 -> F_max z_m",
       [(EQUATIONS, "return 0.5 * force_max * (sinkage_max - sinkage_touch)",
         "return 1.0 * force_max * (sinkage_max - sinkage_touch)", 1)], THROUGH_SIMULATION),
    # --- plate models and fits ---------------------------------------------------------------
    _m("eq1-exponent", "Eq. 1: k z^n -> k z^(n+1)",
       [(PLATE, "return k * np.power(z, n)\n", "return k * np.power(z, n + 1)\n", 1)],
       PLATE_TESTS),
    _m("eq2-bekker-b", "Eq. 2: k_c/b -> k_c b",
       [(PLATE, "return (k_c / b + k_phi) * np.power(z, n)",
         "return (k_c * b + k_phi) * np.power(z, n)", 1)], PLATE_TESTS),
    _m("eq3-sign", "Eq. 3: k_1 + b k_2 -> k_1 - b k_2",
       [(PLATE, "return (k_1 + b * k_2) * np.power(z / b, n)",
         "return (k_1 - b * k_2) * np.power(z / b, n)", 1)], PLATE_TESTS),
    _m("eq4-exponent", "Eq. 4: (z/b)^n -> (z b)^n",
       [(PLATE, "gamma * b * k_phi_prime) * np.power(z / b, n)",
         "gamma * b * k_phi_prime) * np.power(z * b, n)", 1)], PLATE_TESTS),
    _m("eq5-reece-exponent", "Eq. 5: k'_c = b^(n-1) k_c / c -> b^(n+1) k_c / c",
       [(PLATE, "scale = np.power(b, n - 1.0)\n    return scale * k_c / c",
         "scale = np.power(b, n + 1.0)\n    return scale * k_c / c", 1)], PLATE_TESTS),
    _m("eq6-exponent", "Eq. 6: d^m -> d^(-m)",
       [(PLATE, "np.power(z, n) * np.power(d, m)", "np.power(z, n) * np.power(d, -m)", 1)],
       PLATE_TESTS),
    _m("eq7-sign", "Eq. 7: p_A - k_A (z_A - z) -> p_A + k_A (z_A - z)",
       [(PLATE, "np.maximum(p_a - k_a * (z_a - z), 0.0)", "np.maximum(p_a + k_a * (z_a - z), 0.0)",
         1)], PLATE_TESTS),
    _m("eq8-sign", "Eq. 8: k_0 + k_uA z_A -> k_0 - k_uA z_A",
       [(PLATE, "return k_0 + k_ua * z_a", "return k_0 - k_ua * z_a", 1)], PLATE_TESTS),
    _m("fit-circular-b-is-diameter", "circular plate: Bekker's b taken as the diameter",
       [(FIT, 'np.where(shape == "circular", found["plate_size"] / 2, found["plate_size"])',
         'np.where(shape == "circular", found["plate_size"], found["plate_size"])', 1)],
       PLATE_TESTS),
]


def apply(copy: Path, mutation: Mutation) -> list[Path]:
    """Apply the mutation's edits to the copy; fail loudly where a pattern is not found as often
    as stated. Returns the files changed."""
    changed = []
    for relative, pattern, replacement, times in mutation.edits:
        path = copy / relative
        text = path.read_text()
        found = text.count(pattern)
        if found != times:
            raise SystemExit(f"mutation {mutation.name!r}: pattern {pattern!r} occurs {found} "
                             f"times in {relative}, expected {times}: the source changed, update "
                             "the mutation (it would test nothing)")
        path.write_text(text.replace(pattern, replacement))
        changed.append(relative)
    return changed


def restore(copy: Path, files) -> None:
    for relative in set(files):
        shutil.copy2(ROOT / relative, copy / relative)  # mtime kept: the engine's cache holds


def environment(copy: Path, cache: Path) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(copy / "src")
    env["NUMBA_CACHE_DIR"] = str(cache)
    return env


def run_tests(copy: Path, tests, cache: Path, timeout: float):
    """(outcome, first failing test, seconds) of ``pytest -x`` on `tests` in the copy."""
    env = environment(copy, cache)
    where = subprocess.run([sys.executable, "-c", "import softfall; print(softfall.__file__)"],
                           cwd=copy, env=env, capture_output=True, text=True)
    if where.returncode == 0 and not where.stdout.strip().startswith(str(copy)):
        raise SystemExit(f"the copy's package is not the one imported: {where.stdout.strip()}")
    start = time.monotonic()
    try:
        done = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-rfE",
                               "-p", "no:cacheprovider", *tests], cwd=copy, env=env,
                              capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", f"(over {timeout:.0f} s)", time.monotonic() - start
    seconds = time.monotonic() - start
    failed = re.findall(r"^(?:FAILED|ERROR) (\S+)", done.stdout, flags=re.MULTILINE)
    if done.returncode == 0:
        return "survived", "", seconds
    if done.returncode == 1 and failed:
        return "caught", failed[0], seconds
    tail = "\n".join((done.stdout + done.stderr).splitlines()[-15:])
    return "error", f"pytest exit {done.returncode}: {tail}", seconds


def table(rows) -> str:
    width = max(len(name) for name, *_ in rows)
    lines = [f"{'mutation':<{width}}  {'result':<8}  {'s':>5}  caught by",
             f"{'-' * width}  {'-' * 8}  {'-' * 5}  {'-' * 9}"]
    lines += [f"{name:<{width}}  {outcome:<8}  {seconds:5.0f}  {by}"
              for name, outcome, seconds, by in rows]
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--list", action="store_true", help="list the mutations and exit")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="run only these mutations")
    parser.add_argument("--timeout", type=float, default=1200.0,
                        help="seconds allowed for one mutation's tests (default 1200)")
    parser.add_argument("--no-baseline", action="store_true",
                        help="skip checking that the chosen tests pass without mutation")
    parser.add_argument("--live-tests", action="store_true",
                        help="copy tests/ afresh before each mutation (to pick up tests being "
                        "written while the check runs)")
    args = parser.parse_args(argv)
    chosen = MUTATIONS
    if args.only:
        known = {m.name: m for m in MUTATIONS}
        unknown = [name for name in args.only if name not in known]
        if unknown:
            parser.error(f"unknown mutation(s): {', '.join(unknown)} (see --list)")
        chosen = [known[name] for name in args.only]
    if args.list:
        for mutation in chosen:
            print(f"{mutation.name}: {mutation.what}\n    tests: {' '.join(mutation.tests)}")
        return 0

    with tempfile.TemporaryDirectory(prefix="softfall-mutants-") as folder:
        copy = Path(folder) / "project"
        ignore = shutil.ignore_patterns("__pycache__", "*.egg-info")
        for name in COPIED:
            source = ROOT / name
            if source.is_dir():
                shutil.copytree(source, copy / name, ignore=ignore)
            else:
                shutil.copy2(source, copy / name)
        for mutation in chosen:  # every pattern is checked before anything runs
            restore(copy, apply(copy, mutation))
        shared_cache = Path(folder) / "numba-unmutated"
        if not args.no_baseline:
            every = sorted({test for mutation in chosen for test in mutation.tests})
            outcome, by, seconds = run_tests(copy, every, shared_cache, args.timeout)
            passed = "passed" if outcome == "survived" else outcome
            print(f"baseline (no mutation), {' '.join(every)}: {passed} in {seconds:.0f} s",
                  flush=True)
            if outcome != "survived":
                print(by)
                return 1
        rows = []
        for mutation in chosen:
            if args.live_tests:
                shutil.rmtree(copy / "tests")
                shutil.copytree(ROOT / "tests", copy / "tests", ignore=ignore)
            changed = apply(copy, mutation)
            own_cache = any(str(path).startswith(ENGINE) or str(path) == EQUATIONS
                            for path in changed)
            cache = Path(folder) / f"numba-{mutation.name}" if own_cache else shared_cache
            try:
                outcome, by, seconds = run_tests(copy, mutation.tests, cache, args.timeout)
            finally:
                restore(copy, changed)
                if own_cache:
                    shutil.rmtree(cache, ignore_errors=True)
            rows.append((mutation.name, outcome, seconds, by))
            print(f"{mutation.name}: {outcome} ({seconds:.0f} s) {by}", flush=True)
        print()
        print(table(rows))
        survived = [name for name, outcome, *_ in rows if outcome != "caught"]
        print(f"\n{len(rows) - len(survived)} of {len(rows)} caught"
              + (f"; not caught: {', '.join(survived)}" if survived else ""))
        return 1 if survived else 0


if __name__ == "__main__":
    sys.exit(main())
