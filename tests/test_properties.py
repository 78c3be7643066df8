"""Physical behaviour over random scenarios (hypothesis): signs, order in time, no energy made."""

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from softfall import Options, Rover, Run, Scenario, Soil, Wheel, simulate
from softfall.errors import SinkageBeyondRadiusError
from softfall.simulate import ENGINES, LOAD_TOLERANCE

scenarios = st.builds(
    lambda m_s, m_us, k_s, zeta, h, g, n, k_phi, law, memory: Scenario(
        rover=Rover(m_s, m_us, k_s, 2 * zeta * (k_s * m_s) ** 0.5),
        wheel=Wheel(0.2, 0.15),
        soil=Soil(name="random", n=n, k_c=1e3, k_phi=k_phi * 0.05 ** (1.0 - n), cohesion=500.0,
                  wong_k0=1e6, wong_kuA=1e9),
        drop_height=h, gravity=g, options=Options(force_law=law, memory=memory),
        run=Run(t_end=1.0, max_falls=8, rtol=1e-9)),
    m_s=st.floats(5.0, 200.0), m_us=st.floats(1.0, 30.0), k_s=st.floats(5e3, 1e5),
    zeta=st.floats(0.0, 0.5), h=st.floats(0.0, 0.5), g=st.sampled_from([9.81, 3.71, 1.62]),
    n=st.floats(0.2, 1.4), k_phi=st.floats(1e6, 2e7),
    law=st.sampled_from(["triangular", "triangular-exact", "bekker-arc"]),
    memory=st.sampled_from(["reset", "plastic", "wong"]),
)


@pytest.mark.parametrize("engine", ENGINES)
@settings(max_examples=100, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(scenarios)
def test_physical_behaviour(engine, scenario):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            result = simulate(scenario, engine=engine)
        except SinkageBeyondRadiusError:
            return  # a clean refusal is a valid outcome for a drop too hard for the wheel
    series, energy, falls = result.timeseries, result.energy, result.falls
    # The audit's error is the integration error accumulated over the run: a small multiple of
    # rtol (1e-9 here). 100 rtol leaves room for long chains of elastic bounces.
    allowed = 100 * scenario.run.rtol
    scale = energy[["kinetic [J]", "spring [J]", "gravity [J]", "soil_work [J]"]].abs().max().max()
    tolerance = allowed * scale

    assert (series["sinkage [m]"] >= 0).all()
    sinking = series["stage"].isin(["sinkage", "elastic"])
    assert (series.loc[sinking, "soil_force [N]"] >= -tolerance).all()
    # in dwell the reaction may dip to the lift-off threshold, -LOAD_TOLERANCE times the weight
    weight = (scenario.rover.sprung_mass + scenario.rover.unsprung_mass) * scenario.gravity
    dwell = series["stage"] == "dwell"
    assert (series.loc[dwell, "soil_force [N]"] >= -LOAD_TOLERANCE * weight - tolerance).all()
    assert (series.loc[series["stage"] == "pull-out", "soil_force [N]"] == 0).all()

    assert np.all(np.diff(series["time [s]"]) >= 0)
    assert np.all(np.diff(falls["touch_time [s]"]) > 0)
    assert (falls["sinkage_max_time [s]"] >= falls["touch_time [s]"]).all()
    lifted = falls.dropna(subset=["liftoff_time [s]"])
    assert (lifted["liftoff_time [s]"] >= lifted["sinkage_max_time [s]"]).all()
    assert (lifted["liftoff_time [s]"].iloc[:-1].to_numpy()
            < falls["touch_time [s]"].iloc[1:len(lifted)].to_numpy()).all()

    # energy is never created: the mechanical energy never exceeds that at first contact,
    # the damper and impacts only take, the soil never gives back more than it was given
    mechanical = energy["kinetic [J]"] + energy["spring [J]"] + energy["gravity [J]"]
    assert (mechanical <= mechanical.iloc[0] + tolerance).all()
    assert np.all(np.diff(energy["damper_work [J]"]) >= -tolerance)
    assert np.all(np.diff(energy["impact_loss [J]"]) >= 0)
    assert (energy["soil_work [J]"] >= -tolerance).all()
    assert result.energy_residual < allowed
