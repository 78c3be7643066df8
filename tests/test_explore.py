"""``softfall explore`` in a real headless Chromium: the page against ``simulate()`` itself.

The server is the real command (``python -m softfall explore``) in a subprocess; Playwright drives
Debian's Chromium (its own browser download is not used). Without a browser the browser tests
skip, saying why. Expected values come from :func:`softfall.simulate` run here on the same inputs.
"""

import os
import re
import shutil
import socket
import statistics
import subprocess
import sys
import time
import tomllib
import urllib.request
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import softfall
from softfall.scenario import scenario_from_dict, scenario_toml

from helpers import EXAMPLES, modified

CHROMIUM = os.environ.get("SOFTFALL_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
DOCS_SCREENSHOT = Path(__file__).resolve().parent.parent / "docs" / "explore.png"
STARTUP = 300  # s: a fresh checkout compiles the fast engine first (20-50 s, more if busy)


def quiet_simulate(scenario):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return softfall.simulate(scenario)


@pytest.mark.parametrize("name", ["paper.toml", "mars-dry-sand.toml", "lunar-table2.toml"])
def test_scenario_toml_reads_back_as_the_same_scenario(name):
    scenario = softfall.load_scenario(EXAMPLES / name)
    back = scenario_from_dict(tomllib.loads(scenario_toml(scenario)))
    assert back == replace(scenario, soil=replace(scenario.soil, name="inline"))


def test_explore_refuses_a_bad_scenario_in_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text((EXAMPLES / "paper.toml").read_text().replace('"width [m]" = 0.15',
                                                                  '"width [m]" = -0.15'))
    run = subprocess.run([sys.executable, "-m", "softfall", "explore", str(bad), "--no-browser",
                          "--port", "0"], capture_output=True, text=True,
                         timeout=STARTUP)
    assert run.returncode == 2
    assert "wheel.width [m] = -0.15: must be > 0" in run.stderr
    assert "Traceback" not in run.stderr


def explore(*options):
    """``softfall explore`` of the paper scenario, no browser, on any free port unless
    `options` give one: the finished process (stdout and stderr as text)."""
    return subprocess.run([sys.executable, "-m", "softfall", "explore",
                           str(EXAMPLES / "paper.toml"), "--no-browser", "--port", "0",
                           *options],
                          capture_output=True, text=True, timeout=STARTUP)


def refused_in_one_line(run, expected):
    assert run.returncode == 2, run.stderr
    assert run.stderr.strip().splitlines() == [f"error: {expected}"], run.stderr


@pytest.mark.parametrize("options, refusal", [
    (["--port", "-1"], "--port -1: must be in 0-65535 (0: any free port)"),
    (["--port", "70000"], "--port 70000: must be in 0-65535 (0: any free port)"),
    (["--address", "999.1.1.1"], "--address '999.1.1.1': not an IP address, nor a host name "
                                 "this machine can resolve"),
    (["--allow-origin", "not a host"], "--allow-origin 'not a host': must be HOST or HOST:PORT, "
                                       "a host name or IPv4 address (any part may be *) and a "
                                       "port in 0-65535 (or *)"),
], ids=["port negative", "port too high", "address unknown", "origin not a host"])
def test_explore_refuses_bad_options_in_one_line(options, refusal):
    refused_in_one_line(explore(*options), refusal)


def test_explore_says_when_its_port_is_taken():
    with socket.create_server(("127.0.0.1", 0)) as taken:
        port = taken.getsockname()[1]
        refused_in_one_line(explore("--port", str(port)), f"--port {port}: already in use on "
                            "127.0.0.1; choose another port, or 0 for any free one")


def test_explore_on_port_0_serves_on_a_free_port_and_names_it():
    with subprocess.Popen([sys.executable, "-m", "softfall", "explore", "--port", "0",
                           "--no-browser"], stdout=subprocess.PIPE, text=True) as process:
        try:
            url = re.search(r"http://127\.0\.0\.1:(\d+)/", process.stdout.readline())
            assert url and url[1] != "0"
            deadline = time.monotonic() + STARTUP
            while not _answers(url[0]):
                assert process.poll() is None and time.monotonic() < deadline
                time.sleep(0.5)
        finally:
            process.terminate()


# --- the browser -----------------------------------------------------------------------------


def _browser_missing() -> str | None:
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "the playwright Python package is not installed (pip install -e '.[test]')"
    if not Path(CHROMIUM).exists():
        return (f"no Chromium at {CHROMIUM} (apt-get install chromium, or set SOFTFALL_CHROMIUM);"
                " .ci/run installs it")
    return None


BROWSER_MISSING = _browser_missing()
if BROWSER_MISSING and os.environ.get("CI"):  # CI must run them, not skip them
    pytest.fail(f"the browser tests cannot run: {BROWSER_MISSING}", pytrace=False)
browser_test = pytest.mark.skipif(BROWSER_MISSING is not None, reason=BROWSER_MISSING or "")


def _answers(url: str) -> bool:
    try:
        with urllib.request.urlopen(url, timeout=5) as response:
            return response.status == 200
    except OSError:
        return False


@pytest.fixture(scope="module")
def paper_case():
    """The paper scenario and its result, simulated here (compiling the engine if needed)."""
    scenario = softfall.load_scenario(EXAMPLES / "paper.toml")
    return scenario, quiet_simulate(scenario)


@pytest.fixture(scope="module")
def server(paper_case, tmp_path_factory):
    # (on port 0, the port it names: a port probed free here could be taken by another
    # process, another test worker's say, before the server binds it)
    log_path = tmp_path_factory.mktemp("explore") / "server.log"
    log = log_path.open("w")
    process = subprocess.Popen(
        [sys.executable, "-m", "softfall", "explore", str(EXAMPLES / "paper.toml"),
         "--port", "0", "--no-browser"], stdout=log, stderr=subprocess.STDOUT)
    url, deadline = None, time.monotonic() + STARTUP
    while url is None or not _answers(url):
        if process.poll() is not None or time.monotonic() > deadline:
            process.kill()
            pytest.fail(f"softfall explore did not start; see {log.name}")
        time.sleep(0.5)
        named = re.search(r"http://127\.0\.0\.1:\d+/", log_path.read_text())
        url = named[0] if named else None
    yield url
    process.terminate()
    process.wait(timeout=30)
    log.close()


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=CHROMIUM)
        yield chromium
        chromium.close()


@pytest.fixture
def page(server, browser):
    """A fresh page (one server session), loaded and drawn; no request may leave the machine."""
    context = browser.new_context(viewport={"width": 1500, "height": 1250}, accept_downloads=True)
    tab = context.new_page()
    tab.set_default_timeout(15_000)
    outside = []
    tab.on("request", lambda request: outside.append(request.url)
           if not request.url.startswith((server, "ws://127.0.0.1", "data:", "blob:")) else None)
    tab.goto(server)
    tab.wait_for_function("() => window.Bokeh && Bokeh.documents.length > 0 && "
                          "Bokeh.documents[0].get_model_by_name('current-series') !== null && "
                          "Bokeh.documents[0].get_model_by_name('current-series').data.t.length")
    yield tab
    context.close()
    assert not outside, f"the page fetched from outside the server: {outside}"


def number_input(page, label: str):
    """The input whose label starts with `label` (labels go on with the allowed range)."""
    return page.get_by_label(re.compile("^" + re.escape(label)))


def enter(page, label: str, value) -> None:
    field = number_input(page, label)
    field.fill(str(value))
    field.press("Enter")


def source_column(page, source: str, column: str) -> np.ndarray:
    values = page.evaluate("([source, column]) => Array.from(Bokeh.documents[0]"
                           ".get_model_by_name(source).data[column])", [source, column])
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def sinkage_column(page) -> list[str]:
    """The per-fall table's "sinkage max [mm]" column as shown."""
    return page.locator("table tbody tr").locator("td:nth-child(4)").all_inner_texts()


def shown(result) -> list[str]:
    """The falls' sinkages as the table shows them: mm to 4 significant digits."""
    return [f"{value * 1e3:.4g}" for value in result.falls["sinkage_max [m]"]]


def wait_for_table(page, result) -> None:
    """Wait until the table's sinkages are `result`'s, as shown (fails after 10 s)."""
    deadline = time.monotonic() + 10
    while sinkage_column(page) != shown(result):
        if time.monotonic() > deadline:
            raise AssertionError(f"table shows {sinkage_column(page)}, "
                                 f"simulate() gives {shown(result)}")
        page.wait_for_timeout(50)


#: The page's case runs in the server's process, the test's in its own. Run alone, the two
#: agree bit for bit; in full suite runs the samples of the last dwell before rest differed by
#: up to 3.9e-8 relative in time (4 of 2,577 samples), not understood yet. So the series are
#: compared to 1e-6, the per-fall values and downloads to 1e-8 (the engine's rtol is 1e-10).
ENGINE = 1e-8
SERIES = 1e-6


#: For every plot: does each of its glyphs with data lie within the plot's axes?
IN_VIEW = """() => [...Bokeh.documents[0]._all_models.values()].filter(m => m.type === 'Figure')
    .flatMap(plot => plot.renderers.filter(r => r.data_source.get_length() > 0).map(r => {
        const inside = (values, range) => Array.from(values).every(v => v === null ||
            Number.isNaN(v) || (range.start <= v && v <= range.end));
        const data = r.data_source.data, glyph = r.glyph;
        return inside(data[glyph.x.field], plot.x_range) &&
            inside(data[(glyph.y ?? glyph.top).field], plot.y_range);
    }))"""


def assert_plots_show(page, result, case="current") -> None:
    """The plotted series of `case` are `result`'s, in the plots' units (mm, N), in view."""
    in_view = page.evaluate(IN_VIEW)
    assert len(in_view) >= 12 and all(in_view)  # 4 series, k_z bars, 7 energy terms at least
    series = result.timeseries
    np.testing.assert_allclose(source_column(page, f"{case}-series", "t"), series["time [s]"],
                               rtol=SERIES)
    np.testing.assert_allclose(source_column(page, f"{case}-series", "z_us"),
                               series["z_us [m]"] * 1e3, rtol=SERIES, atol=1e-6)
    np.testing.assert_allclose(source_column(page, f"{case}-series", "force"),
                               series["soil_force [N]"], rtol=SERIES, atol=1e-3)
    np.testing.assert_allclose(source_column(page, f"{case}-falls", "k_z") * 1e3,
                               result.falls["k_z [N/m^(n+1/2)]"], rtol=ENGINE)


@browser_test
def test_drop_height_and_soil_set_redraw_what_simulate_gives(page, paper_case):
    scenario, paper = paper_case
    assert sinkage_column(page) == shown(paper)
    assert_plots_show(page, paper)
    assert paper.warnings and all(page.get_by_text(message).is_visible()
                                  for message in paper.warnings)
    assert number_input(page, "k_c [kN/m^(n+1)]").is_disabled()  # the density law's

    higher = replace(scenario, drop_height=0.3)
    expected = quiet_simulate(higher)
    enter(page, "height [m]", 0.3)
    wait_for_table(page, expected)
    assert_plots_show(page, expected)

    # A Table 1 soil gives its own moduli, so the soil cannot follow the density law.
    page.get_by_label("soil_change").select_option("none")
    page.get_by_label("soil set").select_option("lete-sand")
    loose = modified(higher, soil=softfall.get_soil("lete-sand"), options={"soil_change": "none"})
    expected = quiet_simulate(loose)
    wait_for_table(page, expected)
    assert_plots_show(page, expected)
    assert number_input(page, "k_phi [kN/m^(n+2)]").input_value() == "5301"
    assert number_input(page, "k_phi [kN/m^(n+2)]").is_enabled()
    assert expected.warnings == [] and page.locator(".alert-warning").is_hidden()


@browser_test
def test_bad_values_are_reported_and_the_last_result_kept(page, paper_case, server):
    _, paper = paper_case
    good = shown(paper)
    message = page.locator(".alert-danger").locator("div").first
    enter(page, "sprung_mass [kg]", -40)
    message.wait_for()
    assert "Not simulated: rover.sprung_mass [kg] = -40: must be > 0" in message.inner_text()
    assert sinkage_column(page) == good
    assert _answers(server)

    enter(page, "sprung_mass [kg]", 40)
    message.wait_for(state="hidden")
    enter(page, "radius [m]", 0.02)  # the paper's wheel sinks 37 mm at its first fall
    message.wait_for()
    assert "exceeds the wheel radius 0.02 m" in message.inner_text()  # SinkageBeyondRadiusError
    assert sinkage_column(page) == good
    assert _answers(server)

    enter(page, "radius [m]", 0.2)
    message.wait_for(state="hidden")
    assert sinkage_column(page) == good


@browser_test
def test_pinned_case_is_overlaid_and_compared(page, paper_case):
    scenario, paper = paper_case
    page.get_by_role("button", name="pin this case").click()
    page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('pinned-series')"
                           ".data.t.length > 0")
    page.get_by_label("soil_change").select_option("none")
    constant = quiet_simulate(modified(scenario, options={"soil_change": "none"}))
    wait_for_table(page, constant)
    assert_plots_show(page, constant, "current")
    assert_plots_show(page, paper, "pinned")
    assert page.get_by_text("pinned -> current: model.soil_change: 'density-law' -> 'none'",
                            exact=True).is_visible()

    page.get_by_role("button", name="unpin").click()
    page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('pinned-series')"
                           ".data.t.length === 0")
    assert_plots_show(page, constant, "current")


VISIBLE = """column => [...Bokeh.documents[0]._all_models.values()].filter(model =>
    model.type === 'GlyphRenderer' && model.data_source.name === 'current-series' &&
    model.glyph.y?.field === column).map(model => model.visible)"""


@browser_test
def test_clicking_a_legend_entry_hides_its_line_and_shows_it_again(page):
    assert page.evaluate(VISIBLE, "z_us") == [True]
    entry = page.get_by_text("wheel, current", exact=True)
    entry.click()
    page.wait_for_function(f"() => ({VISIBLE})('z_us')[0] === false")
    assert page.evaluate(VISIBLE, "z_s") == [True]  # the other lines stay
    entry.click()
    page.wait_for_function(f"() => ({VISIBLE})('z_us')[0] === true")


def download(page, name: str, folder: Path) -> Path:
    with page.expect_download() as event:
        page.get_by_role("button", name=name).click()
    target = folder / name
    event.value.save_as(target)
    return target


@browser_test
def test_downloads_reload_and_rerun(page, paper_case, tmp_path):
    import xarray as xr

    scenario, _ = paper_case
    lower = replace(scenario, drop_height=0.1)
    expected = quiet_simulate(lower)
    enter(page, "height [m]", 0.1)
    wait_for_table(page, expected)

    loaded = softfall.load_scenario(download(page, "scenario.toml", tmp_path))
    assert replace(loaded, name=lower.name) == replace(lower, soil=replace(lower.soil,
                                                                          name="inline"))
    rerun = quiet_simulate(loaded)
    pd.testing.assert_frame_equal(rerun.falls, expected.falls, rtol=ENGINE)

    falls = pd.read_csv(download(page, "falls.csv", tmp_path))
    pd.testing.assert_frame_equal(falls, expected.falls, rtol=ENGINE, check_dtype=False)
    series = pd.read_csv(download(page, "timeseries.csv", tmp_path))
    pd.testing.assert_frame_equal(series, expected.timeseries, rtol=ENGINE,
                                  check_dtype=False)
    energy = pd.read_csv(download(page, "energy.csv", tmp_path))
    pd.testing.assert_frame_equal(energy, expected.energy, rtol=ENGINE, atol=1e-9,
                                  check_dtype=False)
    with xr.open_dataset(download(page, "result.nc", tmp_path), engine="scipy") as dataset:
        np.testing.assert_allclose(dataset["sinkage_max"], expected.falls["sinkage_max [m]"],
                                   rtol=ENGINE)
        assert dataset["sinkage_max"].attrs["units"] == "m"


MEASURE_REDRAWS = """() => {
    window.redraws = [];
    Bokeh.documents[0].get_model_by_name('current-series').change.connect(() =>
        requestAnimationFrame(() => requestAnimationFrame(() =>
            window.redraws.push(performance.now()))));
}"""
MARK_ENTER = """field => field.addEventListener('keydown', key => {
    if (key.key === 'Enter') window.entered = performance.now(); }, true)"""


@browser_test
def test_latency_of_a_change_and_screenshots(page, paper_case, tmp_path, capsys):
    """Time from Enter in the drop-height field to the plots redrawn (printed, not judged)."""
    scenario, _ = paper_case
    page.evaluate(MEASURE_REDRAWS)
    height = number_input(page, "height [m]")
    height.evaluate(MARK_ENTER)
    latencies = []
    for index, value in enumerate(np.linspace(0.10, 0.20, 12)):
        height.fill(f"{value:.4f}")
        height.press("Enter")
        page.wait_for_function("count => window.redraws.length >= count", arg=index + 1)
        latencies.append(page.evaluate("() => window.redraws.at(-1) - window.entered"))
    expected = quiet_simulate(replace(scenario, drop_height=0.2))
    wait_for_table(page, expected)
    assert_plots_show(page, expected)
    with capsys.disabled():
        print(f"\nsoftfall explore, paper case: Enter to plots redrawn over {len(latencies)} "
              f"changes: median {statistics.median(latencies):.0f} ms, min "
              f"{min(latencies):.0f} ms, max {max(latencies):.0f} ms (target < 150 ms)")

    page.get_by_role("button", name="pin this case").click()
    page.get_by_label("soil_change").select_option("none")
    constant = quiet_simulate(modified(scenario, drop_height=0.2, options={"soil_change": "none"}))
    wait_for_table(page, constant)
    page.screenshot(path=tmp_path / "explore.png", full_page=True)
    assert (tmp_path / "explore.png").stat().st_size > 10_000
    if os.environ.get("SOFTFALL_UPDATE_DOCS"):
        page.screenshot(path=DOCS_SCREENSHOT)
