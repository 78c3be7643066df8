"""The paper report: builds on a reduced scenario, valid images, claims tied to the inputs."""

import re
import xml.etree.ElementTree as ElementTree
from dataclasses import replace

import matplotlib.image
import pytest

from softfall import load_scenario
from softfall.report import build_report, check_claims, simulate_quietly, with_options

from helpers import EXAMPLES, modified

REDUCED = (EXAMPLES / "paper.toml").read_text().replace(
    '"t_end [s]" = 3.0', '"t_end [s]" = 1.2').replace("max_falls = 8", "max_falls = 4")


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    folder = tmp_path_factory.mktemp("report")
    scenario = folder / "reduced.toml"
    scenario.write_text(REDUCED)
    seen = []
    html = build_report(scenario, folder / "out", heights=(0.15,), gravities=(9.81,),
                        progress=lambda what, done: seen.append(done))
    return html, seen


def test_every_figure_is_a_valid_image(report):
    html, _ = report
    figures = html.parent / "figures"
    stems = {p.stem for p in figures.glob("*.png")}
    expected = {"fig01_pressure_sinkage", "fig03_unloading_stiffness", "fig04_loading_cycle",
                "fig06_density_law", "fig08_k_z", "fig10_displacements", "fig11_displacements",
                "fig12_force_time", "fig13_force_time", "fig14_force_sinkage",
                "fig15_force_sinkage", "beyond_force_laws", "beyond_memories",
                "beyond_sensitivity"}
    assert stems == expected
    for stem in expected:
        png = figures / f"{stem}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        height, width, _ = matplotlib.image.imread(png).shape
        assert width >= 600 and height >= 300
        assert ElementTree.parse(figures / f"{stem}.svg").getroot().tag.endswith("svg")
        assert (figures / f"{stem}.csv").stat().st_size > 0


def test_html_is_self_contained(report):
    html, _ = report
    text = html.read_text()
    assert "<img" in text and text.count("data:image/png;base64,") == 14
    assert not re.search(r"https?://|<link|<script", text)
    for source in re.findall(r"src='([^']*)'", text):
        assert source.startswith("data:")
    markdown = (html.parent / "report.md").read_text()
    assert "Claims" in markdown and "figures/fig01_pressure_sinkage.png" in markdown


def test_progress_reaches_the_end(report):
    _, seen = report
    assert seen == sorted(seen) and seen[-1] == pytest.approx(1.0)


def test_report_refuses_to_overwrite(report):
    from softfall.errors import SoftfallInputError

    html, _ = report
    with pytest.raises(SoftfallInputError, match="--force"):
        build_report(html.parent.parent / "reduced.toml", html.parent, heights=(0.15,),
                     gravities=(9.81,))


def _claims(scenario):
    changing = simulate_quietly(scenario)
    constant = simulate_quietly(with_options(scenario, soil_change="none"))
    linear = simulate_quietly(replace(scenario, soil=replace(scenario.soil, n=0.5)))
    return check_claims(scenario, constant, changing, linear)


def test_every_claim_carries_numbers_that_move_with_the_inputs(tmp_path):
    path = tmp_path / "reduced.toml"
    path.write_text(REDUCED)
    base = load_scenario(path)
    other = modified(base, drop_height=0.1,
                     soil=replace(base.soil, n=0.9, multipass_k2=0.2, k_phi=base.soil.k_phi * 1.1))
    before, after = _claims(base), _claims(other)
    assert [c.claim for c in before] == [c.claim for c in after]
    for first, second in zip(before, after, strict=True):
        assert first.numbers, first.claim
        assert any(first.numbers[key] != second.numbers[key] for key in first.numbers), (
            first.claim)
    # (the verdicts themselves are checked against independent values in test_claims.py)
