"""Plate-sinkage fits against readings computed here by hand from the equations (not by the
package), rectangular and circular plates; coverage, identifiability, bad input."""

from dataclasses import replace

import numpy as np
import pandas as pd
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
from softfall.soils import load_soil_file

from helpers import EXAMPLES

# Table 1 as printed: n, k_c [kN/m^(n+1)], k_phi [kN/m^(n+2)], typed here from the paper.
TABLE_1 = {
    "dry-sand": (1.10, 0.99, 1528.40),
    "lete-sand": (0.79, 102.00, 5301.00),
    "loam": (0.73, 41.60, 2471.00),
    "clay": (0.50, 13.19, 692.00),
    "heavy-clay": (0.13, 12.70, 1555.59),
}
BEKKER = ("k_c", "k_phi", "n")
SINKAGES = np.linspace(0.0025, 0.05, 20)


def bekker_b(size, shape):
    """Bekker's b: a rectangular plate's width, a circular plate's radius (Bekker, 1969)."""
    return size / 2 if shape == "circular" else size


def readings(pressure, plates, sinkages=SINKAGES, noise=0.0, seed=0):
    """Loading readings p = pressure(z, b) of each (size, shape) plate, times lognormal noise of
    relative size `noise`, in the columns of the plate-test format."""
    rng = np.random.default_rng(seed)
    rows = [(size, shape, z, pressure(z, bekker_b(size, shape)) * np.exp(noise * rng.normal()))
            for size, shape in plates for z in sinkages]
    return pd.DataFrame(rows, columns=["plate_size [m]", "plate_shape", "sinkage [m]",
                                       "pressure [Pa]"])


def bekker_readings(n, k_c, k_phi, plates=((0.05, "rectangular"), (0.2, "rectangular")),
                    **noise):
    return readings(lambda z, b: (k_c / b + k_phi) * z**n, plates, **noise)  # Eq. (2)


def close(fitted, truth, scale, tolerance=1e-8):
    return abs(fitted - truth) <= tolerance * scale


@pytest.mark.parametrize("name", TABLE_1)
@pytest.mark.parametrize("plates", [((0.05, "rectangular"), (0.2, "rectangular")),
                                    ((0.1, "circular"), (0.4, "circular")),
                                    ((0.05, "rectangular"), (0.3, "circular"))],
                         ids=["rectangular", "circular", "mixed"])
def test_bekker_fits_recover_hand_readings(name, plates):
    # noise-free readings: both methods recover Table 1's values to the solver's tolerance
    # (1e-8; k_c on the scale of k_c + b k_phi, as it can be small next to b k_phi)
    n, k_c, k_phi = TABLE_1[name]
    table = read_plate_tests(bekker_readings(n, k_c * 1e3, k_phi * 1e3, plates))
    truth = {"k_c": k_c * 1e3, "k_phi": k_phi * 1e3, "n": n}
    for fit in (fit_bekker_two_plate(table), fit_bekker(table)):
        for key in BEKKER:
            scale = abs(truth["k_c"]) + 0.05 * truth["k_phi"] if key == "k_c" else truth[key]
            assert close(fit.values[key], truth[key], scale), (fit.model, key)


def test_a_circular_plate_is_not_a_rectangular_one_of_its_diameter():
    # the same readings declared rectangular give other moduli: the shape enters through b
    data = bekker_readings(0.8, 2e4, 3e6, ((0.1, "circular"), (0.4, "circular")))
    as_circular = fit_bekker(read_plate_tests(data)).values["k_c"]
    as_rectangular = fit_bekker(read_plate_tests(data.assign(plate_shape="rectangular")))
    assert as_circular == pytest.approx(2e4, rel=1e-8)
    assert as_rectangular.values["k_c"] == pytest.approx(4e4, rel=1e-8)  # k_c/(d/2) = 2 k_c/d


@pytest.mark.parametrize("shape", ["rectangular", "circular"])
def test_upadhyaya_and_reece_fits_recover_hand_readings(shape):
    # Eq. (3) p = (k_1 + b k_2)(z/b)^n, and Eq. (4) p = (c k'_c + gamma b k'_phi)(z/b)^n,
    # which Bekker's form cannot match exactly at n != 1: noise-free recovery to 1e-7
    k_1, k_2, n = 3.0e3, 2.0e5, 0.9
    plates = ((0.05, shape), (0.25, shape))
    data = readings(lambda z, b: (k_1 + b * k_2) * (z / b) ** n, plates)
    upadhyaya = fit_upadhyaya(read_plate_tests(data))
    assert upadhyaya.values["k_1"] == pytest.approx(k_1, rel=1e-7)
    assert upadhyaya.values["k_2"] == pytest.approx(k_2, rel=1e-7)
    assert upadhyaya.values["n"] == pytest.approx(n, rel=1e-7)
    cohesion, unit_weight, k_c_prime, k_phi_prime = 800.0, 15_000.0, 4.0, 12.0
    data = readings(lambda z, b: (cohesion * k_c_prime + unit_weight * b * k_phi_prime)
                    * (z / b) ** n, plates)
    reece = fit_reece(read_plate_tests(data), cohesion=cohesion, unit_weight=unit_weight)
    assert reece.values["k_c_prime"] == pytest.approx(k_c_prime, rel=1e-7)
    assert reece.values["k_phi_prime"] == pytest.approx(k_phi_prime, rel=1e-7)


@pytest.mark.parametrize("name", TABLE_1)
def test_confidence_intervals_cover_the_truth_in_most_seeds(name):
    # 95 % intervals from the Jacobian, 3 % lognormal noise, 60 seeds: expect ~57 hits each;
    # require 48 (a binomial tail far below 1e-6 if the intervals were right).
    n, k_c, k_phi = TABLE_1[name]
    truth = {"k_c": k_c * 1e3, "k_phi": k_phi * 1e3, "n": n}
    hits = dict.fromkeys(BEKKER, 0)
    for seed in range(60):
        data = bekker_readings(n, truth["k_c"], truth["k_phi"], noise=0.03, seed=seed)
        fit = fit_bekker(read_plate_tests(data))
        for key in BEKKER:
            low, high = fit.interval(key)
            hits[key] += low <= truth[key] <= high
    assert min(hits.values()) >= 48, hits


def test_identifiability_warning_fires_for_close_plates_only():
    n, k_c, k_phi = TABLE_1["lete-sand"]
    close_plates = ((0.1, "rectangular"), (0.11, "rectangular"))
    apart = ((0.1, "rectangular"), (0.3, "rectangular"))
    near = fit_bekker(read_plate_tests(bekker_readings(n, k_c * 1e3, k_phi * 1e3, close_plates,
                                                       noise=0.03, seed=1)))
    far = fit_bekker(read_plate_tests(bekker_readings(n, k_c * 1e3, k_phi * 1e3, apart,
                                                      noise=0.03, seed=1)))
    assert any("poorly identified" in w for w in near.warnings)
    assert not far.warnings


def wong_readings(n, k_c, k_phi, k_0, k_ua, unload_at=(0.015, 0.03), sizes=(0.05, 0.2),
                  noise=0.0, seed=0):
    """Loading along Eq. (2); at each z_A of `unload_at`, unloading along Eq. (7)'s line of
    slope k_A = k_0 + k_uA z_A (Eq. 8) to zero pressure; then loading on from z_A."""
    rng = np.random.default_rng(seed)
    rows = []
    for b in sizes:
        start = 0.0
        for cycle, z_a in enumerate([*unload_at, 0.05], start=1):
            for z in np.linspace(start, z_a, 11)[1:]:
                rows.append((b, z, (k_c / b + k_phi) * z**n, "loading", cycle))
            if z_a < 0.05:
                p_a, k_a = (k_c / b + k_phi) * z_a**n, k_0 + k_ua * z_a
                for z in np.linspace(z_a, z_a - p_a / k_a, 8)[1:-1]:
                    rows.append((b, z, p_a - k_a * (z_a - z), "unloading", cycle))
            start = z_a
    frame = pd.DataFrame(rows, columns=["plate_size [m]", "sinkage [m]", "pressure [Pa]",
                                        "branch", "cycle"])
    frame["pressure [Pa]"] *= np.exp(noise * rng.normal(size=len(frame)))
    return frame


def test_wong_moduli_recovered_and_kept_physical():
    n, k_c, k_phi = TABLE_1["lete-sand"]
    fit = fit_wong(read_plate_tests(wong_readings(n, k_c * 1e3, k_phi * 1e3, 1e6, 5e9)))
    assert fit.values["k_0"] == pytest.approx(1e6, rel=1e-6)
    assert fit.values["k_uA"] == pytest.approx(5e9, rel=1e-8)
    # data whose unconstrained line would give k_0 < 0: the bound keeps k_A > 0
    steep = wong_readings(n, k_c * 1e3, k_phi * 1e3, 0.0, 5e9)
    unloading = steep["branch"] == "unloading"
    steep.loc[unloading & (steep["cycle"] == 1), "pressure [Pa]"] *= 0.5
    bounded = fit_wong(read_plate_tests(steep))
    assert bounded.values["k_0"] >= 0 and bounded.values["k_uA"] > 0


def test_wong_bootstrap_intervals_cover_the_truth():
    # 3 % noise, two unloadings per plate; bootstrap 95 % intervals: expect ~38 of 40 hits,
    # require 32.
    n, k_c, k_phi = TABLE_1["lete-sand"]
    hits = {"k_0": 0, "k_uA": 0}
    for seed in range(40):
        data = wong_readings(n, k_c * 1e3, k_phi * 1e3, 1e6, 5e9, unload_at=(0.02, 0.035),
                             noise=0.03, seed=seed)
        fit = fit_wong(read_plate_tests(data))
        for key, truth in (("k_0", 1e6), ("k_uA", 5e9)):
            low, high = fit.interval(key)
            hits[key] += low <= truth <= high
    assert min(hits.values()) >= 32, hits


@pytest.mark.parametrize("shape", ["rectangular", "circular"])
def test_synthetic_readings_follow_the_equations(shape):
    # `softfall synth-bevameter`'s readings, noise-free, against Eqs. (2, 7-8) by hand
    soil = replace(get_soil("lete-sand"), wong_k0=1e6, wong_kuA=5e9)
    data = synthetic_plate_tests(soil, (0.1, 0.3), shape, noise=0.0, unload_at=(0.02,))
    n, k_c, k_phi = TABLE_1["lete-sand"]
    b = np.where(data["plate_shape"] == "circular", data["plate_size [m]"] / 2,
                 data["plate_size [m]"])
    z = data["sinkage [m]"].to_numpy()
    virgin = (k_c * 1e3 / b + k_phi * 1e3) * z**n
    line = (k_c * 1e3 / b + k_phi * 1e3) * 0.02**n - (1e6 + 5e9 * 0.02) * (0.02 - z)
    expected = np.where(data["branch"] == "unloading", line, virgin)
    assert (data["branch"] == "unloading").sum() > 10
    np.testing.assert_allclose(data["pressure [Pa]"], expected, rtol=1e-12)


def test_bad_plate_data_is_refused_clearly(tmp_path):
    n, k_c, k_phi = TABLE_1["clay"]
    data = bekker_readings(n, k_c * 1e3, k_phi * 1e3)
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


def test_fit_all_without_cohesion_skips_reece_and_says_so(tmp_path):
    result = CliRunner().invoke(main, ["fit", str(EXAMPLES / "bevameter.csv"), "--model", "all",
                                       "--out", str(tmp_path / "fit")])
    assert result.exit_code == 0, result.output
    assert "Reece's form skipped" in result.output
    assert "wong_k0" in (tmp_path / "fit" / "soil.toml").read_text()


# --- data at the edges: refused in one line, or fitted into a soil file softfall reads --------


def fit_file(path, *options):
    """`softfall fit` on the CSV `path`, its outputs beside it in fit-out."""
    return CliRunner().invoke(main, ["fit", str(path), "--out", str(path.parent / "fit-out"),
                                     *options])


def refused_in_one_line(result, expected):
    assert result.exit_code == 2, (result.output, result.exception)
    assert result.stderr.strip().splitlines() == [result.stderr.strip()], result.stderr
    assert expected in result.stderr, result.stderr


Z = (0.001, 0.002, 0.003)
EDGE_READINGS = {  # name: (size [m], sinkage [m], pressure [Pa]) readings, refusal or None
    "pressures near float's largest": (
        [(0.05, 0.001, 1e308), (0.05, 0.002, 1.5e308), (0.2, 0.001, 1e308),
         (0.2, 0.002, 1.7e308)], "column 'pressure [Pa]'[0] = 1e+308: must be in [0, 1e+09]"),
    "flat pressure": ([(b, z, 3e4) for b in (0.05, 0.2) for z in Z],
                      "pressure is the same at every loading sinkage of each plate"),
    "pressure falling with sinkage": ([(b, z, 10 / z) for b in (0.05, 0.2) for z in Z],
                                      "Bekker's n fitted to these readings is -1; a soil set's "
                                      "n must be in (0, 4]"),
    "pressure rising as z^6": ([(b, z, 1e20 * z**6) for b in (0.05, 0.2) for z in Z],
                               "Bekker's n fitted to these readings is 6"),
    "tiny pressures": ([(b, z, 1e-300 * b * (1 + 1e3 * z)) for b in (0.05, 0.2) for z in Z],
                       "too large or too small for floating point"),
    "tiny sinkages": ([(b, 1e-300 * z, 1e4 * (1 + 1e3 * z)) for b in (0.05, 0.2) for z in Z],
                      "too large or too small for floating point"),
    "plates alike, no noise": ([(b, z, 1e6 * z**0.8) for b in (0.05, 0.2) for z in Z], None),
    "two readings a plate, no noise": ([(b, z, 1e4 / b * (1e3 * z)**0.8) for b in (0.05, 0.2)
                                        for z in Z[:2]], None),
}


@pytest.mark.parametrize("name", EDGE_READINGS)
def test_edge_readings_are_refused_in_one_line_or_give_a_soil_file_softfall_reads(tmp_path,
                                                                                  name):
    # (pytest turns a warning into an error: no RuntimeWarning may leak on the way)
    rows, refusal = EDGE_READINGS[name]
    path = tmp_path / "data.csv"
    pd.DataFrame(rows, columns=["plate_size [m]", "sinkage [m]", "pressure [Pa]"]).to_csv(
        path, index=False)
    result = fit_file(path)
    if refusal:
        refused_in_one_line(result, refusal)
        assert not (tmp_path / "fit-out").exists()
    else:
        assert result.exit_code == 0, (result.output, result.exception)
        listed = CliRunner().invoke(main, ["soils", "--file", str(tmp_path / "fit-out"
                                                                  / "soil.toml")])
        assert listed.exit_code == 0, listed.output


@pytest.mark.parametrize("name", ['we"ird\\.csv', "new\nline.csv", "[x] 'y'.csv"])
def test_the_soil_file_quotes_the_data_file_name_as_toml_needs(tmp_path, name):
    path = tmp_path / name
    path.write_text((EXAMPLES / "bevameter.csv").read_text())
    assert fit_file(path).exit_code == 0
    soil = load_soil_file(tmp_path / "fit-out" / "soil.toml")["fitted"]
    assert soil.source == f"fitted by softfall fit from {name}"


@pytest.mark.parametrize("rows, refusal", [
    ([(0.05, 0.001, 3e4)], "each plate needs two or more loading readings"),
    ([(0.05, z, 1e6 * z) for z in Z], "needs plates of two or more sizes"),
], ids=["one reading", "one plate"])
def test_data_that_cannot_be_fitted_are_refused_before_any_note(tmp_path, rows, refusal):
    path = tmp_path / "data.csv"
    pd.DataFrame(rows, columns=["plate_size [m]", "sinkage [m]", "pressure [Pa]"]).to_csv(
        path, index=False)
    refused_in_one_line(fit_file(path, "--model", "all"), refusal)


def test_wong_fits_branches_of_two_readings(tmp_path):
    # a bootstrap draw of a two-reading branch can pick one reading twice (no slope): it is
    # drawn again, not passed to polyfit (whose RankWarning pytest makes an error)
    n, k_c, k_phi = TABLE_1["lete-sand"]
    data = wong_readings(n, k_c * 1e3, k_phi * 1e3, 1e6, 5e9)
    unloading = data[data["branch"] == "unloading"].groupby(["plate_size [m]", "cycle"]).head(2)
    data = pd.concat([data[data["branch"] == "loading"], unloading]).sort_index()
    fit = fit_wong(read_plate_tests(data))
    assert fit.values["k_0"] == pytest.approx(1e6, rel=1e-6)
    assert fit.values["k_uA"] == pytest.approx(5e9, rel=1e-8)
