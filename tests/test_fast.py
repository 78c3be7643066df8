"""The fast engine against the reference engine, the batch API and the sweep command."""

import warnings
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from click.testing import CliRunner
from scipy.integrate import solve_ivp

from softfall import Options, Rover, Run, Scenario, Soil, Wheel, load_scenario, simulate
from softfall.batch import simulate_many
from softfall.cli import main
from softfall.errors import SoftfallInputError

from helpers import EXAMPLES, free_flight

COMPARED = ("sinkage_max [m]", "force_max [N]", "work_soil [J]")


def random_scenarios(count, seed):
    """Wide random draws: masses, spring, damper, drop 0.01-2 m, n 0.2-1.4, every gravity, law,
    memory and soil change."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        n = rng.uniform(0.2, 1.4)
        m_s, k_s = rng.uniform(5, 200), rng.uniform(5e3, 1e5)
        yield Scenario(
            rover=Rover(m_s, rng.uniform(1, 30), k_s,
                        2 * rng.uniform(0, 0.5) * (k_s * m_s) ** 0.5),
            wheel=Wheel(rng.uniform(0.1, 0.4), rng.uniform(0.05, 0.3)),
            soil=Soil(name="random", n=n, k_c=1e3, k_phi=rng.uniform(1e6, 2e7) * 0.05 ** (1 - n),
                      cohesion=500.0, density=1600.0, multipass_k1=0.1178, multipass_k2=0.1672,
                      multipass_k3=0.0348, wong_k0=1e6, wong_kuA=1e9),
            drop_height=rng.uniform(0.01, 2.0), gravity=float(rng.choice([9.81, 3.71, 1.62])),
            options=Options(force_law=str(rng.choice(["triangular", "triangular-exact",
                                                      "bekker-arc"])),
                            memory=str(rng.choice(["reset", "plastic", "wong"])),
                            soil_change=str(rng.choice(["none", "reece"]))),
            run=Run(t_end=2.0, max_falls=8, rtol=1e-9))


def disagreement(reference, fast):
    """Largest disagreement of the per-fall quantities: relative to each value (floored at 1e-3
    of the run's largest), works relative to the run's largest kinetic energy."""
    worst = 0.0
    for column in COMPARED:
        a, b = reference.falls[column].to_numpy(), fast.falls[column].to_numpy()
        assert np.array_equal(np.isnan(a), np.isnan(b)), column
        if np.all(np.isnan(a)):
            continue
        if column == "work_soil [J]":
            scale = reference.energy["kinetic [J]"].max()
        else:
            scale = 1e-3 * np.nanmax(np.abs(a))
        worst = max(worst, float(np.nanmax(np.abs(a - b) / np.maximum(np.abs(a), scale))))
    return worst


def test_engines_agree_on_200_random_scenarios():
    # 1e-6 at rtol 1e-9, as the issue asks. Measured here: all 199 within 1.6e-8 (median
    # 3.6e-10), the largest two chains of Wong's elastic bounces, where the fast engine is within
    # 4e-9 of a run at rtol 1e-13 and the reference 7e-9 and 1.7e-8. Such chains amplify
    # rounding, which differs between CPUs (numpy picks its SIMD kernels at run time); 1e-6
    # leaves them a factor of 60. (With Wong's line clipped at zero in the right-hand side,
    # three chains came to 2.8e-7-9.4e-7, the reference off.)
    compared = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for scenario in random_scenarios(200, seed=7):
            try:
                reference = simulate(scenario, engine="reference")
            except SoftfallInputError:
                with pytest.raises(SoftfallInputError):
                    simulate(scenario, engine="fast")
                continue
            fast = simulate(scenario, engine="fast")
            assert len(fast.falls) == len(reference.falls), scenario
            assert fast.termination == reference.termination, scenario
            assert fast.energy_residual < 1e-8
            assert disagreement(reference, fast) < 1e-6, scenario
            compared += 1
    assert compared >= 150


def unbounded_dwell(scenario, entry, force_max, duration):
    """A tuned solve_ivp through one dwell, without a step bound: DOP853 at rtol 1e-8 with
    terminal events on the load (pull-out below -1e-9 W, sinking again above F_max). The wheel is
    held, so only the sprung mass moves (Eq. 25). Returns the solution and its first event as
    (time, 0 pull-out / 1 sinks again), or None."""
    rover, g = scenario.rover, scenario.gravity
    m_s, m_us = rover.sprung_mass, rover.unsprung_mass
    k_s, c_s = rover.suspension_stiffness, rover.suspension_damping
    z_us = entry["z_us [m]"]

    def load(t, y):
        return m_us * g + k_s * (y[0] - z_us) + c_s * y[1]

    def pull_out(t, y):
        return load(t, y) + 1e-9 * (m_s + m_us) * g

    def sinks_again(t, y):
        return load(t, y) - force_max

    pull_out.terminal, pull_out.direction = True, -1
    sinks_again.terminal, sinks_again.direction = True, 1
    solution = solve_ivp(lambda t, y: [y[1], g - (k_s * (y[0] - z_us) + c_s * y[1]) / m_s],
                         (0.0, 1.5 * duration + 0.05), [entry["z_s [m]"], entry["v_s [m/s]"]],
                         method="DOP853", rtol=1e-8, atol=1e-12, events=[pull_out, sinks_again],
                         dense_output=True)
    events = [(times[0], kind) for kind, times in enumerate(solution.t_events) if len(times)]
    return solution, load, (min(events) if events else None)


def dwells_ending_in_pull_out(result):
    """(state entering the dwell, its duration) for each dwell of a run that ends in a lift-off."""
    series = result.timeseries
    stage = series["stage"].to_numpy()
    for end in np.flatnonzero((stage[:-1] == "dwell") & (stage[1:] == "pull-out")):
        start = end
        while stage[start - 1] == "dwell":
            start -= 1
        entry = series.iloc[start - 1]
        yield entry, series["time [s]"].iloc[end] - entry["time [s]"]


def test_fast_engine_finds_short_lift_offs_an_unbounded_solve_ivp_steps_over():
    # Measured on this draw: 654 lift-offs from dwell in 391 runs; the unbounded solver steps
    # over 2 of them (hops of 0.9 and 3 micrometres, so 1 fall fewer in 2 runs).
    missed = lift_offs = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for scenario in random_scenarios(400, seed=3):
            scenario = replace(scenario, options=replace(scenario.options, memory="reset"))
            try:
                fast = simulate(scenario, engine="fast")
            except SoftfallInputError:
                continue
            for entry, duration in dwells_ending_in_pull_out(fast):
                lift_offs += 1
                solution, load, first = unbounded_dwell(scenario, entry, entry["soil_force [N]"],
                                                        duration)
                if first is not None and first[1] == 0:
                    assert first[0] == pytest.approx(duration, rel=1e-6, abs=1e-9)
                    continue
                missed += 1
                # the dip is real: the unbounded solver's own solution goes through it
                times = np.linspace(0.0, duration * (1 + 1e-6), 20_001)
                assert load(times, solution.sol(times)).min() < 0.0
                # and the reference engine (steps bounded, pieces cut at the load's turns)
                # finds the same falls as the fast engine
                assert len(simulate(scenario, engine="reference").falls) == len(fast.falls)
    assert lift_offs > 500
    assert missed >= 1


@pytest.mark.parametrize(("drop_height", "damping"), [
    (0.029696969696969697, 20.202020202020204), (0.13636363636363635, 4.040404040404041)])
def test_hop_from_a_load_just_past_the_lift_off_threshold(paper, drop_height, damping):
    # Points of the example sweep's grid where the wheel lifts off the moment it stops sinking,
    # the load barely past -1e-9 W, and hops by micrometres. The fast engine once took the
    # hop's start for its apex (the closed form's v_us is rounding there) and, a rounding below
    # the rut, never touched again: 4 and 6 falls ending at t_end instead of 8.
    scenario = replace(paper, drop_height=drop_height,
                       rover=replace(paper.rover, suspension_damping=damping))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reference = simulate(scenario, engine="reference")
        fast = simulate(scenario, engine="fast")
        batch = simulate_many(paper, {"drop_height": [drop_height],
                                      "suspension_damping": [damping]})
    assert len(fast.falls) == len(reference.falls) == int(batch["falls"][0]) == 8
    assert fast.termination == reference.termination == "max_falls"
    assert disagreement(reference, fast) < 1e-6


@pytest.mark.parametrize(("drop_height", "damping"), [
    (0.05878787878787879, 76.76767676767678), (0.276969696969697, 8.080808080808081)])
def test_a_shallow_dip_of_the_wheel_speed_through_zero_is_found(paper, drop_height, damping):
    # Points of the example sweep's grid where, while sinking, the wheel's speed dips just below
    # zero and back within one step (a fraction of a millisecond held, then sinking again): no
    # step bound resolves such a dip, so both engines check the speed at its least value. Before,
    # the reference engine at rtol 1e-12 (first point) and the fast one at 1e-10 (second) stepped
    # over it: 5e-5 and 6e-4 off in max sinkage. Now every engine and tolerance agrees.
    scenario = replace(paper, drop_height=drop_height,
                       rover=replace(paper.rover, suspension_damping=damping))
    runs = [("reference", 1e-12), ("reference", 1e-10), ("fast", 1e-9), ("fast", 1e-10),
            ("fast", 1e-11)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        results = [simulate(replace(scenario, run=replace(scenario.run, rtol=rtol)),
                            engine=engine) for engine, rtol in runs]
    tight = results[0]
    assert (tight.timeseries.groupby("fall")["stage"].apply(
        lambda stages: ((stages.shift() == "dwell") & (stages == "sinkage")).sum()) > 0).any()
    for result in results[1:]:
        assert len(result.falls) == len(tight.falls)
        assert disagreement(tight, result) < 1e-6


@pytest.mark.parametrize("phase", [5.0, 25.0, 100.0, 1000.0])
def test_overdamped_oscillator_over_long_pieces(phase):
    # Dwell and flight pieces can now span many time constants; the closed form must neither
    # overflow (cosh(1000) does) nor lose accuracy. Second method: the sum of the two decaying
    # exponentials e^((-alpha +- beta) t), fitted to (x0, w0). Both are rounding-exact, so
    # 1e-12 relative (a thousand roundings) is a loose bound.
    from softfall.engine.closed_forms import oscillator

    alpha, omega_squared, x0, w0 = 50.0, 900.0, 0.01, -0.3
    beta = np.sqrt(alpha**2 - omega_squared)
    t = phase / beta
    fast_r, slow_r = -alpha + beta, -alpha - beta
    a, b = (w0 - slow_r * x0) / (fast_r - slow_r), (fast_r * x0 - w0) / (fast_r - slow_r)
    x = a * np.exp(fast_r * t) + b * np.exp(slow_r * t)
    v = a * fast_r * np.exp(fast_r * t) + b * slow_r * np.exp(slow_r * t)
    got = oscillator(t, x0, w0, alpha, omega_squared)
    assert np.all(np.isfinite(got))
    assert got[0] == pytest.approx(x, rel=1e-12, abs=1e-300)
    assert got[1] == pytest.approx(v, rel=1e-12, abs=1e-300)


@pytest.mark.parametrize("damping_ratio", [0.04, 0.7, 0.999, 1.0, 1.5, 4.0])
@pytest.mark.parametrize(("stretch", "speed"), [(0.002, 0.3), (-0.004, 0.05), (0.0, -0.2)])
def test_turns_of_the_load_in_dwell(paper, damping_ratio, stretch, speed):
    # The dwell is cut at the load's turns, computed in closed form. Second method: the sprung
    # mass's equation (Eq. 25, wheel held) integrated by solve_ivp at rtol 1e-12, the turns as
    # its events on the load's rate k_s v_s + c_s a_s; times agree to 1e-8 of 1/omega (the
    # integration's error, far above the closed form's rounding).
    from softfall.engine.closed_forms import load_turns
    from softfall.fast import P, parameters_of

    row = parameters_of(paper)
    m_s, k_s, g = row[P["sprung_mass"]], row[P["suspension_stiffness"]], row[P["gravity"]]
    c_s = row[P["suspension_damping"]] = 2.0 * damping_ratio * np.sqrt(k_s * m_s)
    x_eq = m_s * g / k_s
    y = np.array([x_eq + stretch, 0.0, speed, 0.0, 0.0, 0.0])
    first, spacing = load_turns(y, row)
    omega = np.sqrt(k_s / m_s)
    horizon = 20.0 / omega

    def rates(t, state):
        return [state[1], g - (k_s * state[0] + c_s * state[1]) / m_s]

    def load_rate(t, state):
        return k_s * state[1] + c_s * rates(t, state)[1]

    solution = solve_ivp(rates, (0.0, horizon), [y[0], y[2]], method="DOP853", rtol=1e-12,
                         atol=1e-15, events=load_rate)
    expected = solution.t_events[0]
    expected = expected[expected > 1e-9 / omega]  # a turn at the start is not one ahead
    turns, turn = [], first
    while turn < horizon:  # as the engine steps from turn to turn
        turns.append(turn)
        turn += spacing
    assert len(turns) == len(expected)
    np.testing.assert_allclose(turns, expected, rtol=0, atol=1e-8 / omega)


@pytest.mark.parametrize("damping_ratio", [0.0, 0.04, 0.7, 0.999, 1.0, 1.5, 4.0])
@pytest.mark.parametrize(("stretch", "relative_speed"), [(0.003, 0.4), (-0.01, -0.1),
                                                         (0.0, 0.25)])
def test_turns_of_the_wheel_acceleration_in_flight(paper, damping_ratio, stretch,
                                                   relative_speed):
    # A flight is cut at the zeros of the wheel's jerk, in closed form. Second method: both
    # masses' equations (Eqs. 25-26, F = 0) integrated by solve_ivp at rtol 1e-12, the turns as
    # its events on the wheel's jerk (k_s x' + c_s x'') / m_us; times agree to 1e-8 of 1/omega
    # (the integration's error, far above the closed form's rounding) over 20/omega, or until
    # the oscillation has decayed a thousandfold (then the integration's absolute error in the
    # jerk moves its zeros by more).
    from softfall.engine.closed_forms import flight_turns
    from softfall.fast import P, parameters_of

    row = parameters_of(paper)
    m_s, m_us = row[P["sprung_mass"]], row[P["unsprung_mass"]]
    k_s, g = row[P["suspension_stiffness"]], row[P["gravity"]]
    reduced = m_s * m_us / (m_s + m_us)
    c_s = row[P["suspension_damping"]] = 2.0 * damping_ratio * np.sqrt(k_s * reduced)
    y = np.array([stretch, 0.0, -1.0 + relative_speed, -1.0, 0.0, 0.0])
    first, spacing = flight_turns(y, row)
    omega = np.sqrt(k_s / reduced)
    horizon = min(20.0, np.log(1e3) / max(damping_ratio, 1e-9)) / omega

    constants = (m_s, m_us, k_s, c_s, g)

    def jerk(t, state, *constants):
        _, _, a_s, a_us = free_flight(t, state, *constants)
        return (k_s * (state[2] - state[3]) + c_s * (a_s - a_us)) / m_us

    solution = solve_ivp(free_flight, (0.0, horizon), y[:4], method="DOP853", rtol=1e-12,
                         atol=1e-15, events=jerk, args=constants)
    expected = solution.t_events[0]
    expected = expected[expected > 1e-9 / omega]  # a turn at the start is not one ahead
    turns, turn = [], first
    while turn < horizon:  # as the engine cuts a flight, from turn to turn
        turns.append(turn)
        turn += spacing
    assert len(turns) == len(expected)
    np.testing.assert_allclose(turns, expected, rtol=0, atol=1e-8 / omega)


def test_a_flight_piece_left_whole_holds_one_zero_of_the_speed_at_most():
    # A flight piece in which the wheel's acceleration is monotone is cut at the acceleration's
    # zero only where the speed might cross zero twice (may_cross_twice). Second method: 20,000
    # random pieces, each a monotone acceleration from a_a to a_b (a power law of time), the
    # speed integrated in closed form and sampled at 2,001 points; wherever the rule leaves a
    # piece whole, its speed changes sign at most once.
    from softfall.engine.stages import may_cross_twice

    rng = np.random.default_rng(11)
    count = 20_000
    a_a, a_b = rng.uniform(-30.0, 30.0, (2, count))
    shape, length = rng.uniform(0.2, 5.0, count), 10 ** rng.uniform(-4, -1, count)
    v_a = rng.uniform(-20.0, 20.0, count) * length  # (speeds the acceleration can turn)
    u = np.linspace(0.0, 1.0, 2_001)[None, :]
    speed = v_a[:, None] + length[:, None] * (
        a_a[:, None] * u + (a_b - a_a)[:, None] * u ** (shape[:, None] + 1.0)
        / (shape[:, None] + 1.0))
    changes = np.count_nonzero(np.diff(np.sign(speed), axis=1), axis=1)
    whole = np.array([not may_cross_twice(v_a[i], speed[i, -1], a_a[i], a_b[i], length[i])
                      for i in range(count)])
    assert np.count_nonzero(changes >= 2) > 200  # the pieces the rule must cut occur
    assert np.all(changes[whole] <= 1)
    assert np.count_nonzero(whole) > 0.5 * count  # and most are left whole


def test_slope_of_the_dense_output():
    # Newton's method on the dense output uses its derivative in theta; second method: central
    # differences of the output itself (a degree-7 polynomial in theta: with a step of 1e-5 the
    # difference's error is ~1e-10 of the coefficients, rounding ~1e-11; tolerance 1e-8).
    from softfall.engine.dop853 import dense, dense_slope

    rcont = np.random.default_rng(3).normal(size=(7, 6))
    step = 1e-5
    for theta in (0.0, 0.2, 0.5, 0.93, 1.0):
        for i in range(6):
            ahead, behind = np.empty(6), np.empty(6)
            dense(theta + step, np.zeros(6), rcont, ahead)
            dense(theta - step, np.zeros(6), rcont, behind)
            difference = (ahead[i] - behind[i]) / (2 * step)
            assert dense_slope(theta, rcont, i) == pytest.approx(difference, rel=1e-8, abs=1e-8)



def _dense_rows_of(speed):
    """A step's dense output rows (y0, rcont) whose component 3 is the polynomial `speed`
    (numpy's, in theta, degree <= 7): the nested form of scipy's DOP853 output,
    ``y0 + theta (r0 + (1 - theta) (r1 + theta (r2 + ...))))``, solved for at 8 points."""
    theta = np.linspace(0.0, 1.0, 8)
    basis = np.column_stack([theta ** ((k + 2) // 2) * (1.0 - theta) ** ((k + 1) // 2)
                             for k in range(7)])
    y0, rcont = np.zeros(6), np.zeros((7, 6))
    y0[3] = np.polyval(speed, 0.0)
    rcont[:, 3] = np.linalg.solve(basis[1:], np.polyval(speed, theta[1:]) - y0[3])
    return y0, rcont


def test_bernstein_coefficients_of_the_dense_output():
    # dense_bernstein forms the Bernstein coefficients of the dense output on [x, x + w] from
    # its nested product; second method: the output sampled at 8 points of the part, its
    # power-basis coefficients there by numpy (polyfit, exact for degree 7 up to rounding) and
    # the textbook conversion b_j = sum_i C(j, i) / C(7, i) a_i. Tolerance 1e-9 of the largest
    # coefficient, for the fit's conditioning on 8 points (measured: 2.0e-14).
    from math import comb

    from softfall.engine.dop853 import dense
    from softfall.engine.events import dense_bernstein

    rng = np.random.default_rng(5)
    for x, w in ((0.0, 1.0), (0.25, 0.25), (0.5, 0.125), (0.875, 0.125)):
        y0, rcont = rng.normal(size=6), rng.normal(size=(7, 6))
        u = np.linspace(0.0, 1.0, 8)
        values = []
        for point in x + w * u:
            out = np.empty(6)
            dense(point, y0, rcont, out)
            values.append(out[3])
        power = np.polyfit(u, values, 7)[::-1]  # a_0 .. a_7
        expected = [sum(comb(j, i) / comb(7, i) * power[i] for i in range(j + 1))
                    for j in range(8)]
        scan = np.zeros((8, 6))
        dense_bernstein(x, w, y0, rcont, 3, scan)
        np.testing.assert_allclose(scan[:, 0], expected, rtol=0,
                                   atol=1e-9 * np.max(np.abs(expected)))


@pytest.mark.parametrize("first, second", [(0.4, 0.41), (0.05, 0.0500001), (0.6, 0.99)])
def test_first_turn_finds_the_first_of_two_turns_inside_one_step(first, second):
    # A speed that turns twice inside a step has one sign at both its ends, so the ends alone
    # see no turn. first_turn must bracket the first zero (numpy's roots of the polynomial it
    # was made from are the check), with the other zero outside the bracket. The other roots
    # of the degree-7 polynomial lie outside [0, 1].
    from softfall.engine.events import first_turn

    speed = np.poly([first, second, -0.5, 1.7, 2.5, -3.0, 4.0])
    speed *= np.sign(np.polyval(speed, 0.0))  # (+ at 0, and so at 1)
    y0, rcont = _dense_rows_of(speed)
    end = np.polyval(speed, 1.0)
    assert np.polyval(speed, 0.0) > 0 and end > 0
    lo, hi, g_lo, g_hi = first_turn(y0[3], y0, np.array([0, 0, 0, end, 0, 0.0]), rcont,
                                    np.zeros((8, 6)), 1e-300)
    assert lo < first <= hi <= second
    assert g_lo > 0.0 >= g_hi


def test_first_turn_is_the_steps_ends_where_it_turns_once_and_none_where_it_never_does():
    from softfall.engine.events import first_turn

    once = np.poly([0.3, -0.5, 1.7, 2.5, -3.0, 4.0, 5.0])  # one zero in [0, 1]
    never = np.poly([-0.3, -0.5, 1.7, 2.5, -3.0, 4.0, 5.0])  # none
    for speed, expected in ((once, 1.0), (never, 2.0)):
        speed = speed * np.sign(np.polyval(speed, 0.0))
        y0, rcont = _dense_rows_of(speed)
        y_new = np.array([0, 0, 0, np.polyval(speed, 1.0), 0, 0.0])
        lo, hi, *_ = first_turn(y0[3], y0, y_new, rcont, np.zeros((8, 6)), 1e-300)
        assert hi == expected and lo == (0.0 if expected == 1.0 else 2.0)
    # a pair of turns by less than the speed's tolerance (a wheel at rest to rounding) is
    # not looked for: only the step's ends are
    pair = -1e-13 * np.poly([0.4, 0.41, -0.5, 1.7, 2.5, -3.0, 4.0])
    y0, rcont = _dense_rows_of(pair)
    y_new = np.array([0, 0, 0, np.polyval(pair, 1.0), 0, 0.0])
    assert first_turn(y0[3], y0, y_new, rcont, np.zeros((8, 6)), 1e-11)[1] == 2.0
    assert first_turn(y0[3], y0, y_new, rcont, np.zeros((8, 6)), 1e-20)[1] < 1.0

def test_fast_engine_returns_the_same_result_object(paper):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fast, reference = simulate(paper, engine="fast"), simulate(paper, engine="reference")
    assert list(fast.falls.columns) == list(reference.falls.columns)
    assert list(fast.timeseries.columns) == list(reference.timeseries.columns)
    assert fast.termination == reference.termination == "rest"
    assert fast.energy_residual < 1e-8
    assert fast.to_xarray()["sinkage_max"].attrs["units"] == "m"
    with pytest.raises(SoftfallInputError, match="engine"):
        simulate(paper, engine="warp")


def test_batch_equals_one_case_at_a_time(paper):
    cases = pd.DataFrame({"drop_height": [0.05, 0.15, 0.4], "gravity": [9.81, 3.71, 1.62],
                          "force_law": ["triangular", "bekker-arc", "triangular-exact"]})
    dataset = simulate_many(paper, cases)
    assert dataset.sizes["case"] == 3
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for index, row in cases.iterrows():
            one = replace(paper, drop_height=row["drop_height"], gravity=row["gravity"],
                          options=replace(paper.options, force_law=row["force_law"]))
            single = simulate(one, engine="fast")
            falls = int(dataset["falls"][index])
            assert falls == len(single.falls)
            for name, column in (("sinkage_max", "sinkage_max [m]"),
                                 ("work_soil", "work_soil [J]")):
                assert np.allclose(dataset[name][index, :falls], single.falls[column],
                                   rtol=1e-12, atol=0)


def test_batch_rejects_bad_cases_clearly(paper):
    with pytest.raises(SoftfallInputError, match=r"cases.sprung_mass\[1\] = -1.0"):
        simulate_many(paper, {"sprung_mass": [10.0, -1.0]})
    with pytest.raises(SoftfallInputError, match="unknown"):
        simulate_many(paper, {"mass": [10.0]})
    with pytest.raises(SoftfallInputError, match="must be one of"):
        simulate_many(paper, {"memory": ["elastic"]})


def test_sweep_command_writes_netcdf_and_heatmap(tmp_path):
    spec = tmp_path / "sweep.toml"
    spec.write_text(f'scenario = "{EXAMPLES / "paper.toml"}"\nsamples = 3\nseed = 1\n'
                    "[axes]\ndrop_height = { start = 0.05, stop = 0.3, num = 4 }\n"
                    'gravity = { values = [1.62, 9.81] }\n'
                    'k_phi = { distribution = "uniform", low = 1e6, high = 2e6 }\n'
                    '[plot]\nx = "drop_height"\ny = "gravity"\n')
    result = CliRunner().invoke(main, ["sweep", str(spec), "--out", str(tmp_path / "out")])
    assert result.exit_code == 0, result.output
    dataset = xr.load_dataset(tmp_path / "out" / "sweep.nc")
    assert (dataset.sizes["drop_height"], dataset.sizes["gravity"], dataset.sizes["sample"]) == (
        4, 2, 3) and "sinkage_max" in dataset
    assert dataset["input_k_phi"].min() >= 1e6 and dataset["input_k_phi"].max() <= 2e6
    assert (tmp_path / "out" / "heatmap.png").read_bytes()[:4] == b"\x89PNG"
    again = CliRunner().invoke(main, ["sweep", str(spec), "--out", str(tmp_path / "out")])
    assert again.exit_code == 2 and "--force" in again.output


def test_sweep_spec_errors_are_clean(tmp_path):
    spec = tmp_path / "bad.toml"
    spec.write_text(f'scenario = "{EXAMPLES / "paper.toml"}"\n'
                    "[axes]\nheight = { values = [1] }\n")
    result = CliRunner().invoke(main, ["sweep", str(spec), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2 and "unknown axis" in result.output


def test_example_sweep_has_10000_cases():
    from softfall.sweep import load_sweep

    base, cases, plot = load_sweep(EXAMPLES / "sweep.toml")
    assert len(cases) == 10_000 and plot == ("drop_height", "suspension_damping")
    assert base.name == load_scenario(EXAMPLES / "paper.toml").name


def test_dop853_tables_are_scipys():
    # The engine carries DOP853's tables as data (scipy's module of them is private and may
    # move); they must be scipy's, bit for bit, for both engines to integrate by one method.
    dop853_coefficients = pytest.importorskip("scipy.integrate._ivp.dop853_coefficients")
    from softfall.engine import dop853_tables

    assert dop853_tables.STAGES == dop853_coefficients.N_STAGES
    assert dop853_tables.EXTENDED == dop853_coefficients.N_STAGES_EXTENDED
    for name in ("A", "B", "E3", "E5", "D"):
        np.testing.assert_array_equal(getattr(dop853_tables, name),
                                      getattr(dop853_coefficients, name), err_msg=name)
    # a step leaves out the zero weights: every weight it uses or leaves out is where it says
    a, first = dop853_coefficients.A, dop853_tables.FIRST
    for s in range(1, dop853_tables.STAGES + 1):
        used = ({0} if s > 1 else set()) | set(range(first[s], s - 1)) | {s - 1}
        assert set(np.flatnonzero(a[s, :s])) == used, s
    for name in ("B", "E3", "E5"):
        assert set(np.flatnonzero(getattr(dop853_coefficients, name))) == set(
            dop853_tables.WEIGHTED), name


def test_batch_results_are_bitwise_the_same_whatever_the_threads_and_chunks(paper):
    # Each case runs alone on its own arrays: the numbers may not depend on how the batch is cut
    # or shared out. 240 cases over the options, run on 1 thread in one chunk, on 2 threads in
    # chunks of 7 and on 2 threads one case at a time: equal to the bit (NaN where NaN).
    rng = np.random.default_rng(5)
    count = 240
    cases = pd.DataFrame({
        "drop_height": rng.uniform(0.01, 0.4, count),
        "suspension_damping": rng.uniform(0.0, 600.0, count),
        "force_law": rng.choice(["triangular", "triangular-exact", "bekker-arc"], count),
        "memory": rng.choice(["reset", "plastic", "wong"], count),
        "wong_k0": 10 ** rng.uniform(6, 9, count), "wong_kuA": 10 ** rng.uniform(6, 8, count),
    })
    runs = [simulate_many(paper, cases, workers=workers, chunk_size=chunk)
            for workers, chunk in ((1, count), (2, 7), (2, 1))]
    for other in runs[1:]:
        for name, variable in runs[0].data_vars.items():
            np.testing.assert_array_equal(variable.to_numpy(), other[name].to_numpy(),
                                          err_msg=name)


def test_importing_the_engine_compiles_and_loads_nothing():
    # The disk cache is checked against the engine's sources when it is imported (and flushed if
    # they changed): nothing compiled may be loaded before, as a function compiled at import (a
    # signature in its decorator) would be, from a stale cache too.
    code = ("import numba, softfall.engine as e, softfall.equations as q\n"
            "modules = [getattr(e, m) for m in dir(e) if not m.startswith('_')] + [q]\n"
            "found = [f for m in modules if hasattr(m, '__dict__') for f in vars(m).values()\n"
            "         if isinstance(f, numba.core.dispatcher.Dispatcher)]\n"
            "found += [f for f in vars(q.compiled).values()]\n"
            "print(len(found), sum(len(f.overloads) for f in found))")
    import subprocess
    import sys

    output = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True).stdout.split()
    assert int(output[0]) > 40 and output[1] == "0"


def test_the_line_speed_bound_never_clears_a_step_in_which_the_speed_turns():
    # line_speed_keeps_sign lets a step on Wong's line skip the search for a turn. Second
    # method: the line's closed form (the two masses on it are a linear system: its modes), from
    # 4,000 random states of random rovers and lines, over steps of up to a tenth of the line's
    # period, sampled at 401 points. Wherever the bound clears a step, its speed keeps its sign
    # throughout; and it clears most steps (it is not vacuous).
    from softfall.engine.events import line_forms, line_speed_keeps_sign
    from softfall.fast import PARAMETERS

    rng = np.random.default_rng(17)
    cleared = turned = 0
    for _ in range(4_000):
        m_s, m_us = 10 ** rng.uniform(1, 3), 10 ** rng.uniform(0, 1.5)
        k_s, slope = 10 ** rng.uniform(3, 5), 10 ** rng.uniform(5, 8)
        c = rng.choice([0.0, 10 ** rng.uniform(1, 4)])
        g, z_eq = 9.81, 0.05
        p = np.zeros(len(PARAMETERS))
        p[:5] = m_s, m_us, k_s, c, g
        x_eq = m_s * g / k_s
        system = np.array([[0, 0, 1, 0], [0, 0, 0, 1],
                           [-k_s / m_s, k_s / m_s, -c / m_s, c / m_s],
                           [k_s / m_us, -(k_s + slope) / m_us, c / m_us, -c / m_us]])
        # deviations of (z_s - x_eq, z_us - z_eq, v_s, v_us) from equilibrium: the wheel's
        # swing small or large beside the sprung mass's
        deviation = rng.normal(size=4) * [1e-2, 10 ** rng.uniform(-6, -2), 0.5,
                                          10 ** rng.uniform(-3, 0)]
        h = rng.uniform(0.01, 0.1) * 2 * np.pi / np.sqrt((slope + k_s) / m_us)
        modes, shapes = np.linalg.eig(system)  # (x(t) = shapes e^(modes t) shapes^-1 x(0))
        weights = np.linalg.solve(shapes, deviation)
        times = np.linspace(0.0, h, 401)
        path = (shapes @ (weights[:, None] * np.exp(modes[:, None] * times))).real.T
        y = np.array([path[0, 0] + x_eq + z_eq, path[0, 1] + z_eq, path[0, 2], path[0, 3]])
        y_new = np.array([path[-1, 0] + x_eq + z_eq, path[-1, 1] + z_eq, path[-1, 2],
                          path[-1, 3], 0.0, 0.0])
        accelerations = system[3] @ path[0], system[3] @ path[-1]
        forms = np.zeros((3, 6))
        line_forms(p, slope, forms)
        keeps = line_speed_keeps_sign(y[3], np.append(y, [0.0, 0.0]), y_new, *accelerations,
                                      h, p, x_eq, np.array([slope, z_eq, 0.0]), forms)
        changes = np.count_nonzero(np.diff(np.sign(path[:, 3])))
        cleared += keeps
        turned += changes > 0
        assert not (keeps and changes > 0)
    assert cleared > 0.8 * (4_000 - turned) and turned > 400  # (measured: 90 %, 1,222)


@pytest.mark.parametrize("damping", [0.0, 300.0])
def test_the_line_forms_are_the_rows_of_the_systems_powers(damping):
    # On Wong's line the state's deviations x = (z_s, z_us, v_s, v_us) - equilibrium obey
    # x' = M x, so the k-th time derivative of the wheel's speed is row 3 of M^k times x.
    # line_forms gives the 2nd to 4th as forms of (v_s, v_us, d_s, d_us) with d_s = x_0 - x_1,
    # d_us = x_1: (l_0, l_1, l_2, l_3) . (v_s, v_us, x_0 - x_1, x_1). Tolerance 1e-12 of the
    # largest coefficient (rounding in a few products).
    from softfall.engine.events import line_forms
    from softfall.fast import PARAMETERS

    m_s, m_us, k_s, slope = 40.0, 10.0, 2e4, 3e6
    p = np.zeros(len(PARAMETERS))
    p[:5] = m_s, m_us, k_s, damping, 9.81
    system = np.array([[0, 0, 1, 0], [0, 0, 0, 1],
                       [-k_s / m_s, k_s / m_s, -damping / m_s, damping / m_s],
                       [k_s / m_us, -(k_s + slope) / m_us, damping / m_us, -damping / m_us]])
    forms = np.zeros((3, 6))
    line_forms(p, slope, forms)
    for row, power in enumerate((2, 3, 4)):
        l_0, l_1, l_2, l_3 = forms[row, :4]
        expected = np.linalg.matrix_power(system, power)[3]
        np.testing.assert_allclose([l_2, l_3 - l_2, l_0, l_1], expected, rtol=0,
                                   atol=1e-12 * np.abs(expected).max())
    l_0, l_1, l_2, l_3 = forms[2, :4]
    assert forms[0, 4] == pytest.approx(l_0 ** 2 / m_s + l_1 ** 2 / m_us + l_2 ** 2 / k_s
                                        + l_3 ** 2 / slope, rel=1e-12)
