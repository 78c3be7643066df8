"""The fast engine against the reference engine, the batch API and the sweep command."""

import warnings
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from click.testing import CliRunner

from softfall import Options, Rover, Run, Scenario, Soil, Wheel, load_scenario, simulate
from softfall.batch import simulate_many
from softfall.cli import main
from softfall.errors import SoftfallInputError

from helpers import EXAMPLES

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
            run=Run(t_end=2.0, max_falls=8, rtol=1e-10))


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
    # Tolerance 1e-6 at rtol 1e-10 (the default). At rtol 1e-9 long chains of Wong's elastic
    # bounces drift by up to ~2e-6 in the reference engine itself (measured against rtol 1e-13).
    compared = refused = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for scenario in random_scenarios(200, seed=7):
            try:
                reference = simulate(scenario)
            except SoftfallInputError:
                with pytest.raises(SoftfallInputError):
                    simulate(scenario, engine="fast")
                refused += 1
                continue
            fast = simulate(scenario, engine="fast")
            assert len(fast.falls) == len(reference.falls), scenario
            assert fast.termination == reference.termination, scenario
            assert disagreement(reference, fast) < 1e-6, scenario
            assert fast.energy_residual < 1e-8
            compared += 1
    assert compared >= 150


def test_fast_engine_returns_the_same_result_object(paper):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fast, reference = simulate(paper, engine="fast"), simulate(paper)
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
    assert dataset.sizes["case"] == 4 * 2 * 3 and "sinkage_max" in dataset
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
