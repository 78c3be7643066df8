"""``softfall sensitivity`` and ``softfall uq`` end to end, as a user runs them: real files, the
real engine, the Zarr store read back, a real 2-process Dask cluster; and every bad spec field
refused in one line."""

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from click.testing import CliRunner

from softfall import load_scenario
from softfall.batch import simulate_many
from softfall.cli import main

from helpers import EXAMPLES

DRY_SAND = str(EXAMPLES / "dry-sand.toml")
SPEC = f"""scenario = "{DRY_SAND}"
samples = 16
seed = 3
[inputs]
"drop_height [cm]" = {{ distribution = "uniform", low = 5, high = 30 }}
"k_phi [kN/m^(n+2)]" = {{ distribution = "lognormal", median = 1528.4, sigma = 0.3 }}
"suspension_damping [N s/m]" = {{ distribution = "triangular", low = 50, mode = 100, high = 400 }}
"""
SENSITIVITY_FILES = ("indices.csv", "convergence.csv", "summary.csv", "indices.png",
                     "scatter.png")


def invoke(*arguments):
    return CliRunner().invoke(main, [str(a) for a in arguments])


# dask's scheduler warns, and leaks the socket it tried, when another cluster on this machine
# holds its HTTP port 8787 (a shared machine; not in CI)
@pytest.mark.filterwarnings("ignore:Port 8787 is already in use")
@pytest.mark.filterwarnings("ignore:unclosed <socket.socket:ResourceWarning")
@pytest.mark.filterwarnings(
    "ignore:Exception ignored in. <socket.socket:pytest.PytestUnraisableExceptionWarning")
def test_sensitivity_writes_its_set_and_store_the_same_on_threads_and_a_cluster(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    done = invoke("sensitivity", spec, "--out", tmp_path / "threads")
    assert done.exit_code == 0, done.output
    for name in SENSITIVITY_FILES:
        assert (tmp_path / "threads" / name).stat().st_size > 0, name
    indices = pd.read_csv(tmp_path / "threads" / "indices.csv")
    assert set(indices["index"]) == {"S1", "ST", "S2"}
    assert set(indices["input"]) == {"drop_height", "k_phi", "suspension_damping"}
    store = xr.open_zarr(tmp_path / "threads" / "samples.zarr")
    assert store.sizes["case"] == 16 * (2 * 3 + 2)
    heights = store["input_drop_height"].to_numpy()
    assert heights.min() >= 0.05 and heights.max() <= 0.3  # [cm] converted to SI
    # the store's outputs are the engine's: three cases rerun alone by simulate_many
    picked = [0, 57, 127]
    cases = pd.DataFrame({name: store[f"input_{name}"].to_numpy()[picked]
                          for name in ("drop_height", "k_phi", "suspension_damping")})
    alone = simulate_many(load_scenario(DRY_SAND), cases)
    np.testing.assert_array_equal(store["sinkage_max_first"].to_numpy()[picked],
                                  alone["sinkage_max"].isel(fall=0).to_numpy())
    np.testing.assert_array_equal(store["falls"].to_numpy()[picked], alone["falls"].to_numpy())
    cluster = invoke("sensitivity", spec, "--out", tmp_path / "cluster", "--scheduler",
                     "local:2")
    assert cluster.exit_code == 0, cluster.output
    for name in ("indices.csv", "convergence.csv", "summary.csv"):
        assert ((tmp_path / "cluster" / name).read_bytes()
                == (tmp_path / "threads" / name).read_bytes()), name
    again = invoke("sensitivity", spec, "--out", tmp_path / "threads")
    assert again.exit_code == 2 and "refusing to overwrite" in again.stderr


def test_uq_samples_the_fitted_soil_with_its_correlations(tmp_path):
    fitted = invoke("fit", EXAMPLES / "bevameter.csv", "--out", tmp_path / "fit-out")
    assert fitted.exit_code == 0, fitted.output
    covariance = pd.read_csv(tmp_path / "fit-out" / "soil-covariance.csv", index_col=0)
    spec = tmp_path / "uq.toml"
    spec.write_text(f"""scenario = "{EXAMPLES / 'fit' / 'scenario.toml'}"
method = "qmc"
samples = 512
soil = {{ fit = "fit-out/soil.toml" }}
[inputs]
"drop_height [m]" = {{ distribution = "uniform", low = 0.05, high = 0.3 }}
[exceed]
"sinkage_max_first [mm]" = 16
""".replace(str(EXAMPLES / "fit" / "scenario.toml"), _scenario_on(tmp_path)))
    done = invoke("uq", spec, "--out", tmp_path / "u")
    assert done.exit_code == 0, done.output
    store = xr.open_zarr(tmp_path / "u" / "samples.zarr")
    k_c, k_phi, n = (store[f"input_{name}"].to_numpy() for name in ("k_c", "k_phi", "n"))
    # The sample's means and correlations are the fit's: means within 4 standard errors of a
    # 512-case mean, correlations within 0.1 (their sampling error is ~ (1 - rho^2)/sqrt(512)).
    for name, values in (("k_c", k_c), ("k_phi", k_phi), ("n", n)):
        sd = np.sqrt(covariance.loc[name, name])
        assert abs(values.mean() - covariance.loc[name, "value"]) < 4 * sd / np.sqrt(512), name
        assert values.std() == pytest.approx(sd, rel=0.1), name
    for first, second, values in (("k_c", "k_phi", (k_c, k_phi)), ("k_c", "n", (k_c, n))):
        expected = covariance.loc[first, second] / np.sqrt(
            covariance.loc[first, first] * covariance.loc[second, second])
        assert np.corrcoef(*values)[0, 1] == pytest.approx(expected, abs=0.1), (first, second)
    exceed = pd.read_csv(tmp_path / "u" / "exceedance.csv").iloc[0]
    sinkage = store["sinkage_max_first"].to_numpy()
    assert exceed["exceeding"] == int((sinkage > 0.016).sum()) and exceed["cases"] == 512
    assert exceed["low"] <= exceed["probability"] <= exceed["high"]
    statistics = pd.read_csv(tmp_path / "u" / "statistics.csv").set_index("output")
    assert statistics.loc["sinkage_max_first", "p50"] == pytest.approx(np.median(sinkage))
    assert (tmp_path / "u" / "distributions.png").stat().st_size > 0


def _scenario_on(tmp_path):
    """examples/fit/scenario.toml, its soil file pointed at the fit in `tmp_path`."""
    text = (EXAMPLES / "fit" / "scenario.toml").read_text()
    path = tmp_path / "scenario.toml"
    path.write_text(text.replace('file = "../../fit-out/soil.toml"', 'file = "fit-out/soil.toml"'))
    return str(path)


BASE = f'scenario = "{DRY_SAND}"\n'
TWO = ('[inputs]\ndrop_height = { distribution = "uniform", low = 0.05, high = 0.3 }\n'
       'k_phi = { distribution = "uniform", low = 1e6, high = 2e6 }\n')


def inputs(*lines):
    return BASE + "[inputs]\n" + "".join(line + "\n" for line in lines)


#: name -> (command, spec text, text the one line must contain)
BAD_SPECS = {
    "unknown field": ("sensitivity", BASE + "sample = 16\n" + TWO, "unknown field 'sample'"),
    "no scenario": ("sensitivity", TWO, "scenario = None: must be the path"),
    "method unknown": ("sensitivity", BASE + 'method = "fast"\n' + TWO,
                       "method = 'fast': must be one of sobol, morris"),
    "uq method for sensitivity": ("sensitivity", BASE + 'method = "qmc"\n' + TWO,
                                  "must be one of sobol, morris"),
    "samples not a power of 2": ("sensitivity", BASE + "samples = 100\n" + TWO,
                                 "samples = 100: sobol needs a power of 2"),
    "samples fraction": ("uq", BASE + "samples = 2.5\n" + TWO, "samples = 2.5: must be a whole"),
    "input unknown": ("sensitivity", inputs(
        'drop = { distribution = "uniform", low = 0, high = 1 }',
        'k_phi = { distribution = "uniform", low = 1e6, high = 2e6 }'),
        "inputs.drop: unknown input 'drop'"),
    "distribution unknown": ("sensitivity", inputs(
        'drop_height = { distribution = "beta", low = 0, high = 1 }'),
        "inputs.drop_height.distribution = 'beta': must be one of uniform, normal"),
    "parameter missing": ("uq", inputs('n = { distribution = "normal", mean = 1.1 }'),
                          "inputs.n: normal needs mean, sd (sd missing)"),
    "parameter foreign": ("uq", inputs('n = { distribution = "normal", mean = 1.1, sd = 0.1, '
                                       'mode = 1 }'), "inputs.n.mode: not a parameter of normal"),
    "sd negative": ("uq", inputs('n = { distribution = "normal", mean = 1.1, sd = -0.1 }'),
                    "inputs.n.sd = -0.1: must be > 0"),
    "low above high": ("uq", inputs(
        '"drop_height [cm]" = { distribution = "uniform", low = 30, high = 5 }'),
        "inputs.drop_height [cm]: low = 30 is above high = 5"),
    "bound outside the rule": ("uq", inputs(
        'drop_height = { distribution = "uniform", low = -0.1, high = 0.3 }'),
        "inputs.drop_height.low = -0.1: must be >= 0"),
    "mass outside the rule": ("uq", inputs('n = { distribution = "normal", mean = 0.3, sd = 0.2 }'),
                              "of the distribution lies outside n's range"),
    "unit wrong": ("uq", inputs('"drop_height [kg]" = { distribution = "uniform", low = 0, '
                                'high = 1 }'), "unit 'kg' is not allowed here"),
    "parameter text": ("uq", inputs('drop_height = { distribution = "uniform", low = "a", '
                                    'high = 1 }'), "inputs.drop_height.low = 'a': must be a "),
    "one input for sensitivity": ("sensitivity", inputs(
        'drop_height = { distribution = "uniform", low = 0, high = 1 }'),
        "[inputs] needs at least two inputs"),
    "correlation for sensitivity": ("sensitivity", BASE + 'correlation = [["k_phi", '
                                    '"drop_height", 0.5]]\n' + TWO, "uq only: Sobol and Morris"),
    "correlation not positive definite": ("uq", BASE + 'correlation = [["k_phi", "drop_height",'
                                          ' 1.5]]\n' + TWO, "correlation[0][2] = 1.5: must be in"),
    "correlation unknown input": ("uq", BASE + 'correlation = [["n", "drop_height", 0.5]]\n'
                                  + TWO, "correlation[0]: 'n' is not one of the inputs"),
    "variants not a choice": ("sensitivity", BASE + 'variants = { n = [1, 2] }\n' + TWO,
                              "variants.n: not a choice"),
    "variants bad value": ("sensitivity", BASE + 'variants = { soil_change = ["lots"] }\n' + TWO,
                           "variants.soil_change = ['lots']: must be a list of none"),
    "exceed unknown output": ("uq", BASE + 'exceed = { "depth [m]" = 0.1 }\n' + TWO,
                              "exceed.depth [m]: not an output"),
    "exceed wrong unit": ("uq", BASE + 'exceed = { "sinkage_max_first [N]" = 0.1 }\n' + TWO,
                          "unit 'N' is not allowed here"),
    "percentile 100": ("uq", BASE + 'percentiles = [50, 100]\n' + TWO,
                       "percentiles[1] = 100: must be in (0, 100)"),
    "soil fit missing": ("uq", BASE + 'soil = { fit = "nowhere/soil.toml" }\n' + TWO,
                         "soil-covariance.csv': no such file"),
    "levels odd": ("sensitivity", BASE + 'method = "morris"\nlevels = 5\n' + TWO,
                   "levels = 5: must be even"),
    "max_interval zero": ("sensitivity", BASE + "max_interval = 0\n" + TWO,
                          "max_interval = 0: must be in (0, 1]"),
    "distribution a list": ("sensitivity", inputs(
        'drop_height = { distribution = ["uniform"], low = 0, high = 1 }'),
        "inputs.drop_height.distribution = ['uniform']: must be one of"),
    "bounds in the far tail": ("uq", inputs(
        'drop_height = { distribution = "normal", mean = 0.1, sd = 0.01, low = 5.0, '
        'high = 6.0 }'), "has almost none of its mass (below 1e-09) in [5, 6]"),
    "correlation given twice": ("uq", BASE + 'correlation = [["k_phi", "drop_height", 0.5], '
                                '["drop_height", "k_phi", -0.5]]\n' + TWO,
                                "correlation[1]: 'drop_height' and 'k_phi' are correlated twice"),
    "too many cases": ("sensitivity", BASE + "samples = 16777216\n" + TWO
                       + 'n = { distribution = "uniform", low = 0.9, high = 1.2 }\n'
                       + 'suspension_damping = { distribution = "uniform", low = 50, high = 150 }\n'
                       + 'sprung_mass = { distribution = "uniform", low = 30, high = 50 }\n',
                       "sensitivity spec: 2.01e+08 cases; at most 1e+08"),  # 2^24 (2 5 + 2)
    "case beyond the engine": ("sensitivity", inputs(
        'drop_height = { distribution = "uniform", low = 0.05, high = 0.3 }',
        'k_phi = { distribution = "uniform", low = -1e7, high = -9e6 }'), "must be > 0"),
}


@pytest.mark.parametrize("case", BAD_SPECS)
def test_a_bad_spec_is_one_line_exit_2_and_writes_nothing(tmp_path, case):
    command, text, expected = BAD_SPECS[case]
    (tmp_path / "spec.toml").write_text(text)
    done = invoke(command, tmp_path / "spec.toml", "--out", tmp_path / "out")
    lines = done.stderr.strip().splitlines()
    assert done.exit_code == 2, (done.output, done.exception)
    assert len(lines) == 1 and lines[0].startswith("error: "), done.stderr
    assert expected in lines[0], lines[0]
    assert not (tmp_path / "out").exists()


def test_a_stopped_sensitivity_study_resumes_to_the_same_indices(tmp_path):
    from softfall.sensitivity import study_cases
    from softfall.study import read_study
    from softfall.study_outputs import engine_evaluator

    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    whole = invoke("sensitivity", spec, "--out", tmp_path / "whole", "--chunk-cases", "16")
    assert whole.exit_code == 0, whole.output
    # The same study stopped (Ctrl-C) after its first chunks, as the command runs it
    study = read_study(spec, "sensitivity")
    seen = []

    def stop_after_two_chunks(done):
        seen.append(done)
        if done >= 32:
            raise KeyboardInterrupt

    evaluate = engine_evaluator(study.base, store=tmp_path / "stopped" / "samples.zarr",
                                chunk_cases=16, progress=stop_after_two_chunks)
    with pytest.raises(KeyboardInterrupt):
        evaluate(study_cases(study)[1])
    resumed = invoke("sensitivity", spec, "--out", tmp_path / "stopped", "--chunk-cases", "16",
                     "--resume")
    assert resumed.exit_code == 0, resumed.output
    for name in ("indices.csv", "convergence.csv", "summary.csv"):
        assert ((tmp_path / "stopped" / name).read_bytes()
                == (tmp_path / "whole" / name).read_bytes()), name
