"""softfall against Project Chrono's SCM terrain: two rigid-wheel drop tests (data shipped in
softfall/data/validation, parameters in its README)."""

import numpy as np
import pytest

from softfall import validation
from softfall.claims import WarningLog


def test_scm_data_reads_as_its_readme_summarises():
    # The README's summary table, derived by SCM's authors from these files: first-impact max
    # sinkage 0.05307 m (A1), 0.08859 m (B1); global max 0.05682 m (A1); 10 and 19 contact
    # episodes. Checks that contact_summary reads the files as they were meant.
    expected = {"A1": (53.07, 56.82, 10), "B1": (88.59, 88.59, 19)}
    for run, (first, deepest, episodes) in expected.items():
        scm = validation.read_scm(run)
        summary = validation.contact_summary(scm["t"].to_numpy(), scm["sinkage"].to_numpy(),
                                             scm["Fz_scm"].to_numpy() > 0)
        assert summary["first-impact max sinkage [mm]"] == pytest.approx(first, abs=0.01)
        assert summary["global max sinkage [mm]"] == pytest.approx(deepest, abs=0.01)
        assert summary["contact episodes"] == episodes


@pytest.fixture(scope="module")
def agreement():
    table, _ = validation.scm_comparison(WarningLog(), laws=(validation.MATCHING[0],),
                                         memories=(validation.MATCHING[1],))
    agreement = validation.scm_agreement(table).set_index(["run", "quantity"])
    return agreement["relative difference [%]"] / 100


def test_first_impact_sinkage_agrees_with_scm_to_one_percent(agreement):
    # Where the models match (Bekker's pressure over the arc, elastic unloading at SCM's K as
    # Wong's k_0 with k_uA = 0), the first impact's max sinkage agrees to 0.08 % (A1) and
    # 0.05 % (B1), measured. Tolerance 1 %: SCM's own grid and step change it by under 0.02 %
    # (its README); its height field is a 0.01 m grid under a 0.25 m wheel.
    for run in ("A1", "B1"):
        assert abs(agreement[(run, "first-impact max sinkage [mm]")]) < 0.01


def test_quarter_rover_bounces_agree_with_scm_to_one_percent(agreement):
    # A1, the quarter rover: global max sinkage, rest depth at 2 s, first lift-off and next
    # landing agree to 0.47 %, 0.85 %, 0.23 % and 0.03 %, measured. Tolerance 1 %: SCM's series
    # is sampled every 1 ms, 0.6 % of the 0.177 s lift-off time.
    quantities = ("global max sinkage [mm]", "rest depth [mm]", "first lift-off [s]",
                  "next landing [s]")
    assert np.all(np.abs([agreement[("A1", q)] for q in quantities]) < 0.01)


def test_the_papers_force_law_does_not_match_scm(agreement):
    # A discriminating comparison: the paper's triangular law (Eq. 24) with the same memory
    # sinks 16 % deeper than SCM's Bekker integral at n = 1.1 (the arc integral is 1.28 times
    # the triangle's force there), far outside the 1 % that the matching model reaches.
    table, _ = validation.scm_comparison(WarningLog(), laws=("triangular",),
                                         memories=(validation.MATCHING[1],))
    first = table.set_index(["run", "model"])["first-impact max sinkage [mm]"]
    assert first[("A1", "softfall triangular / wong")] / first[("A1", "Chrono SCM")] > 1.1
