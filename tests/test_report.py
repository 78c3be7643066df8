"""The paper report: builds on a reduced scenario, all fifteen figures, valid images, warnings
shown, claims whose tests can tell holds from does-not-hold."""

import json
import multiprocessing
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ElementTree
from dataclasses import replace
from types import SimpleNamespace

import matplotlib
import matplotlib.image
import numpy as np
import pandas as pd
import pytest

from softfall import claims
from softfall.batch import available_cores
from softfall.claims import WarningLog, check_claims, run_cases, with_options
from softfall.report_text import per_fall_table, rest_times

from helpers import modified

PAPER_FIGURES = {
    "fig01_pressure_sinkage", "fig02_repetitive_loading", "fig03_unloading_stiffness",
    "fig04_loading_cycle", "fig05_soil_over_passes", "fig06_density_law",
    "fig07_wheel_free_body", "fig08_k_z", "fig09_quarter_rover", "fig10_displacements",
    "fig11_displacements", "fig12_force_time", "fig13_force_time", "fig14_force_sinkage",
    "fig15_force_sinkage"}
OTHER_FIGURES = {"beyond_force_laws", "beyond_memories", "beyond_sensitivity",
                 "beyond_sobol_indices", "validation_scm_depth"}


def test_all_fifteen_figures_and_every_image_is_valid(built_report):
    html, _ = built_report
    figures = html.parent / "figures"
    assert {p.stem for p in figures.glob("*.png")} == PAPER_FIGURES | OTHER_FIGURES
    assert {int(s[3:5]) for s in PAPER_FIGURES} == set(range(1, 16))
    for stem in PAPER_FIGURES | OTHER_FIGURES:
        png = figures / f"{stem}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        height, width, _ = matplotlib.image.imread(png).shape
        assert width >= 600 and height >= 300
        assert ElementTree.parse(figures / f"{stem}.svg").getroot().tag.endswith("svg")
        assert (figures / f"{stem}.csv").stat().st_size > 0


def test_html_is_self_contained_and_markdown_has_no_nan(built_report):
    html, _ = built_report
    text = html.read_text()
    assert text.count("data:image/png;base64,") == len(PAPER_FIGURES | OTHER_FIGURES)
    assert not re.search(r"https?://|<link|<script", text)
    for source in re.findall(r"src='([^']*)'", text):
        assert source.startswith("data:")
    assert "name='viewport'" in text and "<nav>" in text and "sha256" in text
    assert re.search(r"<td class='holds'>holds", text) and re.search(
        r"<td class='not'>does not hold", text)
    markdown = (html.parent / "report.md").read_text()
    assert not re.search(r"\bnan\b", markdown, re.IGNORECASE)
    assert "figures/fig07_wheel_free_body.png" in markdown and "## Validation" in markdown


def test_density_warning_is_shown_at_the_top_and_beside_fig_8(built_report):
    # The reduced paper case reaches 1767 kg/m^3 at fall 4 (inside 1500-1800): no fall is
    # extrapolated in it, but the warning machinery must show what the runs raised: the
    # SCM B1 validation run (triangular-exact) passes a 45 degree contact angle (one wording for
    # both engines: the fall and the angle).
    html, _ = built_report
    text = html.read_text()
    top = text.split("All warnings raised while making this report")[1].split("<h2 id=")[0]
    assert re.search(r"falls? [\d, -]+: contact half-angle \d+\.\d deg passes 45 deg", top), top


def test_density_warnings_name_the_extrapolated_falls(paper):
    from softfall.report_text import density_warnings, extrapolated_falls

    log = WarningLog()
    changing = log.simulate(paper, "changing")
    assert extrapolated_falls(changing) == [5, 6]  # hatched in Fig. 8
    messages = density_warnings(changing, "changing")
    # Eqs. (11-12): density 1600 (1 + 0.0348 n_p): falls 5 and 6 at 1822.7 and 1878.4 kg/m^3
    assert len(messages) == 1 and "fall 5 at 1822.7" in messages[0]
    assert "fall 6 at 1878.4" in messages[0] and "fall 4" not in messages[0]
    assert any("extrapolation" in m for m in log.of("changing"))


def test_progress_reaches_the_end(built_report):
    _, seen = built_report
    assert seen == sorted(seen) and seen[-1] == pytest.approx(1.0)


def test_report_refuses_to_overwrite(built_report):
    from softfall.errors import SoftfallInputError
    from softfall.report import build_report

    html, _ = built_report
    with pytest.raises(SoftfallInputError, match="--force"):
        build_report(html.parent.parent / "reduced.toml", html.parent, heights=(0.15,),
                     gravities=(9.81,))


def test_time_at_rest_sums_the_stops_and_point_2_is_the_deepest(paper):
    result = WarningLog().simulate(paper, "changing")
    first = result.falls.iloc[0]
    series = result.timeseries[result.timeseries["fall"] == 1]
    # Independent of rest_times: integrate dt over the samples in dwell. The series samples
    # every stage boundary, so the sum over intervals that start in dwell is exact.
    time = series["time [s]"].to_numpy()
    in_dwell = (series["stage"] == "dwell").to_numpy()[:-1]
    by_intervals = float(np.sum(np.diff(time)[in_dwell]))
    rest = rest_times(result).set_index("fall")
    assert rest.loc[1, "rest [s]"] == pytest.approx(by_intervals, rel=1e-12)
    assert rest.loc[1, "stops"] == 2  # a brief stop, then sinking again to point 2
    assert rest.loc[1, "rest [s]"] < first["dwell_time [s]"]
    table = per_fall_table({"changing": result}).iloc[0]
    assert table["2 max sinkage [s]"] == first["sinkage_max_time [s]"]
    assert table["max sinkage [mm]"] == pytest.approx(1e3 * series["sinkage [m]"].max())


def _falls(**columns):
    """A stand-in result holding only a per-fall table (the claims read no more)."""
    return SimpleNamespace(falls=pd.DataFrame(columns))


@pytest.mark.parametrize("sinkage, holds", [
    ([40e-3, 30e-3, 28e-3, 27e-3], True),   # later changes 20 % and 10 % of the first
    ([40e-3, 30e-3, 24.2e-3, 21e-3], False),  # the paper case's shape: 58 % of the first
    ([40e-3, 35e-3, 25e-3, 24e-3], False),  # the largest change is the second
])
def test_major_change_first_follows_its_threshold(sinkage, holds):
    runs = SimpleNamespace(changing=_falls(**{"sinkage_max [m]": sinkage}),
                           constant=_falls(**{"sinkage_max [m]": sinkage}))
    assert claims.major_change_first(None, runs).holds is holds


@pytest.mark.parametrize("touch, deepest, holds", [
    ([0.0, 0.5, 1.0], [0.04, 0.54, 1.04], True),  # 8 % of the time between touches
    ([0.0, 0.5, 1.0], [0.06, 0.54, 1.04], False),  # fall 1: 12 %
])
def test_impulse_like_follows_its_threshold(touch, deepest, holds):
    runs = SimpleNamespace(changing=_falls(**{"touch_time [s]": touch,
                                              "sinkage_max_time [s]": deepest}))
    assert claims.impulse_like(None, runs).holds is holds


def test_paper_case_verdicts_and_the_grid(paper):
    log = WarningLog()
    verdicts = {c.key: c for c in check_claims(paper, run_cases(paper, log))}
    # Claim 3 of the issue: 2->3 change 7.71 mm, 58 % of the first 13.27 mm (measured); "small"
    # is at most 25 %: does not hold, while the old test (largest change first) passed.
    assert not verdicts["major_change_first"].holds
    assert verdicts["major_change_first"].numbers["largest_later"] == pytest.approx(0.58, abs=0.01)
    assert verdicts["k_z_rises_rapidly"].holds  # +44 % per fall against +3.5 % of density
    assert verdicts["soft_vs_hard"].holds
    assert not verdicts["triangle_work"].holds  # 25 % at n = 1, against a 10 % threshold
    assert verdicts["triangle_work"].numbers["error"] == pytest.approx(0.25, rel=1e-8)
    by_construction = {k for k, c in verdicts.items() if c.basis.startswith("by construction")}
    assert by_construction == {"k_z_constant", "first_work_same", "linear_spring", "slip_terms"}
    grid = claims.claims_over_grid(paper, (0.15,), (9.81,), log, lambda: None)
    assert list(grid["soil change"]) == ["density-law", "reece"]
    # Under 'reece' k_z grows exactly as the unit weight (Table 3): not faster, so not "rapid"
    assert grid.set_index("soil change").loc["reece", "k_z_rises_rapidly"] == False  # noqa: E712


def test_negligible_and_triangle_can_hold(paper):
    # The same tests say "holds" where the inputs make it so: a soil that barely compacts
    # (k_3 = 0.001: 0.1 % per fall under 'reece') and a triangle at n = 0.6, whose power-law
    # error is (0.6 + 1.5)/2 - 1 = 5 %, inside the 10 % threshold.
    soil = replace(paper.soil, multipass_k3=0.001, n=0.6)
    scenario = with_options(modified(paper, soil=soil), soil_change="reece")
    verdicts = {c.key: c for c in check_claims(scenario, run_cases(scenario, WarningLog()))}
    assert verdicts["negligible"].holds
    assert verdicts["triangle_work"].holds
    assert verdicts["triangle_work"].numbers["error"] == pytest.approx(0.05, rel=1e-8)


def test_every_claim_carries_numbers_that_move_with_the_inputs(paper):
    base = modified(paper, run=replace(paper.run, t_end=1.2, max_falls=4))
    other = modified(base, drop_height=0.1,
                     soil=replace(base.soil, n=0.9, multipass_k2=0.2, multipass_k3=0.05,
                                       k_phi=base.soil.k_phi * 1.1))
    before = check_claims(base, run_cases(base, WarningLog()))
    after = check_claims(other, run_cases(other, WarningLog()))
    assert [c.claim for c in before] == [c.claim for c in after]
    for first, second in zip(before, after, strict=True):
        assert first.numbers, first.claim
        assert any(first.numbers[key] != second.numbers[key] for key in first.numbers), (
            first.claim)



def test_compaction_slows_only_with_slip(paper):
    # Eqs. (11-12) at zero slip add k_3 gamma_o = 0.0348 x 15696 = 546.2 N/m^3 at every fall: a
    # constant increase, so "less and less" does not hold. With slip, Eqs. (9-10) add the slip
    # term once, at the second fall (18.9 % at i_p = 0.3), and the claim's test holds.
    log = WarningLog()
    still = claims.compaction_slows(paper, run_cases(paper, log))
    assert not still.holds and still.numbers["first_step"] == pytest.approx(0.0348 * 1600 * 9.81)
    slipping = with_options(paper, slip=0.3)
    assert claims.compaction_slows(slipping, run_cases(slipping, log)).holds


def test_a_warning_worded_alike_for_many_falls_is_one_line():
    from softfall.claims import WarningLog

    log = WarningLog()
    for fall in (1, 2, 3, 5):
        log.add("wong", f"fall {fall}: contact half-angle 52.2 deg passes 45 deg")
    log.add("reset", "fall 1: contact half-angle 52.2 deg passes 45 deg")
    log.add("reset", "fall 2: density 1822.7 kg/m^3 is outside 1500-1800 kg/m^3")
    assert log.of("wong", "reset") == [
        "falls 1-3, 5: contact half-angle 52.2 deg passes 45 deg (runs: wong; reset)",
        "fall 2: density 1822.7 kg/m^3 is outside 1500-1800 kg/m^3 (runs: reset)"]


FIGURES_THAT_LOG_THEIR_DRAWS = """
import os
import numpy as np
from matplotlib.figure import Figure

def figures_that_log_their_draws(log):
    # three small figures, each of which appends the drawing process's id to `log` when it is
    # drawn (a file: a forked renderer's memory is its own)
    figures = []
    for index in range(3):
        figure = Figure(figsize=(3, 2), layout="constrained")
        axes = figure.subplots()
        axes.plot(np.linspace(0, 1, 50), np.sin(np.linspace(0, 1, 50) * (index + 1)))
        axes.set_title(f"figure {index}")

        def note(_, path=log):
            with open(path, "a") as file:
                file.write(f"{os.getpid()}\\n")

        figure.canvas.mpl_connect("draw_event", note)
        figures.append(figure)
    return figures


def drawn_by(log):
    with open(log) as file:
        return sorted({int(line) for line in file.read().split()})
"""


@pytest.mark.skipif("fork" not in multiprocessing.get_all_start_methods()
                    or available_cores() < 2, reason="renders here without fork and 2 cores")
def test_figures_rendered_in_forked_processes_are_the_bytes_rendered_here(tmp_path):
    """The report's figures are rendered in forked processes: those made the bytes (the draws
    came from other processes) and they are the bytes the process itself renders of the same
    figures (SVG's random ids and date fixed alike for both). In a fresh process, where only
    its main thread runs, as in the command line (the test process has threads of its own)."""
    code = FIGURES_THAT_LOG_THEIR_DRAWS + f"""
import json, matplotlib, threading
from softfall.report import png_bytes, rendered, svg_bytes
log = {str(tmp_path / "drawn")!r}
figures = figures_that_log_their_draws(log)
threads = threading.active_count()
with matplotlib.rc_context({{"svg.hashsalt": "softfall"}}):
    shared = rendered(figures)
    forked = drawn_by(log)
    os.remove(log)
    here = [(png_bytes(figure), svg_bytes(figure)) for figure in figures]
valid = all(png.startswith(b"\\x89PNG") and b"<svg" in svg for png, svg in shared)
print(json.dumps({{"me": os.getpid(), "threads": threads, "forked": forked,
                  "here": drawn_by(log), "same": shared == here, "valid": valid}}))
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300, env=dict(os.environ, SOURCE_DATE_EPOCH="0"))
    assert done.returncode == 0, done.stderr
    seen = json.loads(done.stdout)
    assert seen["threads"] == 1
    assert seen["forked"] and seen["me"] not in seen["forked"]
    assert seen["here"] == [seen["me"]]
    assert seen["same"] and seen["valid"]


def test_with_another_thread_running_the_figures_are_rendered_here(tmp_path):
    """A fork copies only the calling thread (another's locks would stay held in the copy), so
    with a second thread running (a notebook's, a progress bar's) the figures are rendered in
    the process itself (a fresh one, whose only other thread is the one started here)."""
    code = FIGURES_THAT_LOG_THEIR_DRAWS + f"""
import json, threading
from softfall.report import rendered
log = {str(tmp_path / "drawn")!r}
release = threading.Event()
waiting = threading.Thread(target=release.wait)
waiting.start()
images = rendered(figures_that_log_their_draws(log))
threads = threading.active_count()
release.set()
waiting.join()
print(json.dumps({{"me": os.getpid(), "threads": threads, "here": drawn_by(log),
                  "images": len(images)}}))
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    seen = json.loads(done.stdout)
    assert seen["threads"] == 2 and seen["here"] == [seen["me"]] and seen["images"] == 3


@pytest.mark.skipif("fork" not in multiprocessing.get_all_start_methods()
                    or available_cores() < 2, reason="renders here without fork and 2 cores")
def test_a_renderer_that_dies_leaves_the_figures_to_the_process_itself(tmp_path):
    """A renderer killed midway (out of memory, say) breaks the pool: the figures are then
    rendered in the process itself (which drew too, beside the renderer that died), and the
    report goes on."""
    code = FIGURES_THAT_LOG_THEIR_DRAWS + f"""
import json
from softfall.report import rendered
me = os.getpid()
log = {str(tmp_path / "drawn")!r}
figures = figures_that_log_their_draws(log)
figures[1].canvas.mpl_connect("draw_event", lambda _: os.getpid() != me and os._exit(9))
images = rendered(figures)
print(json.dumps({{"me": me, "drawn": drawn_by(log), "images": len(images),
                  "valid": all(png.startswith(b"\\x89PNG") for png, _ in images)}}))
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    seen = json.loads(done.stdout)
    assert seen["me"] in seen["drawn"] and len(seen["drawn"]) >= 2
    assert seen["images"] == 3 and seen["valid"]
