"""Sensitivity studies: SALib's estimators through softfall's plumbing (sampling, the inverse
CDFs, evaluation, analysis, indices.csv) on the Ishigami function, whose indices are known in
closed form; and on softfall cases whose answer is known before running them."""

import math

import numpy as np
import pandas as pd
import pytest

from softfall.sensitivity import run_sensitivity, write_sensitivity
from softfall.study import Marginal, Study
from softfall.study_outputs import engine_evaluator

from helpers import EXAMPLES

OPTIONS = {"second_order": True, "levels": 4, "max_interval": 0.1, "resamples": 200}


def ishigami_indices(a=7.0, b=0.1):
    """Analytic S1, ST and S2 of Y = sin x1 + a sin^2 x2 + b x3^4 sin x1, x_i ~ U(-pi, pi)
    (Ishigami & Homma 1990; Saltelli et al., Global Sensitivity Analysis: The Primer, 2008)."""
    pi = math.pi
    v1 = 0.5 * (1 + b * pi**4 / 5) ** 2
    v2 = a**2 / 8
    v13 = b**2 * pi**8 * (1 / 18 - 1 / 50)
    total = v1 + v2 + v13
    s1 = {"x1": v1 / total, "x2": v2 / total, "x3": 0.0}
    st = {"x1": (v1 + v13) / total, "x2": v2 / total, "x3": v13 / total}
    return s1, st, {("x1", "x3"): v13 / total, ("x1", "x2"): 0.0, ("x2", "x3"): 0.0}


def ishigami(cases: pd.DataFrame) -> pd.DataFrame:
    """The Ishigami function (a = 7, b = 0.1) of each case, in the shape a study's evaluation
    returns (one column per output); written out here, not SALib's, so that nothing is shared
    with the estimators under test."""
    x1, x2, x3 = (cases[name].to_numpy() for name in ("x1", "x2", "x3"))
    return pd.DataFrame({"y": np.sin(x1) + 7 * np.sin(x2) ** 2 + 0.1 * x3**4 * np.sin(x1)})


def test_ishigami_indices_through_the_study_match_the_closed_form(tmp_path):
    # Inputs in a shuffled order and on U(-pi, pi) by their inverse CDF, as an engine input
    # is: a mix-up of columns, of the sample's rows or of the ppf would move the indices.
    marginals = [Marginal.uniform(name, -math.pi, math.pi) for name in ("x3", "x1", "x2")]
    study = Study(None, marginals, "sobol", 2048, 3, options=OPTIONS)
    result = run_sensitivity(study, ishigami)
    targets = [tmp_path / name for name in ("indices.csv", "convergence.csv", "summary.csv",
                                            "indices.png", "scatter.png")]
    write_sensitivity(result, targets)
    table = pd.read_csv(tmp_path / "indices.csv", keep_default_na=False, na_values=[""])
    s1, st, s2 = ishigami_indices()
    # Tolerance: 0.03 absolute (the 95 % bootstrap half-widths are 0.02-0.06 at N = 2048), and
    # the analytic value must lie within 1.5 of those half-widths of the estimate.
    for index, expected in (("S1", s1), ("ST", st)):
        for name, value in expected.items():
            row = table[(table["index"] == index) & (table["input"] == name)].iloc[0]
            assert row["value"] == pytest.approx(value, abs=0.03), (index, name)
            assert abs(row["value"] - value) <= 1.5 * row["confidence"] + 1e-3, (index, name)
    for (first, second), value in s2.items():
        rows = table[(table["index"] == "S2") & table["input"].isin([first, second])
                     & table["other"].isin([first, second])]
        assert rows["value"].iloc[0] == pytest.approx(value, abs=0.06), (first, second)
    convergence = pd.read_csv(tmp_path / "convergence.csv")
    assert set(convergence["index"]) == {"S1", "ST"} and len(convergence) == 6
    assert convergence["value_half"].notna().all()


@pytest.mark.parametrize("method", ["sobol", "morris"])
def test_a_study_with_seed_0_gives_the_same_intervals_every_run(method):
    """A study's seed fixes its bootstrap intervals too, the default seed 0 included: SALib's
    Sobol' analysis takes 0 for no seed, and the paper report's intervals differed between two
    runs of the same code (by up to 0.02 on a half-width of 0.15)."""
    marginals = [Marginal.uniform(name, -math.pi, math.pi) for name in ("x1", "x2", "x3")]
    study = Study(None, marginals, method, 64, 0, options={**OPTIONS, "levels": 4})
    first, second = (run_sensitivity(study, ishigami).indices for _ in range(2))
    assert first["confidence"].notna().any()
    pd.testing.assert_frame_equal(first, second)


def test_morris_effects_of_a_linear_function_are_its_slopes_times_the_step():
    # Y = 2 x1 + x2 - 0.5 x3 on U(0, 1): moving an input by the Morris step, half of its
    # probability range (= half its range, for a uniform), changes Y by half its slope, exactly,
    # in every trajectory: mu_star = |slope| / 2 and sigma = 0 (to rounding).
    marginals = [Marginal.uniform(name, 0.0, 1.0) for name in ("x1", "x2", "x3")]
    study = Study(None, marginals, "morris", 30, 5, options={**OPTIONS, "levels": 6})

    def linear(cases):
        return pd.DataFrame({"y": 2 * cases["x1"] + cases["x2"] - 0.5 * cases["x3"]})

    table = run_sensitivity(study, linear).indices.set_index(["index", "input"])["value"]
    for name, slope in (("x1", 2.0), ("x2", 1.0), ("x3", -0.5)):
        assert table["mu_star", name] == pytest.approx(abs(slope) / 2, rel=1e-12)
        assert table["sigma", name] == pytest.approx(0.0, abs=1e-12)


@pytest.fixture(scope="module")
def dry_sand():
    from softfall import load_scenario

    return load_scenario(EXAMPLES / "dry-sand.toml")


def test_drop_height_and_k_phi_alone_explain_the_first_fall_sinkage(dry_sand):
    # Fall 1 of the triangular law on constant soil: the sinkage is a function of the drop
    # height and k_phi alone, nearly additive (in logs it is exactly: the touch-down energy
    # balances the soil work k z^(n+3/2)/(n+3/2) up to the suspension's share), so the
    # first-order indices add up to ~1 and the totals exceed them by little. Tolerance 0.05:
    # twice the bootstrap half-width of their sum at N = 512.
    inputs = [Marginal.uniform("drop_height", 0.05, 0.3), Marginal.uniform("k_phi", 0.8e6, 2.4e6)]
    study = Study(dry_sand, inputs, "sobol", 512, 2, options=OPTIONS)
    result = run_sensitivity(study, engine_evaluator(dry_sand))
    rows = result.indices[result.indices["output"] == "sinkage_max_first"]
    s1 = rows[rows["index"] == "S1"].set_index("input")
    st = rows[rows["index"] == "ST"].set_index("input")
    assert s1["value"].sum() == pytest.approx(1.0, abs=0.05)
    assert (st["value"] - s1["value"]).max() < 0.05
    assert s1.loc["drop_height", "value"] > 0.05 and s1.loc["k_phi", "value"] > 0.05


def test_an_input_the_outputs_ignore_gets_no_index(dry_sand):
    # Wong's k_uA enters only the 'wong' memory; the scenario's is 'reset', so no output can
    # depend on it: its indices must be 0 within their intervals (Sobol') and its mu_star 0
    # (Morris), while the drop height's are not.
    inputs = [Marginal.uniform("drop_height", 0.05, 0.3), Marginal.uniform("wong_kuA", 1e9, 4e9),
              Marginal.uniform("suspension_damping", 50.0, 400.0)]
    for method, samples in (("sobol", 64), ("morris", 20)):
        study = Study(dry_sand, inputs, method, samples, 4, options=OPTIONS)
        table = run_sensitivity(study, engine_evaluator(dry_sand)).indices
        main = table[table["index"].isin(["S1", "ST", "mu_star"])]
        ignored = main[main["input"] == "wong_kuA"]
        assert len(ignored) and (ignored["value"].abs() <= ignored["confidence"] + 1e-12).all()
        drop = main[(main["input"] == "drop_height") & (main["output"] == "force_max_first")]
        assert (drop["value"] > drop["confidence"]).all(), method


@pytest.mark.parametrize("memory", ["reset", "plastic", "wong"])
def test_outputs_of_a_case_agree_with_its_time_series(dry_sand, memory):
    # The reduced outputs come from the per-fall table; the time series and energy audit of the
    # same run (the engine's samples, a second record) must give them too: the wheel's deepest
    # position in its last fall (rut_depth_last, whichever surface the memory counts sinkage
    # from), the deepest sinkage of fall 1 and its largest force, the soil's work at the end.
    # Tolerances: the samples are the engine's own points (at the recorded extremes to rounding);
    # 1e-9 m and relative 1e-6 (the largest force is located to within the solver's tolerance).
    import warnings
    from dataclasses import replace

    from softfall import simulate
    from softfall.batch import simulate_many
    from softfall.study_outputs import reduce_outputs

    scenario = replace(dry_sand, options=replace(dry_sand.options, memory=memory),
                       soil=replace(dry_sand.soil, wong_k0=4e6, wong_kuA=1.5e8),
                       run=replace(dry_sand.run, max_falls=200, t_end=30.0))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = simulate(scenario)
    assert result.termination == "rest"
    series = result.timeseries
    cases = pd.DataFrame({"drop_height": [scenario.drop_height]})
    batch = reduce_outputs(simulate_many(scenario, cases)).isel(case=0)
    fall_1 = series[series["fall"] == 1]
    last = series[series["fall"] == series["fall"].max()]
    assert float(batch["rut_depth_last"]) == pytest.approx(last["z_us [m]"].max(), abs=1e-9)
    assert float(batch["sinkage_max_first"]) == pytest.approx(fall_1["sinkage [m]"].max(),
                                                             rel=1e-6)
    assert float(batch["force_max_first"]) == pytest.approx(fall_1["soil_force [N]"].max(),
                                                           rel=1e-6)
    assert float(batch["work_soil_total"]) == pytest.approx(
        result.energy["soil_work [J]"].iloc[-1], rel=1e-9)
    # the damper's work by the conservation of energy: what the drop brought in (the kinetic
    # energy at first contact, gravity's potential counted from there) less what is left at
    # the end and what the soil and the impacts took; to 1e-8 of that energy (the audit's
    # residual is ~1e-11)
    end = result.energy.iloc[-1]
    brought = 0.5 * (scenario.rover.sprung_mass + scenario.rover.unsprung_mass) \
        * scenario.touch_speed ** 2
    left = end["kinetic [J]"] + end["spring [J]"] + end["gravity [J]"]
    taken = end["soil_work [J]"] + end["impact_loss [J]"]
    assert float(batch["work_damper_total"]) == pytest.approx(brought - left - taken,
                                                             abs=1e-8 * brought)
    assert int(batch["falls"]) == len(result.falls)
