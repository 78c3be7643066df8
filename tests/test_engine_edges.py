"""The engines at their edges: short hops on stiff Wong lines, tiny drops, near-critical
damping, low gravity. The reference engine (scipy, every stage integrated) is the check."""

import warnings
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from softfall import Options, Rover, Run, Scenario, Soil, Wheel, get_soil, simulate
from softfall import fast as fast_engine
from softfall.errors import SinkageBeyondRadiusError, SoftfallInputError

from helpers import free_flight
from independent import QuarterRover

HOP = Scenario(
    rover=Rover(40.0, 10.0, 2e4, 200.0), wheel=Wheel(0.25, 0.20),
    soil=replace(get_soil("dry-sand"), wong_k0=4e9, wong_kuA=0.0),
    drop_height=0.30, gravity=9.81, options=Options(force_law="triangular", memory="wong"),
    run=Run(t_end=2.0, max_falls=50, rtol=1e-10))


def _quietly(scenario, engine):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate(scenario, engine=engine)



def _flight_from_liftoff(scenario, result, fall, horizon, *events):
    """The two masses' free flight (Eqs. 25-26 with F = 0, integrated here by solve_ivp at rtol
    1e-12) from `result`'s sample at the lift-off that ends fall index `fall`, until the wheel
    comes back down to its lift-off depth (the first event; `events` follow it): (lift-off
    time, lift-off state, solution)."""
    lift = result.falls["liftoff_time [s]"].iloc[fall]
    series = result.timeseries
    at = series.index[np.isclose(series["time [s]"], lift, rtol=0, atol=1e-12)][-1]
    state = series.loc[at, ["z_s [m]", "z_us [m]", "v_s [m/s]", "v_us [m/s]"]].to_numpy(float)

    def lands(t, y, *_):
        return y[1] - state[1]

    lands.terminal, lands.direction = True, 1
    rover = scenario.rover
    flight = solve_ivp(free_flight, (0.0, horizon), state, method="DOP853", rtol=1e-12,
                       atol=1e-15, events=(lands, *events), first_step=1e-7,
                       args=(rover.sprung_mass, rover.unsprung_mass, rover.suspension_stiffness,
                             rover.suspension_damping, scenario.gravity))
    return lift, state, flight

def test_a_hop_of_half_a_micrometre_is_seen_by_both_engines():
    """The wheel lifts off the stiff Wong line at 0.1744 s at 3.1 mm/s, rises about 0.5 um and
    lands again 0.7 ms later. The fast engine's flight pieces of a twentieth of the suspension's
    period stepped over it (no touch at 0.1752 s, every later fall off). Checked three ways: the
    two engines, and a free flight of the two masses from the lift-off state, integrated here
    (Eqs. 25-26 with no soil force), that must come back to the rut at the engines' landing."""
    fast, reference = _quietly(HOP, "fast"), _quietly(HOP, "reference")
    touches = fast.falls["touch_time [s]"].to_numpy()
    assert np.any(np.abs(touches - 0.175175) < 5e-6), touches[:4]
    assert len(fast.falls) == len(reference.falls)
    for column in ("touch_time [s]", "sinkage_max [m]"):
        assert np.allclose(fast.falls[column], reference.falls[column], rtol=1e-6, atol=0)

    hop = fast.falls.index[np.abs(touches - 0.175175) < 5e-6][0]

    def apex(t, y, *_):
        return y[3]

    apex.direction = 1
    lift, state, flight = _flight_from_liftoff(HOP, fast, hop - 1, 0.01, apex)
    assert flight.status == 1 and flight.t_events[0][0] > 1e-4  # lands after a real flight
    assert lift + flight.t_events[0][0] == pytest.approx(touches[hop], abs=1e-8)
    # the hop's height at its apex (the wheel's speed turning down): half a micrometre
    assert 0.4e-6 < state[1] - flight.y_events[1][0][1] < 0.7e-6


def test_an_event_met_exactly_at_a_bracket_end_is_found_there():
    """The root finder between lo and hi, where the event function is zero exactly at hi (a zero
    at the end counts as crossed): a linear function on a step's dense output, its zero at
    theta = 1 in closed form, rising and falling. Rising, it once took every point below the
    zero for the side past it and returned the bracket's start."""
    from softfall.engine.events import ON_STEP, WHEEL_DEPTH, root

    y0, rcont, probe = np.zeros(6), np.zeros((7, 6)), np.zeros(6)
    for slope in (1.0, -1.0):
        rcont[0, 1] = slope  # the dense output's depth: theta * slope
        found = root(ON_STEP, 0.0, 1.0, -slope, 0.0, y0, rcont, np.zeros(30), WHEEL_DEPTH,
                     slope, 0.0, np.zeros(3), probe, 1e-15)
        assert found == pytest.approx(1.0, abs=1e-15), slope


def test_a_fall_with_the_suspension_at_rest_lands_at_the_touch_depth():
    """300 falling flight legs from a highest point with the suspension at rest (x = 0, x' = 0,
    as it is once damping has spent a flight's relative motion): the wheel falls freely, so it
    reaches the touch depth d at sqrt(2 d / g), in closed form. The leg's bound on the touch
    time then lands on the touch depth to rounding; where exactly, the root finder returned the
    leg's start (932 of 2,000 such legs touched at once). To 1e-11, as the closed form's
    rounding is ~1e-12."""
    from softfall.engine.layout import S_TIME, STATE_SIZE, WORK_ROWS
    from softfall.engine.stages import flight_leg

    row = fast_engine.parameters_of(HOP)
    row[fast_engine.P["t_end"]] = 1e200
    rng = np.random.default_rng(3)
    for _ in range(300):
        row[4], depth = rng.choice([1.62, 3.71, 9.81]), 10 ** rng.uniform(-6, 0)
        state, work = np.zeros(STATE_SIZE), np.zeros((WORK_ROWS, 6))
        fired = flight_leg(row, np.zeros((0, 12)), state, np.zeros(6), work, depth, False)
        assert fired == 0
        assert state[S_TIME] == pytest.approx(np.sqrt(2 * depth / row[4]), rel=1e-11), depth


def test_a_flight_whose_relative_motion_has_died_out_lands_on_the_rut():
    """A light wheel (0.42 kg) on a suspension damped past critical: in its 0.2 s flight the
    relative motion dies out, and the fast engine once touched down 4.7 cm above the rut, 5 ms
    after the highest point (at 0.05 m/s, the next fall all wrong). Both engines must land where
    the two masses' free flight from the lift-off state (Eqs. 25-26 with F = 0, integrated here)
    comes back to the rut."""
    scenario = Scenario(
        rover=Rover(176.5, 0.42, 1.43e5, 493.0), wheel=Wheel(0.333, 0.28),
        soil=Soil(name="clay", n=0.5, k_c=9710.0, k_phi=84860.0, cohesion=38200.0),
        drop_height=0.377, gravity=9.81, options=Options(force_law="triangular"),
        run=Run(t_end=2.0, max_falls=2, rtol=1e-9))
    fast, reference = _quietly(scenario, "fast"), _quietly(scenario, "reference")
    lift, _, flight = _flight_from_liftoff(scenario, fast, 0, 1.0)
    landing = lift + flight.t_events[0][0]
    assert landing > lift + 0.15  # up and back down: a real flight
    for result in (fast, reference):
        assert len(result.falls) == 2
        assert result.falls["touch_time [s]"].iloc[1] == pytest.approx(landing, abs=1e-7)


def test_a_held_wheel_never_carries_more_than_the_virgin_curve_gives():
    """A heavy body on a light wheel (80 kg on 1.3 kg), dropped 5 mm: the wheel creeps, sinking
    and stopping in turn as the sprung mass settles. A dwell that began level with F_max (to
    rounding) once started a sinkage decelerating, which ended where it began, and the wheel
    was then held under a load up to 0.2 % above F_max. Checked: in every dwell of both
    engines, the load (the samples' soil force there) stays at most the fall's F_max plus the
    tolerance a dwell allows; and the deepest point agrees with the reference engine at rtol
    1e-13 (parameters as drawn: rounded, the case no longer meets the tie)."""
    scenario = Scenario(
        rover=Rover(79.94687900728573, 1.276865646399784, 15180.464397954032,
                    56.26428965527276),
        wheel=Wheel(0.838090180819562, 0.4043735692298829),
        soil=Soil(name="random", n=0.4700177292123865, k_c=341297.5460954607,
                  k_phi=3594150.998538506, cohesion=220.0, density=1592.3074095539955,
                  diameter_exponent=0.39, multipass_k1=0.1178, multipass_k2=0.1672,
                  multipass_k3=0.0348),
        drop_height=0.005148580868425115, gravity=3.71,
        options=Options(force_law="bekker-arc", memory="plastic", soil_change="reece"),
        run=Run(t_end=2.984709207699006, max_falls=1, rtol=1e-9))
    tight = _quietly(replace(scenario, run=replace(scenario.run, rtol=1e-13)), "reference")
    weight = (scenario.rover.sprung_mass + scenario.rover.unsprung_mass) * scenario.gravity
    for engine in ("fast", "reference"):
        result = _quietly(scenario, engine)
        force_max = result.falls["force_max [N]"].iloc[0]
        series = result.timeseries
        held = series.loc[series["stage"] == "dwell", "soil_force [N]"]
        assert len(held) > 10 and held.max() <= force_max + 1e-9 * weight, engine
        # (the deepest point's time to 1e-6 only: the depth is flat there, so its time is
        # known to about the square root of the depth's accuracy)
        for column, within in (("sinkage_max [m]", 1e-8), ("force_max [N]", 1e-8),
                               ("sinkage_max_time [s]", 1e-6)):
            assert result.falls[column].iloc[0] == pytest.approx(tight.falls[column].iloc[0],
                                                                 rel=within), (engine, column)


def test_a_trial_stage_past_the_radius_is_no_error():
    """A light wheel (0.35 kg) under a heavily damped 490 kg body sinks 0.40 m of its 0.53 m
    radius. A trial stage of a DOP853 step may reach far past the radius (here 14.7 m) before
    the error control rejects the step; the reference engine's force law once raised the
    sinkage-past-the-radius error there. Both engines must run it, agree with each other to
    1e-6 and stay inside the radius."""
    scenario = Scenario(
        rover=Rover(491.72862476754216, 0.3486764515530386, 66686.33016969344,
                    26771.751313455057),
        wheel=Wheel(0.5320302576152917, 0.07780521355252173),
        soil=Soil(name="random", n=0.35181673930145163, k_c=1000.0, k_phi=211618.27619904108,
                  cohesion=0.0),
        drop_height=0.0014640858147011064, gravity=9.81,
        options=Options(force_law="triangular", memory="plastic", slip=0.3497920920638532),
        run=Run(t_end=2.2678625568950643, max_falls=9, rtol=1e-9))
    fast, reference = _quietly(scenario, "fast"), _quietly(scenario, "reference")
    assert len(fast.falls) == len(reference.falls) and fast.termination == reference.termination
    deepest = reference.falls["sinkage_max [m]"].max()
    assert 0.3 < deepest < scenario.wheel.radius
    assert fast.falls["sinkage_max [m]"].max() == pytest.approx(deepest, rel=1e-6)


@pytest.mark.parametrize("radius", [0.08348, 0.0835, 0.083505])
@pytest.mark.parametrize("engine", ["fast", "reference"])
def test_a_deepest_point_past_the_radius_is_the_radius_error(radius, engine):
    """An undamped heavy body on a wheel pushes it, at the third stop of its first fall, past
    its radius (by 60-100 um: the fall's stops by :class:`independent.QuarterRover`, Eqs. 24-27
    and Wong's line by hand, solve_ivp at rtol 1e-12). The step that held that deepest point
    had passed the radius and come back above it by its end, where the radius's event is
    checked: the fast engine, at rtol 1e-9, reported a deepest point of 0.08357 m on a 0.0835 m
    wheel and ran on (a campaign case, A3001-2573, with its numbers rounded)."""
    soil = Soil(name="s", n=0.98, k_c=-2.85e5, k_phi=3.04e6, cohesion=1.76e4, density=1309.0,
                diameter_exponent=0.39, wong_k0=1.64e8, wong_kuA=0.0)
    scenario = Scenario(rover=Rover(59.7, 22.4, 1.5e4, 0.0), wheel=Wheel(radius, 0.207),
                        soil=soil, drop_height=0.231, gravity=3.71,
                        options=Options(memory="wong"), run=Run(t_end=0.2, max_falls=2,
                                                                rtol=1e-9))
    stops = QuarterRover(scenario).first_falls(1)[0][0]
    assert max(stops) > radius
    with pytest.raises(SinkageBeyondRadiusError):
        _quietly(scenario, engine)


#: Two campaign cases whose hop off a stiff Wong line lies inside one DOP853 step of the
#: reference engine's ascent at rtol 1e-9: A3001-1875 (25 nm up and back in 0.30 ms; the step
#: ends with the wheel past the line), B3002-40 (13 nm in 0.40 ms; the step ends with the wheel
#: above the line and rising again, so its ends show nothing at all).
HOPS_IN_ONE_STEP = {
    "A3001-1875": Scenario(
        rover=Rover(5.007998807153369, 1.8630569530239036, 26014.044559803162,
                    558.5975441324988),
        wheel=Wheel(0.07887858995771538, 0.5804477893729805),
        soil=Soil(name="random", n=0.4690848660672966, k_c=1000.0, k_phi=828111.2308603073,
                  cohesion=220.0, density=1775.1532888824643, diameter_exponent=0.39,
                  multipass_k1=0.1178, multipass_k2=0.1672, multipass_k3=0.0348,
                  wong_k0=4231180375.1900516, wong_kuA=5607697230.454206),
        drop_height=1.605262699591985, gravity=1.62,
        options=Options(force_law="triangular-exact", memory="wong",
                        slip=0.023284092009836277),
        run=Run(t_end=0.0469, max_falls=2, rtol=1e-9)),
    "B3002-40": Scenario(
        rover=Rover(2.1622704591332154, 0.8510045320237262, 30126.593714246483,
                    271.2751256379616),
        wheel=Wheel(0.6245521046914401, 0.18295156184623118),
        soil=Soil(name="random", n=1.5, k_c=-589109.9001993217, k_phi=27201531.466502976,
                  cohesion=0.0, density=1520.6474297064656, diameter_exponent=0.0,
                  multipass_k1=0.1178, multipass_k2=0.1672, multipass_k3=0.0348,
                  wong_k0=7913904723.979474, wong_kuA=0.0, moduli="density-law"),
        drop_height=0.04136305757213609, gravity=3.71,
        options=Options(force_law="triangular", memory="wong", soil_change="reece",
                        slip=0.681473320101063, wide_contact="error"),
        run=Run(t_end=0.0447, max_falls=2, rtol=1e-9)),
}


@pytest.mark.parametrize("case", list(HOPS_IN_ONE_STEP))
def test_the_reference_finds_a_hop_inside_one_step_of_its_ascent(case):
    """A hop inside one step of the reference's ascent (:data:`HOPS_IN_ONE_STEP`): its apex
    event saw no turn, and the wheel flew on through the line (1 fall, not 2). The reference
    now cuts each flight piece at the first turn on its steps' dense output. The fast engine at
    rtol 1e-9 and the reference at 1e-13 give the hop: its touch to 1e-10 s and its apex to
    1e-6."""
    scenario = HOPS_IN_ONE_STEP[case]
    tight = _quietly(replace(scenario, run=replace(scenario.run, rtol=1e-13)), "reference")
    assert len(tight.falls) == 2
    for engine in ("reference", "fast"):
        falls = _quietly(scenario, engine).falls
        assert len(falls) == 2, engine
        assert falls["touch_time [s]"].iloc[1] == pytest.approx(
            tight.falls["touch_time [s]"].iloc[1], abs=1e-10), engine
        assert falls["flight_apex [m]"].iloc[0] == pytest.approx(
            tight.falls["flight_apex [m]"].iloc[0], rel=1e-6), engine


def _fast_case_at_contact(scenario):
    """The fast engine's arrays of `scenario`'s case at first contact (driver.start_case), for
    a test to set a stage's state in: (row, nodes, weights, falls, state, y, work)."""
    from softfall.engine import driver, layout

    row = fast_engine.parameters_of(scenario)
    nodes, weights = fast_engine.quadrature(scenario.soil.n, scenario.options.force_law)
    falls = np.full((scenario.run.max_falls, len(fast_engine.FALL_FIELDS)), np.nan)
    state, y, work = np.zeros(layout.STATE_SIZE), np.zeros(6), np.zeros((layout.WORK_ROWS, 6))
    driver.start_case(row, falls, state, y, work)
    return row, nodes, weights, falls, state, y, work


def test_a_dwell_that_begins_level_with_f_max_sinks_again_as_the_load_rises():
    """Both engines' dwell from a state of the wheel at rest at 20 mm with the load on it half
    the load tolerance (5e-10 of the weight) above F(s_max) and rising (the sprung mass moving
    down at 0.1 m/s): the load is past what the soil holds, so the dwell must end in sinking
    again, once the load passes F_max + 1e-9 W: about (0.5e-9 W) / (dL/dt) later. Level with
    F_max, a dwell that began just past its boundary never saw the crossing and held the wheel
    until pull-out."""
    from softfall.engine import driver
    from softfall.engine import layout as L
    from softfall.simulate import _ReferenceRun

    scenario = replace(HOP, soil=get_soil("dry-sand"), options=Options(memory="plastic"))
    rover, g = scenario.rover, scenario.gravity
    weight = (rover.sprung_mass + rover.unsprung_mass) * g
    reference = _ReferenceRun(scenario)
    reference.surface = 0.0
    depth, v_s = 0.02, 0.1
    force_max = float(reference.virgin_force(depth))
    lead = 0.5e-9 * weight  # the load's lead over F_max at the start
    stretch = (force_max + lead - rover.unsprung_mass * g - rover.suspension_damping * v_s) \
        / rover.suspension_stiffness
    y = np.array([depth + stretch, depth, v_s, 0.0, 0.0, 0.0])
    rate = reference.load_rate(y)
    assert rate > 0 and 0 < reference.load(y) - force_max < 1e-9 * weight
    expected = (1e-9 * weight - (reference.load(y) - force_max)) / rate

    reference._open_fall(0.0, y)
    stage, t, _ = reference.dwell(0.0, y.copy())
    assert stage == reference.sinkage and t == pytest.approx(expected, rel=1e-3)

    row, nodes, weights, falls, state, state_vector, work = _fast_case_at_contact(scenario)
    state_vector[:] = y
    state[L.S_STAGE] = L.DWELL
    driver.advance(row, nodes, weights, falls, np.zeros((0, 12)), state, state_vector, work)
    assert state[L.S_STAGE] == L.SINKAGE
    assert state[L.S_TIME] == pytest.approx(expected, rel=1e-3)


def corner_scenarios(count, seed):
    """The hard corner: stiff Wong lines (k_0 1e7-1e10 Pa/m), drops down to 1 mm, damping
    ratios 0.5-1.5 of the suspension, low gravity."""
    rng = np.random.default_rng(seed)
    sand = get_soil("dry-sand")
    for _ in range(count):
        m_s, m_us, k_s = rng.uniform(10, 80), rng.uniform(2, 15), rng.uniform(5e3, 5e4)
        ratio = rng.uniform(0.5, 1.5)
        yield Scenario(
            rover=Rover(m_s, m_us, k_s, 2 * ratio * (k_s * m_s) ** 0.5),
            wheel=Wheel(rng.uniform(0.1, 0.3), rng.uniform(0.1, 0.25)),
            soil=replace(sand, wong_k0=10 ** rng.uniform(7, 10), wong_kuA=10 ** rng.uniform(8, 11)),
            drop_height=float(rng.choice([0.001, 0.005, 0.05, 0.3])),
            gravity=float(rng.choice([1.62, 3.71, 9.81])),
            options=Options(memory="wong", force_law=str(rng.choice(["triangular",
                                                                     "bekker-arc"]))),
            run=Run(t_end=0.6, max_falls=8, rtol=1e-10))


def test_engines_agree_in_the_stiff_corner():
    """Same falls and termination, per-fall sinkage and touch times to 1e-6 relative to each
    value (floored at 1e-3 of the run's largest): at rtol 1e-10 both engines are far inside."""
    compared = 0
    for scenario in corner_scenarios(40, seed=11):
        try:
            reference = _quietly(scenario, "reference")
        except SoftfallInputError:
            with pytest.raises(SoftfallInputError):
                _quietly(scenario, "fast")
            continue
        fast = _quietly(scenario, "fast")
        assert len(fast.falls) == len(reference.falls), scenario
        assert fast.termination == reference.termination, scenario
        for column in ("sinkage_max [m]", "touch_time [s]"):
            a, b = reference.falls[column].to_numpy(), fast.falls[column].to_numpy()
            scale = np.maximum(np.abs(a), max(1e-3 * np.nanmax(np.abs(a)), 1e-12))
            assert np.nanmax(np.abs(a - b) / scale) < 1e-6, (column, scenario)
        compared += 1
    assert compared >= 30


def _random_flight_leg(rng, row):
    """A flight leg from rest (v_us = 0: a lift-off or lowest point, rising; a highest point,
    falling) with a random suspension (damping ratio 0, below 1, 1, up to 4), gravity and a
    hop of 1e-7 to 1e-2 m; t_end far away (1e200 s), so that only the leg's pieces bound it."""
    row = row.copy()
    m_s, m_us, k_s = rng.uniform(5, 100), rng.uniform(1, 30), 10 ** rng.uniform(3, 6)
    reduced = m_s * m_us / (m_s + m_us)
    ratio = rng.choice([0.0, rng.uniform(0, 1), 1.0, rng.uniform(1, 4)])
    g = rng.choice([1.62, 3.71, 9.81])
    row[:5] = m_s, m_us, k_s, 2 * ratio * np.sqrt(k_s * reduced), g
    row[fast_engine.P["t_end"]] = 1e200
    omega = np.sqrt(k_s / reduced)
    scale = 10 ** rng.uniform(-7, -2)
    relative_speed = rng.normal() * scale * omega
    # a stretch near the one that holds the wheel's weight, so that the wheel rises or falls
    # slowly at first (from 1e-4 of the weight's acceleration on: nearer, the hop is rounding)
    stretch = (-m_us * g - row[3] * relative_speed) / k_s * (
        1 + rng.normal() * 10 ** rng.uniform(-4, 0))
    y = np.array([stretch, 0.0, relative_speed, 0.0, 0.0, 0.0])
    touch_depth = abs(rng.normal()) * scale * 10 ** rng.uniform(-3, 1) / omega
    return row, y, touch_depth, omega


def _first_event_of_integrated_flight(row, y, touch_depth, rising, horizon):
    """(time, kind) of a flight leg's first event up to `horizon` (kind -1: none): the flight
    by solve_ivp at rtol 1e-12, sampled at 20,001 points, the first sign change refined by
    brentq on the dense output."""
    from scipy.optimize import brentq

    flight = solve_ivp(free_flight, (0.0, horizon), y[:4], method="DOP853", rtol=1e-12,
                       atol=1e-18, dense_output=True, args=tuple(row[:5]))
    times = np.linspace(0.0, horizon, 20_001)
    states = flight.sol(times)
    events = [(3, 0.0, 1)] if rising else [(1, touch_depth, 1), (3, 0.0, -1)]
    first = (np.inf, -1)
    for kind, (component, level, direction) in enumerate(events):
        signed = direction * (states[component] - level)
        crossings = np.flatnonzero((signed[:-1] < 0) & (signed[1:] >= 0))
        if crossings.size:
            j = crossings[0]
            at = times[j + 1] if signed[j + 1] == 0 else brentq(
                lambda t, c=component, v=level: flight.sol(t)[c] - v, times[j], times[j + 1],
                xtol=1e-18)
            first = min(first, (at, kind))
    return first


def test_flight_legs_find_the_first_event_of_an_integrated_flight():
    """1,500 random flight legs, each searched by the fast engine's flight_leg (turns of the
    wheel's acceleration, its zeros where the speed might cross zero twice, the bound on the
    event's time). Second method: the two masses' equations (Eqs. 25-26, F = 0) integrated up
    to just past the engine's event. Same event (apex; touch or lowest point) at the same time,
    to 1e-8 of the leg or of 1/omega: the integration's error is far below."""
    from softfall.engine.closed_forms import flight_acceleration
    from softfall.engine.layout import S_ERROR, S_TIME, STATE_SIZE, WORK_ROWS
    from softfall.engine.stages import flight_leg

    base = fast_engine.parameters_of(HOP)
    rng = np.random.default_rng(5)
    checked = 0
    while checked < 1500:
        row, y, touch_depth, omega = _random_flight_leg(rng, base)
        rising = bool(rng.integers(2))
        if (flight_acceleration(y, row) < 0) != rising:  # (the leg's first motion)
            continue
        state, work = np.zeros(STATE_SIZE), np.zeros((WORK_ROWS, 6))
        fired = flight_leg(row, np.zeros((0, 12)), state, y.copy(), work, touch_depth, rising)
        assert fired >= 0 and state[S_ERROR] == 0
        at, kind = _first_event_of_integrated_flight(row, y, touch_depth, rising,
                                                     1.01 * state[S_TIME])
        assert fired == kind, (row[:5], y, touch_depth, rising)
        assert state[S_TIME] == pytest.approx(at, abs=1e-8 * max(at, 1 / omega))
        checked += 1


def _depth_at(rover, t0, y0, t_end, force):
    """The wheel's depth at t_end, from state y0 at t0 under the soil force `force(z_us)`
    (Eqs. 25-27, by :class:`independent.QuarterRover`'s right-hand side, solve_ivp at rtol
    1e-12 with no event)."""
    solution = solve_ivp(rover.free(force), (t0, t_end), y0, method="DOP853", rtol=1e-12,
                         atol=1e-15)
    assert solution.y[3, -1] > 0, "the check's cut must fall while the wheel still sinks"
    return solution.y[1, -1]


@pytest.mark.parametrize("engine", ["fast", "reference"])
def test_a_run_cut_short_while_sinking_reports_the_depth_it_reached(paper, engine):
    """A run whose t_end falls while the wheel still sinks had reported its last fall's deepest
    sinkage as the sinkage at touch-down (0) and its largest force as NaN (both engines; 44 of
    the 3,000 mixed baseline cases, and a study's rut depth with them). It now reports the
    depth and force reached at t_end, and warns. Checked against the wheel's depth at t_end
    integrated here (solve_ivp at rtol 1e-12, the law by hand) on the virgin curve (fall 1,
    halfway to its first stop) and on Wong's line (fall 2, halfway down the line of fall 1).
    Tolerance 1e-8 of the depth, as the engines run at rtol 1e-10, and of the force that
    depth's tolerance allows on its curve or line."""
    from independent import force_slope, soil_of_fall, wheel_force

    paper = replace(paper, run=replace(paper.run, rtol=1e-10))
    rover, soil = QuarterRover(paper), soil_of_fall(paper, 1)
    y0 = np.array([0.0, 0.0, paper.touch_speed, paper.touch_speed])
    stop, _ = rover.sink(0.0, y0, lambda z: wheel_force(paper, soil, z))
    t_end = 0.5 * stop
    depth = _depth_at(rover, 0.0, y0, t_end, lambda z: wheel_force(paper, soil, z))
    wong = replace(paper, options=replace(paper.options, memory="wong"))
    rover = QuarterRover(wong)
    t, y, _, line = rover.fall(0.0, y0, soil, 0.0, "wong")
    touch, y = rover.fly(t, y, y[1])
    _, reloaded, _ = rover.on_line(touch, y, line)
    wong_t_end = 0.5 * (touch + reloaded)

    def on_line(z):
        return line[1] - line[2] * (line[0] - z)

    wong_depth = _depth_at(rover, touch, y, wong_t_end, on_line)
    for scenario, cut, fall, expected in ((paper, t_end, 1, depth),
                                          (wong, wong_t_end, 2, wong_depth)):
        scenario = replace(scenario, run=replace(scenario.run, t_end=cut))
        with pytest.warns(UserWarning, match=f"fall {fall}: the wheel was still sinking"):
            result = simulate(scenario, engine=engine)
        last = result.falls.iloc[-1]
        assert result.termination == "t_end" and last["fall"] == fall
        assert last["sinkage_max [m]"] == pytest.approx(expected, rel=1e-8)
        assert last["sinkage_max_time [s]"] == pytest.approx(cut, rel=1e-12)
        # the force to the depth's tolerance times the force's slope there (Wong's line is
        # steep: 3.5e8 N/m against the virgin curve's ~1.5 F/s)
        if fall == 1:
            force, slope = wheel_force(scenario, soil, expected), force_slope(paper, soil, expected)
        else:
            force, slope = on_line(expected), line[2]
        assert last["force_max [N]"] == pytest.approx(force, abs=slope * 1e-8 * expected)


@pytest.mark.parametrize("rtol", [1e-9, 1e-10])
def test_a_wheel_held_where_its_force_is_its_weight_comes_to_rest_in_both_engines(rtol):
    """An overdamped rover whose wheel, in fall 2, creeps to where its virgin force equals the
    rover's weight W: F_max - W is rounding (-1.8e-10 to 7.3e-11 N of 627 N). The dwell's rest
    test asked the load's bound to stay below F_max itself, so only a positive rounding let it
    rest: the fast engine at rtol 1e-9 ended at rest, the reference and the fast engine at
    1e-11 at t_end, with the same falls (a campaign case, A5001-1586). Rest now asks for the
    dwell's own band (sinking again above F_max + 1e-9 W, the event's level), and both engines
    end at rest at every rtol."""
    soil = Soil(name="random", n=0.10490478865378637, k_c=1000.0, k_phi=3054469.78227506,
                cohesion=0.0, density=1956.4987158779331, wong_k0=1e6, wong_kuA=0.0)
    scenario = Scenario(
        rover=Rover(80.82639670831759, 88.26418259248044, 783910.1065549557,
                    21183.769058076352),
        wheel=Wheel(0.4844226681231154, 0.3704436227879551), soil=soil,
        drop_height=1.4330250235074016, gravity=3.71,
        options=Options(force_law="triangular-exact", reece_gravity_scaling=True),
        run=Run(t_end=1.2129477903908743, max_falls=2, rtol=rtol))
    weight = (80.82639670831759 + 88.26418259248044) * 3.71
    for engine in ("fast", "reference"):
        result = _quietly(scenario, engine)
        assert result.termination == "rest" and len(result.falls) == 2, engine
        assert result.falls["force_max [N]"].iloc[1] == pytest.approx(weight, rel=1e-9), engine


#: A wheel on a Wong line (z_A 0.03 m, k_0 1e7), going down 65 nm above z_A, whose speed dips
#: through zero and back within the line's step bound (a twentieth of its period, 0.53 ms):
#: it passes z_A 30 us in, turns 60 nm deeper, comes back above z_A and turns again, so that a
#: step's ends show it above z_A and sinking, no turn and no crossing. (Made of the line's
#: two modes, the fast one's speed cancelling the slow one's to 0.7 %.)
GRAZE = Scenario(
    rover=Rover(100.0, 1.0, 1e5, 0.0), wheel=Wheel(0.25, 0.20),
    soil=replace(get_soil("dry-sand"), wong_k0=1e7, wong_kuA=0.0), drop_height=0.1,
    gravity=9.81, options=Options(force_law="triangular", memory="wong"),
    run=Run(t_end=1.0, max_falls=5, rtol=1e-8))
GRAZE_Z_A = 0.03
GRAZE_STATE = (0.03760067521971059, 0.029999935069757084, 1.0404260705437336,
               0.002650977300555135)


def _line_in_closed_form(line, state, times):
    """The state at `times` of the two masses on Wong's line, a linear spring: expm of the
    linear system (Eqs. 25-27 with F = F_A - S (z_A - z_us)), from `state` at 0."""
    from scipy.linalg import expm

    rover, g = GRAZE.rover, GRAZE.gravity
    m_s, m_us, k_s = rover.sprung_mass, rover.unsprung_mass, rover.suspension_stiffness
    system = np.zeros((5, 5))
    system[0, 2] = system[1, 3] = 1.0
    system[2, :2] = -k_s / m_s, k_s / m_s
    system[3, :2] = k_s / m_us, -(k_s + line.slope) / m_us
    system[2, 4] = g
    system[3, 4] = g - (float(line(line.depth)) - line.slope * line.depth) / m_us
    return np.array([(expm(system * t) @ np.append(state, 1.0))[:4] for t in times])


def test_a_turn_and_back_inside_one_step_on_wongs_line_does_not_hide_z_a():
    # Both engines' stage on the line, from the state above, must end where the closed form
    # first crosses z_A (back onto the virgin curve), not at its next crossing 0.67 ms later,
    # where both ended before the line's steps were looked into. Tolerance 1e-9 s, far below
    # those 0.67 ms (measured: 6.7e-14 s in both).
    from scipy.optimize import brentq

    from softfall.engine import driver, layout
    from softfall.engine.contact import unloading_line
    from softfall.simulate import _ReferenceRun

    reference = _ReferenceRun(GRAZE)
    reference.surface, reference.falls = 0.0, [dict(fall=1, sinkage_max=0.0)]
    reference._set_elastic_line(GRAZE_Z_A)
    line = reference.elastic_line
    step_bound = 0.05 * 2 * np.pi / np.sqrt((line.slope + GRAZE.rover.suspension_stiffness)
                                            / GRAZE.rover.unsprung_mass)
    times = np.linspace(0.0, step_bound, 2001)
    path = _line_in_closed_form(line, GRAZE_STATE, times)
    depth, speed = path[:, 1] - GRAZE_Z_A, path[:, 3]
    assert depth[0] < 0 < depth.max() and depth[-1] < 0 and speed[-1] > 0  # hidden by the ends
    assert np.count_nonzero(np.diff(np.sign(speed))) == 2
    first = np.flatnonzero(depth > 0)[0]
    crossing = brentq(lambda t: _line_in_closed_form(line, GRAZE_STATE, [t])[0, 1] - GRAZE_Z_A,
                      times[first - 1], times[first], xtol=1e-17)

    follows, t, _ = reference._elastic(0.0, np.array([*GRAZE_STATE, 0.0, 0.0]),
                                       ascending=False)
    assert follows == reference.sinkage and t == pytest.approx(crossing, abs=1e-9)

    row, nodes, weights, falls, state, y, work = _fast_case_at_contact(GRAZE)
    state[layout.S_LINE_DEPTH:layout.S_LINE_DEPTH + 3] = (
        GRAZE_Z_A, *unloading_line(row, GRAZE_Z_A, state[layout.S_PRESSURE_COEFFICIENT],
                                   state[layout.S_K_Z], nodes, weights)[:2])
    state[layout.S_STAGE], state[layout.S_ASCENDING] = layout.ELASTIC, 0.0
    state[layout.S_H_LAST] = step_bound  # a first step as long as the line's bound
    y[:4], falls[0, layout.F_SINKAGE_MAX] = GRAZE_STATE, 0.0
    driver.advance(row, nodes, weights, falls, np.empty((0, len(fast_engine.SAMPLE_FIELDS))),
                   state, y, work)
    assert state[layout.S_STAGE] == layout.SINKAGE
    assert state[layout.S_TIME] == pytest.approx(crossing, abs=1e-9)


def test_a_wheel_at_rest_on_wongs_line_to_rounding_runs_on_in_both_engines():
    # Under a damper of 141 kN s/m the wheel's swing on the line dies out to a speed of 1e-24
    # m/s while the sprung mass still creeps, so that the run goes on (a stiff-Wong campaign
    # case). Its speed's polynomial in a step is then rounding, with zeros everywhere: these
    # are no turns of the wheel. Looked for as turns, the fast engine took 2e7 steps before
    # 0.9 s. Both engines must carry it to t_end alike (same falls, to 1e-9).
    soil = Soil(name="random", n=1.4999999981477063, k_c=-879356.2815005,
                k_phi=25087827.665745478, cohesion=220.0, density=1468.5862575090146,
                multipass_k1=0.1178, multipass_k2=0.1672, multipass_k3=0.0348,
                wong_k0=255188494.7826148, wong_kuA=0.0, moduli="density-law")
    scenario = Scenario(
        rover=Rover(738.992905836105, 3.404747063578791, 4649.591537455393, 141085.5976662823),
        wheel=Wheel(0.6440034130328975, 0.06779529315226254), soil=soil,
        drop_height=0.08876787161370858, gravity=3.71,
        options=Options(force_law="triangular", memory="wong", soil_change="density-law",
                        slip=1.0),
        run=Run(t_end=1.0, max_falls=8, rtol=1e-9))
    fast, reference = (_quietly(scenario, engine) for engine in ("fast", "reference"))
    assert fast.termination == reference.termination == "t_end"
    assert len(fast.falls) == len(reference.falls) == 2
    columns = ["sinkage_max [m]", "force_max [N]", "touch_time [s]"]
    np.testing.assert_allclose(fast.falls[columns], reference.falls[columns], rtol=1e-9)
