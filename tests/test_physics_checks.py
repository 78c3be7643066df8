"""Every option and rule of the model, through a simulation, against an independent value.

The independent values come from :mod:`independent` (the paper's equations typed out again, and
Eqs. 25-27 integrated stage by stage with solve_ivp), never from softfall's own functions. Both
engines run every check.
"""

import math
import warnings
from dataclasses import replace
from functools import partial

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm
from scipy.optimize import brentq

import softfall
from softfall import Options, Rover, Run, Scenario, Soil, Wheel
from softfall.simulate import ENGINES

import independent
from independent import QuarterRover

MULTIPASS = dict(multipass_k1=0.1178, multipass_k2=0.1672, multipass_k3=0.0348)
LINEAR = Soil(name="linear", n=0.5, k_c=2.0e4, k_phi=8.0e5, cohesion=1e3, density=1500.0,
              wong_k0=2e6, wong_kuA=4e8, **MULTIPASS)
SAND = Soil(name="sand", n=1.1, k_c=990.0, k_phi=5.0e6, cohesion=1040.0, density=1700.0,
            **MULTIPASS)
# the paper's sand (Table 2's constants, moduli by the density law), looser than its 1.6 g/cm^3
# and with a little slip, so that four falls stay inside the law's 1.5-1.8 g/cm^3
DENSITY_SAND = Soil(name="density-law sand", n=1.0, k_c=0.0, k_phi=0.0, cohesion=220.0,
                    density=1500.0, moduli="density-law", **MULTIPASS)
ROVER = Rover(40.0, 5.0, 4.0e4, 100.0)


@pytest.fixture(params=ENGINES)
def simulate(request):
    return partial(softfall.simulate, engine=request.param)


def scenario(soil=LINEAR, m=0.0, gravity=9.81, drop=0.15, rover=ROVER, falls=6, t_end=3.0,
             **options):
    density_soil = soil.moduli == "density-law"
    if density_soil:  # Scenario takes the moduli of fall 1 from the soil set
        k_c, k_phi = independent.density_law(soil.density, soil.n)
        soil = replace(soil, k_c=k_c, k_phi=k_phi)
    soil = replace(soil, diameter_exponent=m)
    return Scenario(rover=rover, wheel=Wheel(0.2, 0.15), soil=soil, drop_height=drop,
                    gravity=gravity, options=Options(**options),
                    run=Run(t_end=t_end, max_falls=falls))


# --- k_z, soil and force of every fall ---------------------------------------------------------

SOIL_CASES = {
    "constant": scenario(),
    "reece-slip-m-gravity-scaled": scenario(SAND, m=0.39, gravity=3.71, soil_change="reece",
                                            slip=0.25, reece_gravity_scaling=True,
                                            force_law="triangular-exact", memory="plastic"),
    "reece-moon-unscaled": scenario(SAND, gravity=1.62, soil_change="reece",
                                    force_law="bekker-arc"),
    "density-law-slip": scenario(DENSITY_SAND, soil_change="density-law", slip=0.02, falls=4,
                                 drop=0.1),
    "constant-scaled-negative-m": scenario(SAND, m=-0.2, gravity=1.62, reece_gravity_scaling=True,
                                           force_law="bekker-arc", memory="plastic"),
}


@pytest.mark.parametrize("case", SOIL_CASES)
def test_every_fall_meets_the_soil_and_force_of_the_equations(case, simulate):
    # Per fall: Eqs. (9-14, 31) for the soil, (22-23) for k_z, the law for F at the fall's max
    # sinkage. Both sides evaluate the same formulas in other orders: 1e-12 (the arc law: the
    # engine's 24-node Gauss-Jacobi rule against adaptive quadrature, 1e-10).
    given = SOIL_CASES[case]
    falls = simulate(given).falls
    assert len(falls) >= 3
    for _, fall in falls.iterrows():
        soil = independent.soil_of_fall(given, int(fall["fall"]))
        assert fall["k_c [N/m^(n+1)]"] == pytest.approx(soil.k_c, rel=1e-12, abs=1e-9)
        assert fall["k_phi [N/m^(n+2)]"] == pytest.approx(soil.k_phi, rel=1e-12)
        assert fall["k_z [N/m^(n+1/2)]"] == pytest.approx(independent.k_z(given, soil), rel=1e-12)
        assert fall["density [kg/m^3]"] == pytest.approx(soil.density, rel=1e-12)
        assert fall["cohesion [Pa]"] == pytest.approx(soil.cohesion, rel=1e-12)
        assert fall["unit_weight [N/m^3]"] == pytest.approx(soil.density * given.gravity,
                                                             rel=1e-12)
        if not np.isnan(fall["force_max [N]"]):  # (NaN: a plastic landing that did not sink)
            force = independent.wheel_force(given, soil, fall["sinkage_max [m]"])
            assert fall["force_max [N]"] == pytest.approx(force, rel=1e-10)
    assert not np.isnan(falls["force_max [N]"].iloc[0])


def test_k_z_by_hand_with_every_option_at_once(simulate):
    # Reece's change with slip, m = 0.39, Mars, gravity scaling; fall 3 by hand, 6 digits:
    # 0.25/0.1178 = 2.122241, e^-2.122241 = 0.119757, so the factor is 1 + 0.880243 * 0.1672
    # + 2 * 0.0348 = 1.216777; k_phi = 5.0e6 * 1.216777 * 3.71/9.80665 (0.378315) = 2,301,621
    # N/m^3.1; k_c = 990 * 1.216777 = 1204.61; G = 1.4286 * sqrt(0.2) (0.447214) * 0.4^0.39
    # (0.699525) = 0.446919; k_z = 0.446919 * (1204.61 + 0.15 * 2,301,621) = 0.446919 *
    # 346,448 = 154,834.
    given = SOIL_CASES["reece-slip-m-gravity-scaled"]
    third = simulate(given).falls.iloc[2]
    assert third["k_phi [N/m^(n+2)]"] == pytest.approx(2_301_621, rel=2e-6)
    assert third["k_z [N/m^(n+1/2)]"] == pytest.approx(154_834, rel=5e-6)


def test_density_law_fall_by_hand(simulate):
    # Fall 2 of the density-law case: e^(-0.02/0.1178) = 0.843852, density 1500 (1 + 0.156148
    # * 0.1672 + 0.0348) = 1500 * 1.060908 = 1591.36 kg/m^3; Eq. (14) at 1.591362 g/cm^3
    # (squared 2.532434, cubed 4.030019): 27.22157 - 51.93008 + 26.16056 - 1.0548 = 0.397248
    # kgf/cm^3 (n = 1), times Eq. (31)'s u_phi = 9.80665 * 10^6: 3.89567e6 N/m^3.
    second = simulate(SOIL_CASES["density-law-slip"]).falls.iloc[1]
    assert second["density [kg/m^3]"] == pytest.approx(1591.36, rel=5e-6)
    assert second["k_phi [N/m^(n+2)]"] == pytest.approx(3.89567e6, rel=1e-5)


# --- the falls against an independent integration of Eqs. (25-27) ------------------------------

FALL_CASES = {
    # the light wheel stops first, then the sprung mass pushes it deeper: re-sinking in dwell
    "triangular-reset-linear": (scenario(), 2),
    "exact-plastic-reece": (scenario(SAND, soil_change="reece", slip=0.1, memory="plastic",
                                     force_law="triangular-exact"), 2),
    "arc-reset-mars-m": (scenario(SAND, m=0.39, gravity=3.71, soil_change="reece",
                                  reece_gravity_scaling=True, force_law="bekker-arc"), 2),
    "triangular-reset-density-law": (scenario(DENSITY_SAND, soil_change="density-law",
                                              slip=0.02, drop=0.1, falls=4), 2),
    "triangular-wong": (scenario(memory="wong"), 1),
    "exact-wong-raised": (scenario(replace(SAND, wong_k0=0.0, wong_kuA=1e6),
                                   memory="wong", force_law="triangular-exact"), 1),
}


def resinks(result, fall):
    """How often the wheel sank again after a stop in `fall` (dwell or Wong's line, then the
    virgin curve again)."""
    stages = result.timeseries.loc[result.timeseries["fall"] == fall, "stage"].to_numpy()
    held = np.isin(stages[:-1], ["dwell", "elastic"])
    return int(np.sum(held & (stages[1:] == "sinkage")))


@pytest.mark.parametrize("case", FALL_CASES)
def test_falls_match_an_independent_integration(case, simulate):
    # Max sinkage, depth at lift-off and the number of stops of the first falls. Both sides
    # integrate at rtol <= 1e-10 and locate the events by root finding: they agree to ~1e-9;
    # tolerance 1e-7.
    given, count = FALL_CASES[case]
    with warnings.catch_warnings():  # the raised line's warning (its own test is below)
        warnings.simplefilter("ignore", softfall.errors.UnloadingLineWarning)
        result = simulate(given)
    expected = QuarterRover(given).first_falls(count)
    assert len(result.falls) >= count
    for number, (stops, lift_depth, _) in enumerate(expected, start=1):
        fall = result.falls.iloc[number - 1]
        assert fall["sinkage_max [m]"] == pytest.approx(max(stops), rel=1e-7)
        assert fall["rut_depth [m]"] == pytest.approx(lift_depth, rel=1e-7)
        assert resinks(result, number) == len(stops) - 1


def test_the_load_pushes_the_wheel_deeper_after_its_first_stop(simulate):
    # Dwell's rule (the wheel sinks again once the load passes F(s_max)): the depth of the
    # first stop and after the re-sinking, against the independent integration (1e-7 as above).
    given, _ = FALL_CASES["triangular-reset-linear"]
    result = simulate(given)
    [(stops, _, _)] = QuarterRover(given).first_falls(1)
    assert len(stops) >= 2 and stops[-1] > 1.05 * stops[0]
    first = result.timeseries[result.timeseries["fall"] == 1]
    first_stop = first.loc[first["stage"] == "dwell", "sinkage [m]"].iloc[0]
    assert first_stop == pytest.approx(stops[0], rel=1e-7)
    assert result.falls["sinkage_max [m]"].iloc[0] == pytest.approx(stops[-1], rel=1e-7)


# --- Wong's unloading line -----------------------------------------------------------------------


def wong_slope_in_result(fall):
    """Slope of the line the wheel left along: F_A / (z_A - z_r) from the per-fall table."""
    return fall["force_max [N]"] / (fall["sinkage_max [m]"] - fall["rut_depth [m]"])


def test_wong_line_slope_by_hand(simulate):
    # Eqs. (7-8) on the wheel, Eq. (24), n = 1/2: slope F_A k_A / p_A with F_A = k_z z_A,
    # p_A = (k_c/b + k_phi) z_A^(1/2) and k_A = k_0 + k_uA z_A; here well above the virgin
    # curve's tangent, so not raised.
    given = FALL_CASES["triangular-wong"][0]
    first = simulate(given).falls.iloc[0]
    z_a = first["sinkage_max [m]"]
    soil = independent.soil_of_fall(given, 1)
    area = independent.k_z(given, soil) * z_a**1.0 / ((2e4 / 0.15 + 8e5) * z_a**0.5)
    expected = area * (2e6 + 4e8 * z_a)
    assert expected > 2 * independent.force_slope(given, soil, z_a)
    assert wong_slope_in_result(first) == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize(("n", "release_fraction"), [(0.8, 0.3 / 1.3), (0.3, 0.0)])
def test_wong_line_raised_to_stay_under_the_virgin_curve(n, release_fraction, simulate):
    # A soft k_A (k_0 = 0, small k_uA) would put the line above the curve F = k_z s^(n+1/2).
    # Raised to the tangent (n + 1/2) F_A / z_A for n > 1/2 it releases at
    # z_r = z_A (n - 1/2)/(n + 1/2); to the secant F_A / z_A for n < 1/2, at z_r = 0.
    soil = Soil(name="soft-wong", n=n, k_c=1e3, k_phi=1e7 * 0.05 ** (1.1 - n), cohesion=500.0,
                wong_k0=0.0, wong_kuA=1e3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", softfall.errors.UnloadingLineWarning)
        first = simulate(scenario(soil, memory="wong", falls=2)).falls.iloc[0]
    z_a = first["sinkage_max [m]"]
    assert first["rut_depth [m]"] == pytest.approx(release_fraction * z_a, rel=1e-6,
                                                    abs=1e-9 * z_a)


@pytest.mark.parametrize("law", ["triangular", "triangular-exact", "bekker-arc"])
def test_a_raised_wong_line_is_a_smooth_function_of_its_depth(law):
    """Where Wong's slope is raised to the virgin curve's tangent, the slope is a smooth
    function of z_A: moving z_A by up to 20 ulp (4.4e-15 of it) may move it by about as much
    (|d ln S / d ln z_A| is of order one), so both engines' slopes over those z_A must lie
    within 1e-13 of each other, and agree with the larger of the secant and the tangent by
    hand (:func:`independent.force_slope`, a central difference; tolerance 1e-9, measured
    1.7e-11). A backward difference of the force had made them jitter by 4e-9 to 4.4e-8 and
    put them 4e-10 to 3.1e-8 off (a campaign case, A3001-2037, whose soil this is: a bounce
    chain amplified that to 1.2e-5 by fall 13)."""
    from softfall.engine.contact import unloading_line
    from softfall.fast import parameters_of, quadrature
    from softfall.soil_change import soil_of_fall
    from softfall.wheel_force import FORCE_LAWS, wong_unloading_line

    soil = Soil(name="A3001-2037", n=1.106708224029179, k_c=1000.0, k_phi=66087826.9172071,
                cohesion=10484.063867760853, density=1415.2128916495494,
                diameter_exponent=0.39, wong_k0=1e6, wong_kuA=63601078.68782648, **MULTIPASS)
    given = Scenario(rover=Rover(28.86, 54.15, 68094.0, 47.79), wheel=Wheel(0.995, 0.0497),
                     soil=soil, drop_height=0.0084, gravity=1.62,
                     options=Options(force_law=law, memory="wong", soil_change="reece"),
                     run=Run(t_end=1.0, max_falls=2))
    contact = soil_of_fall(soil, 1, 0.995, 0.0497, 1.62, "reece", 0.0, False).contact
    row, (nodes, weights) = parameters_of(given), quadrature(soil.n, law)
    z_a = 0.00378899665281187  # fall 1's deepest point there
    slopes = {"reference": [], "fast": []}
    for k in range(-20, 21):
        z = z_a * (1 + k * 2.2e-16)
        line, raised = wong_unloading_line(FORCE_LAWS[law], contact, z, soil.wong_k0,
                                           soil.wong_kuA)
        slopes["reference"].append(line.slope)
        slopes["fast"].append(unloading_line(row, z, contact.pressure_coefficient,
                                             contact.k_z, nodes, weights)[1])
        assert raised
    fall_soil = independent.soil_of_fall(given, 1)
    by_hand = max(independent.wheel_force(given, fall_soil, z_a) / z_a,
                  independent.force_slope(given, fall_soil, z_a))
    for engine, values in slopes.items():
        assert np.ptp(values) <= 1e-13 * by_hand, engine
        assert values[20] == pytest.approx(by_hand, rel=1e-9), engine


@pytest.mark.parametrize("k_0", [1e7, 1e9])
def test_release_from_wongs_line_matches_its_closed_form(k_0, simulate):
    # On Wong's line the soil is a linear spring, F = F_A - S (z_A - z), so the quarter rover's
    # last swing on it before the pull-out is a linear ODE: x(t) = expm(M t) [x0; 1], from the
    # swing's first sample (the wheel at rest, z_A from the falls table) to the release depth
    # z_A - F_A/S, S by hand (Eq. 8). Tolerance 2e-9 on the wheel's speed there: at rtol 1e-8
    # both engines are 3e-11 (k_0 1e7) and 3e-10 (1e9) off it, as at rtol 1e-10, the closed
    # form's own error; integrating the line clipped at zero (its kink in the step across the
    # release), they were 1.9e-8 and 1.7e-7 off.
    soil = Soil(name="stiff-wong", n=1.1, k_c=990.0, k_phi=1.5284e6, cohesion=1e3,
                wong_k0=k_0, wong_kuA=0.0)
    m_s, m_us, k_s, c_s, g = 40.0, 10.0, 2e4, 200.0, 9.81
    given = Scenario(rover=Rover(m_s, m_us, k_s, c_s), wheel=Wheel(0.25, 0.2), soil=soil,
                     drop_height=0.3, gravity=g,
                     options=Options(force_law="triangular", memory="wong"),
                     run=Run(t_end=0.5, max_falls=2, rtol=1e-8))
    result = simulate(given)
    series = result.timeseries
    piece = (series["stage"] != series["stage"].shift()).cumsum()
    pull_out = series.index[series["stage"] == "pull-out"][0]
    swing = series[piece == piece[pull_out - 1]]
    start, release_sample = swing.iloc[0], swing.iloc[-1]
    assert start["stage"] == "elastic" and abs(start["v_us [m/s]"]) < 1e-12
    fall_soil = independent.soil_of_fall(given, 1)
    z_a = result.falls["sinkage_max [m]"].iloc[0]
    f_a = independent.wheel_force(given, fall_soil, z_a)
    slope = independent.wong_line_slope(given, fall_soil, z_a)
    release = z_a - f_a / slope
    system = np.array([
        [0, 0, 1, 0, 0], [0, 0, 0, 1, 0],
        [-k_s / m_s, k_s / m_s, -c_s / m_s, c_s / m_s, g],
        [k_s / m_us, -(k_s + slope) / m_us, c_s / m_us, -c_s / m_us,
         g - (f_a - slope * z_a) / m_us],
        [0, 0, 0, 0, 0]])
    x0 = np.array([start["z_s [m]"], start["z_us [m]"], start["v_s [m/s]"], start["v_us [m/s]"],
                   1.0])

    def state(t):
        return expm(system * t) @ x0

    grid = np.linspace(0.0, 0.2, 4001)[1:]  # the first crossing on a 50 us grid, then brentq
    below = next(t for t in grid if state(t)[1] < release)
    span = brentq(lambda t: state(t)[1] - release, below - 5e-5, below, xtol=1e-16)
    expected = state(span)
    assert release_sample["time [s]"] - start["time [s]"] == pytest.approx(span, rel=1e-9)
    assert release_sample["v_us [m/s]"] == pytest.approx(expected[3], rel=2e-9)
    assert release_sample["v_s [m/s]"] == pytest.approx(expected[2], rel=2e-9)


# --- the rest criterion ----------------------------------------------------------------------


REST_CASES = {
    "light-damping": scenario(falls=100, t_end=20.0),
    # damping ratio 0.2, where the damper's share of the load's swing (c_s^2/m_s against k_s in
    # the bound) decides: a bound without it declares rest from which the wheel still lifts off
    "damped-mars": Scenario(rover=Rover(114.0, 16.0, 5.0e4, 980.0), wheel=Wheel(0.3, 0.18),
                            soil=Soil(name="stiff", n=1.3, k_c=1e3, k_phi=4.4e7, cohesion=500.0),
                            drop_height=0.94, gravity=3.71, run=Run(t_end=2.0, max_falls=8)),
}


@pytest.mark.parametrize("case", REST_CASES)
def test_at_rest_the_wheel_neither_lifts_off_nor_sinks(case, simulate):
    # From the state where a run stopped at "rest", the wheel held at its last depth: Eq. (25)
    # for the sprung mass integrated on for 10 suspension periods. The load must stay inside
    # [0, F(s_max)] all along (1e-9 of the weight for the integration).
    given = REST_CASES[case]
    result = simulate(given)
    assert result.termination == "rest"
    last = result.timeseries.iloc[-1]
    fall = result.falls.iloc[-1]
    force_max = independent.wheel_force(given, independent.soil_of_fall(given, len(result.falls)),
                                        fall["sinkage_max [m]"])
    rover, g = given.rover, given.gravity
    m_s, k_s, c_s = rover.sprung_mass, rover.suspension_stiffness, rover.suspension_damping
    z_us = last["z_us [m]"]
    period = 2 * math.pi * math.sqrt(m_s / k_s)
    times = np.linspace(0, 10 * period, 20_001)
    motion = solve_ivp(lambda t, y: [y[1], g - (k_s * (y[0] - z_us) + c_s * y[1]) / m_s],
                       (0, times[-1]), [last["z_s [m]"], last["v_s [m/s]"]], method="DOP853",
                       rtol=1e-12, atol=1e-14, t_eval=times)
    load = rover.unsprung_mass * g + k_s * (motion.y[0] - z_us) + c_s * motion.y[1]
    weight = (m_s + rover.unsprung_mass) * g
    assert load.min() >= -1e-9 * weight
    assert load.max() <= force_max + 1e-9 * weight
