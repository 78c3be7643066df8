"""Plate-sinkage fits: recovery on synthetic data, coverage, identifiability, bad input."""

from dataclasses import replace

import numpy as np
import pytest
from click.testing import CliRunner

from softfall import get_soil, load_scenario, simulate
from softfall.cli import main
from softfall.errors import SoftfallInputError
from softfall.fit import (
    fit_bekker,
    fit_bekker_two_plate,
    fit_reece,
    fit_upadhyaya,
    fit_wong,
    read_plate_tests,
    synthetic_plate_tests,
)

from helpers import EXAMPLES

TABLE_1 = ("dry-sand", "lete-sand", "loam", "clay", "heavy-clay")
BEKKER = ("k_c", "k_phi", "n")


@pytest.mark.parametrize("name", TABLE_1)
def test_noise_free_two_plate_and_least_squares_agree_and_recover(name):
    soil = get_soil(name)
    table = read_plate_tests(synthetic_plate_tests(soil, noise=0.0))
    two_plate, least = fit_bekker_two_plate(table), fit_bekker(table)
    for key in BEKKER:
        truth = getattr(soil, key)
        # k_c can be small next to b k_phi: compare it on the scale of k_c + b k_phi
        scale = abs(soil.k_c) + 0.05 * soil.k_phi if key == "k_c" else abs(truth)
        assert abs(two_plate.values[key] - least.values[key]) <= 1e-8 * scale
        assert abs(least.values[key] - truth) <= 1e-8 * scale


@pytest.mark.parametrize("name", TABLE_1)
def test_confidence_intervals_cover_the_truth_in_most_seeds(name):
    # 95 % intervals from the Jacobian, 3 % lognormal noise, 60 seeds: expect ~57 hits each;
    # require 48 (a binomial tail far below 1e-6 if the intervals were right).
    soil = get_soil(name)
    hits = dict.fromkeys(BEKKER, 0)
    for seed in range(60):
        fit = fit_bekker(read_plate_tests(synthetic_plate_tests(soil, noise=0.03, seed=seed)))
        for key in BEKKER:
            low, high = fit.interval(key)
            hits[key] += low <= getattr(soil, key) <= high
    assert min(hits.values()) >= 48, hits


def test_identifiability_warning_fires_for_close_plates_only():
    soil = get_soil("lete-sand")
    close = fit_bekker(read_plate_tests(synthetic_plate_tests(soil, (0.1, 0.11), seed=1)))
    apart = fit_bekker(read_plate_tests(synthetic_plate_tests(soil, (0.1, 0.3), seed=1)))
    assert any("poorly identified" in w for w in close.warnings)
    assert not apart.warnings


def test_upadhyaya_and_reece_follow_eq_5():
    soil = get_soil("loam")
    table = read_plate_tests(synthetic_plate_tests(soil, noise=0.0))
    upadhyaya = fit_upadhyaya(table)
    # With two plates, Upadhyaya's two constants match both plates' moduli exactly (Eq. 5 at
    # each width), so the noise-free readings are reproduced to rounding.
    assert upadhyaya.r_squared > 1 - 1e-10
    reece = fit_reece(table, cohesion=691.0, unit_weight=15000.0)
    assert reece.values["k_c_prime"] == pytest.approx(upadhyaya.values["k_1"] / 691.0)
    assert reece.values["k_phi_prime"] == pytest.approx(upadhyaya.values["k_2"] / 15000.0)


def test_wong_moduli_recovered_and_kept_physical():
    soil = replace(get_soil("lete-sand"), wong_k0=1e6, wong_kuA=5e9)
    data = synthetic_plate_tests(soil, noise=0.0, unload_at=(0.015, 0.03))
    fit = fit_wong(read_plate_tests(data))
    assert fit.values["k_0"] == pytest.approx(1e6, rel=1e-6)
    assert fit.values["k_uA"] == pytest.approx(5e9, rel=1e-8)
    # data whose unconstrained line would give k_0 < 0: the bound keeps k_A > 0
    steep = synthetic_plate_tests(replace(soil, wong_k0=0.0, wong_kuA=5e9), noise=0.0,
                                  unload_at=(0.015, 0.03))
    unloading = steep["branch"] == "unloading"
    steep.loc[unloading & (steep["cycle"] == 1), "pressure [Pa]"] *= 0.5
    bounded = fit_wong(read_plate_tests(steep))
    assert bounded.values["k_0"] >= 0 and bounded.values["k_uA"] > 0


def test_bad_plate_data_is_refused_clearly(tmp_path):
    soil = get_soil("clay")
    data = synthetic_plate_tests(soil, noise=0.0)
    with pytest.raises(SoftfallInputError, match="missing column 'pressure"):
        read_plate_tests(data.drop(columns=["pressure [Pa]"]))
    with pytest.raises(SoftfallInputError, match="two or more sizes"):
        fit_bekker(read_plate_tests(data[data["plate_size [m]"] == 0.05]))
    shuffled = data.copy()
    shuffled.loc[[0, 1], "sinkage [m]"] = shuffled.loc[[1, 0], "sinkage [m]"].to_numpy()
    with pytest.raises(SoftfallInputError, match="non-monotonic"):
        read_plate_tests(shuffled)
    with pytest.raises(SoftfallInputError, match="unit 'psi' is not allowed"):
        read_plate_tests(data.rename(columns={"pressure [Pa]": "pressure [psi]"}))
    path = tmp_path / "bad.csv"
    data.drop(columns=["sinkage [m]"]).to_csv(path, index=False)
    result = CliRunner().invoke(main, ["fit", str(path), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2 and "missing column 'sinkage" in result.output


def test_fit_command_writes_a_soil_set_that_runs(tmp_path):
    out = tmp_path / "fit"
    result = CliRunner().invoke(main, ["fit", str(EXAMPLES / "bevameter.csv"), "--model", "all",
                                       "--cohesion", "1300", "--unit-weight", "15700",
                                       "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert (out / "fit.png").read_bytes()[:4] == b"\x89PNG"
    assert "k_phi" in (out / "summary.csv").read_text()
    scenario = (EXAMPLES / "paper.toml").read_text()
    soil_section = scenario[scenario.index("[soil]"):scenario.index("[drop]")]
    scenario = scenario.replace(soil_section, f'[soil]\nfile = "{out / "soil.toml"}"\n\n')
    scenario = scenario.replace('soil_change = "density-law"', 'soil_change = "none"')
    path = tmp_path / "fitted.toml"
    path.write_text(scenario)
    fitted = simulate(load_scenario(path))
    assert len(fitted.falls) >= 2 and fitted.energy_residual < 1e-8
    assert np.isclose(load_scenario(path).soil.k_phi, 5.3e6, rtol=0.05)


def test_wong_bootstrap_intervals_cover_the_truth():
    # 3 % noise, two unloadings per plate; bootstrap 95 % intervals: expect ~38 of 40 hits,
    # require 32.
    soil = replace(get_soil("lete-sand"), wong_k0=1e6, wong_kuA=5e9)
    hits = {"k_0": 0, "k_uA": 0}
    for seed in range(40):
        fit = fit_wong(read_plate_tests(synthetic_plate_tests(soil, noise=0.03, seed=seed,
                                                              unload_at=(0.02, 0.035))))
        for key, truth in (("k_0", 1e6), ("k_uA", 5e9)):
            low, high = fit.interval(key)
            hits[key] += low <= truth <= high
    assert min(hits.values()) >= 32, hits


def test_fit_all_without_cohesion_skips_reece_and_says_so(tmp_path):
    result = CliRunner().invoke(main, ["fit", str(EXAMPLES / "bevameter.csv"), "--model", "all",
                                       "--out", str(tmp_path / "fit")])
    assert result.exit_code == 0, result.output
    assert "Reece's form skipped" in result.output
    assert "wong_k0" in (tmp_path / "fit" / "soil.toml").read_text()
