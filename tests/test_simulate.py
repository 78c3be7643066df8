"""Both engines against closed forms, conservation and the model's rules."""

import math
import warnings
from functools import partial

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import brentq

import softfall
from softfall import Options, Rover, Run, Scenario, Soil, Wheel, get_soil
from softfall.errors import ContactAngleWarning, SinkageBeyondRadiusError, SoftfallInputError
from softfall.simulate import ENGINES

from helpers import EXAMPLES, modified

LINEAR_SOIL = Soil(name="linear", n=0.5, k_c=2.0e4, k_phi=8.0e5, cohesion=1e3,
                   wong_k0=2e6, wong_kuA=4e8)


@pytest.fixture(params=ENGINES)
def simulate(request):
    """Every test here runs on both engines."""
    return partial(softfall.simulate, engine=request.param)


def _scenario(soil=LINEAR_SOIL, **options):
    run = options.pop("run", Run(t_end=2.0, max_falls=6))
    return Scenario(rover=Rover(40.0, 5.0, 4.0e4, 100.0), wheel=Wheel(0.2, 0.15), soil=soil,
                    drop_height=0.15, gravity=9.81, options=Options(**options), run=run)


def test_linear_soil_first_sinkage_matches_matrix_exponential(simulate):
    # n = 1/2 makes Eq. (24) a linear spring F = k_z s: stage 1 is a linear ODE with the closed
    # form x(t) = expm(M t) [x0; 1], M the augmented system matrix of Eq. (27)
    # (written out here; softfall.validation.linear_soil_first_stop shows it in the report).
    scenario = _scenario()
    result = simulate(scenario)
    k_z = 1.4286 * math.sqrt(0.2) * (2.0e4 + 0.15 * 8.0e5)  # Eqs. (22-23), m = 0: 89,444.5
    m_s, m_us, k_s, c_s, g = 40.0, 5.0, 4.0e4, 100.0, 9.81
    a = np.array([[0, 0, 1, 0, 0], [0, 0, 0, 1, 0],
                  [-k_s / m_s, k_s / m_s, -c_s / m_s, c_s / m_s, g],
                  [k_s / m_us, -(k_s + k_z) / m_us, c_s / m_us, -c_s / m_us, g],
                  [0, 0, 0, 0, 0]])
    v0 = math.sqrt(2 * g * 0.15)
    x0 = np.array([0, 0, v0, v0, 1.0])

    def state(t):
        return expm(a * t) @ x0

    grid = np.arange(1, 5000) * 1e-4  # first sign change of v_us on a 0.1 ms grid, then brentq
    first_negative = next(t for t in grid if state(t)[3] < 0)
    t_max = brentq(lambda t: state(t)[3], first_negative - 1e-4, first_negative, xtol=1e-15)
    # The light wheel stops first (stage 1 ends, dwell starts), then the sprung mass pushes it
    # deeper later in the same fall; the closed form holds up to that first stop.
    first = result.falls.iloc[0]
    assert first["dwell_start [s]"] == pytest.approx(t_max, rel=1e-8)
    series = result.timeseries
    first_dwell = series[series["stage"] == "dwell"].iloc[0]
    assert first_dwell["sinkage [m]"] == pytest.approx(state(t_max)[1], rel=1e-8)
    assert first_dwell["z_s [m]"] == pytest.approx(state(t_max)[0], rel=1e-8)


def test_eq_32_is_exact_for_the_linear_soil(simulate):
    # n = 1/2: the work of F = k_z s is the triangle F_max s_max / 2 (the paper's Section 6).
    ratios = simulate(_scenario()).falls["work_exact_over_triangle [-]"].dropna()
    assert len(ratios) >= 2
    assert np.allclose(ratios, 1.0, rtol=1e-8)


@pytest.mark.parametrize("n", [0.3, 0.8, 1.1])
def test_work_ratio_is_2_over_n_plus_3_half(n, simulate):
    soil = Soil(name="s", n=n, k_c=1e4, k_phi=1e7 * 0.05 ** (1.1 - n), cohesion=1e3)
    result = simulate(_scenario(soil))
    ratios = result.falls["work_exact_over_triangle [-]"].dropna()
    # exact work k_z s^(n+3/2)/(n+3/2) against F_max s_max/2 (docs/model.md); tolerance: rtol 1e-10
    assert len(ratios) >= 2
    assert np.allclose(ratios, 2 / (n + 1.5), rtol=1e-8)
    falls = result.falls.dropna(subset=["liftoff_time [s]"])
    k_z = 1.4286 * math.sqrt(0.2) * (soil.k_c + 0.15 * soil.k_phi)  # Eqs. (22-23), m = 0
    closed = k_z * falls["sinkage_max [m]"] ** (n + 1.5) / (n + 1.5)
    assert np.allclose(falls["work_soil [J]"], closed, rtol=1e-8)


def test_rest_sinkage_approaches_static_sinkage_from_above_when_loaded_slowly(simulate):
    # Rigid-plastic soil (docs/model.md) holds the wheel wherever its sinkage stage ended, so the
    # rest sinkage s satisfies F(s) >= W = (m_s + m_us) g, i.e. s >= (W/k_z)^(1/(n+1/2)), with
    # equality only in the quasi-static limit. A light wheel under an overdamped suspension,
    # dropped from zero height, loads the soil slowly: the excess over the static sinkage is
    # then a few percent (it falls as 1/zeta^2: 5.8 %, 1.8 %, 0.5 % for c_s = 300, 600, 1200
    # N s/m, measured; only the cheapest case runs here). Tolerance: 0 <= excess < 8 %.
    soil = get_soil("lete-sand")
    m_s, m_us = 50.0, 0.05
    scenario = Scenario(rover=Rover(m_s, m_us, 200.0, 300.0), wheel=Wheel(0.5, 0.5), soil=soil,
                        drop_height=0.0, gravity=9.81, run=Run(t_end=60.0, max_falls=5))
    result = simulate(scenario)
    assert result.termination == "rest"
    k_z = 1.4286 * math.sqrt(0.5) * (soil.k_c + 0.5 * soil.k_phi)  # Eqs. (22-23), m = 0
    static = ((m_s + m_us) * 9.81 / k_z) ** (1 / (soil.n + 0.5))
    excess = result.falls["sinkage_max [m]"].iloc[-1] / static - 1
    assert 0 <= excess < 0.08


SPECS = ("sweep.toml", "sensitivity.toml", "uq.toml")  # specs of many cases, not scenarios
SCENARIOS = sorted(p for p in EXAMPLES.glob("*.toml") if p.name not in SPECS)


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
@pytest.mark.parametrize("memory", ["reset", "plastic", "wong"])
@pytest.mark.parametrize("law", ["triangular", "triangular-exact", "bekker-arc"])
def test_energy_audit_closes_on_every_example(path, memory, law, simulate):
    from softfall import load_scenario

    scenario = load_scenario(path)
    if memory == "wong" and not scenario.soil.has_wong:
        scenario = modified(scenario, soil={"wong_k0": 1e6, "wong_kuA": 1e9})
    scenario = modified(scenario, options={"memory": memory, "force_law": law})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = simulate(scenario)
    assert result.energy_residual < 1e-8
    assert len(result.falls) >= 2


def test_paper_example_has_five_falls_and_constant_vs_changing_k_z(paper, simulate):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        changing = simulate(paper)
        constant = simulate(modified(paper, options={"soil_change": "none"}))
    assert len(changing.falls) >= 5
    k_z_changing = changing.falls["k_z [N/m^(n+1/2)]"].to_numpy()
    k_z_constant = constant.falls["k_z [N/m^(n+1/2)]"].to_numpy()
    assert np.all(k_z_constant == k_z_constant[0])
    assert np.all(np.diff(k_z_changing) > 0)
    # first fall meets the same untouched soil in both cases: same dissipation
    assert changing.falls["work_soil [J]"].iloc[0] == pytest.approx(
        constant.falls["work_soil [J]"].iloc[0], rel=1e-9)


def test_terminations(simulate):
    assert simulate(_scenario(run=Run(t_end=0.2, max_falls=50))).termination == "t_end"
    result = simulate(_scenario(run=Run(t_end=5.0, max_falls=2)))
    assert result.termination == "max_falls" and len(result.falls) == 2
    assert simulate(_scenario(run=Run(t_end=20.0, max_falls=100))).termination == "rest"


def test_plastic_landing_loses_the_wheel_kinetic_energy(simulate):
    result = simulate(_scenario(memory="plastic"))
    later = result.falls.iloc[1:]
    assert len(later) >= 1
    expected = 0.5 * 5.0 * later["wheel_speed_touch [m/s]"] ** 2
    assert np.allclose(later["impact_loss [J]"], expected, rtol=1e-14)
    # sinkage from the original surface never decreases between falls
    assert np.all(np.diff(result.falls["sinkage_max [m]"]) >= -1e-12)


def test_reset_digs_deeper_every_fall_and_history_memories_do_not(simulate):
    reset = simulate(_scenario(memory="reset")).falls
    assert np.all(np.diff(reset["rut_depth [m]"].dropna()) > 0)
    wong = simulate(_scenario(memory="wong"))
    rut = wong.falls["rut_depth [m]"].dropna()
    # Wong's soil rebounds: the wheel leaves above its deepest point
    assert np.all(rut < wong.falls["sinkage_max [m]"].iloc[: len(rut)])
    assert wong.energy_residual < 1e-8


def test_wong_rebound_is_the_elastic_part(simulate):
    result = simulate(_scenario(memory="wong"))
    first = result.falls.iloc[0]
    z_a = first["sinkage_max [m]"]
    p_a = (LINEAR_SOIL.k_c / 0.15 + LINEAR_SOIL.k_phi) * z_a**0.5
    k_a = LINEAR_SOIL.wong_k0 + LINEAR_SOIL.wong_kuA * z_a
    assert first["rut_depth [m]"] == pytest.approx(z_a - p_a / k_a, rel=1e-9)


def test_wide_contact_warns_or_refuses(simulate):
    deep = Soil(name="soft", n=1.0, k_c=0.0, k_phi=5.0e5, cohesion=100.0)
    with pytest.warns(ContactAngleWarning, match="45 deg"):
        result = simulate(_scenario(deep, run=Run(t_end=0.3, max_falls=1)))
    assert any("45 deg" in w for w in result.warnings)
    with pytest.raises(SoftfallInputError, match="45 deg"):
        simulate(_scenario(deep, wide_contact="error", run=Run(t_end=0.3, max_falls=1)))
    # bekker-arc holds past 45 degrees: no warning
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        simulate(_scenario(deep, force_law="bekker-arc", run=Run(t_end=0.3, max_falls=1)))


def test_sinking_past_the_radius_is_a_clear_error(simulate):
    very_soft = Soil(name="mud", n=1.0, k_c=0.0, k_phi=5.0e3, cohesion=100.0)
    with pytest.raises(SinkageBeyondRadiusError, match="radius"):
        simulate(_scenario(very_soft, force_law="bekker-arc"))


def test_stages_follow_the_model(simulate):
    result = simulate(_scenario())
    series = result.timeseries
    first = series[series["fall"] == 1]
    stages = list(dict.fromkeys(first["stage"]))
    assert stages == ["sinkage", "dwell", "pull-out"]
    dwell = first[first["stage"] == "dwell"]
    assert np.all(dwell["v_us [m/s]"] == 0.0)
    assert np.all(series.loc[series["stage"] == "pull-out", "soil_force [N]"] == 0.0)
