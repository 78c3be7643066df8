"""The paper report's verdicts on its claims, against values computed here from simulate()'s
per-fall tables and the thresholds the claims state.

Few claims, each with a case where it holds and one where it does not, so that a verdict that
ignores its numbers fails. Each claim's check (softfall.claims) is handed the runs it reads.
"""

import warnings
from dataclasses import replace

import numpy as np
import pytest

from softfall import claims, load_scenario, simulate
from softfall.claims import Runs

from helpers import EXAMPLES

NEGLIGIBLE = 0.05  # the main conclusion's threshold, as its text states ("below 5%")


def quietly(scenario, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate(replace(scenario, options=replace(scenario.options, **options)))


@pytest.fixture(scope="module")
def paper():
    scenario = load_scenario(EXAMPLES / "paper.toml")
    return replace(scenario, run=replace(scenario.run, t_end=1.2, max_falls=4))


def runs(constant, changing):
    """The runs the three checks below read (the others' runs are not needed)."""
    return Runs(constant=constant, changing=changing, linear=None, soft=None, hard=None)


def holds(found):
    return found.verdict.lower().startswith("holds")


def largest_difference(constant, changing):
    """Largest relative difference between the cases over their common falls, of max sinkage,
    max force and soil work."""
    worst = 0.0
    for column in ("sinkage_max [m]", "force_max [N]", "work_soil [J]"):
        a, b = changing.falls[column].to_numpy(), constant.falls[column].to_numpy()
        count = min(len(a), len(b))
        worst = max(worst, float(np.nanmax(np.abs(a[:count] / b[:count] - 1))))
    return worst


@pytest.mark.parametrize("k_3", [0.0348, 0.002], ids=["table-2", "slow-compaction"])
def test_main_conclusion_verdict_follows_the_difference_of_the_cases(paper, k_3):
    # Table 2's k_3 compacts the paper's sand ~45 % stiffer by the second fall (not negligible);
    # k_3 = 0.002 under Reece's change leaves the cases within 5 %.
    scenario = replace(paper, soil=replace(paper.soil, multipass_k3=k_3))
    change = "density-law" if k_3 > 0.01 else "reece"
    constant, changing = quietly(scenario, soil_change="none"), quietly(scenario,
                                                                        soil_change=change)
    worst = largest_difference(constant, changing)
    assert (worst < NEGLIGIBLE) == (k_3 < 0.01)  # the two cases fall on either side
    scenario = replace(scenario, options=replace(scenario.options, soil_change=change))
    found = claims.negligible(scenario, runs(constant, changing))
    assert holds(found) == (worst < NEGLIGIBLE)
    assert "5%" in found.threshold


def test_constant_k_z_verdict_reads_the_constant_case(paper):
    # Holds on the constant case; handed the changing case as "constant", it must not.
    constant, changing = quietly(paper, soil_change="none"), quietly(paper)
    k_z = constant.falls["k_z [N/m^(n+1/2)]"].to_numpy()
    assert np.all(k_z == k_z[0])
    assert holds(claims.k_z_constant(paper, runs(constant, changing)))
    k_z = changing.falls["k_z [N/m^(n+1/2)]"].to_numpy()
    assert np.ptp(k_z) > 0.1 * k_z[0]
    assert not holds(claims.k_z_constant(paper, runs(changing, changing)))


def test_first_fall_energy_verdict_compares_the_first_falls(paper):
    # Both cases meet the untouched soil in fall 1: equal work (to the integration's 1e-9).
    # A changing case dropped from another height must be told apart.
    constant, changing = quietly(paper, soil_change="none"), quietly(paper)
    first = (changing.falls["work_soil [J]"].iloc[0] / constant.falls["work_soil [J]"].iloc[0])
    assert abs(first - 1) < 1e-9
    assert holds(claims.first_work_same(paper, runs(constant, changing)))
    higher = quietly(replace(paper, drop_height=1.2 * paper.drop_height))
    assert not holds(claims.first_work_same(paper, runs(constant, higher)))
