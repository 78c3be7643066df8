"""The paper report in a real headless Chromium: loads offline, no console errors, no network
request, every image decodes, and nothing is wider than a phone's 390 px viewport."""

import shutil
from pathlib import Path

import pytest

sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")

CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if Path("/usr/bin/chromium").exists()
                                        else None)
pytestmark = pytest.mark.skipif(
    CHROMIUM is None, reason="no Chromium on this machine (.ci/run installs Debian's chromium)")

PHONE_WIDTH = 390


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM,
                                             args=["--no-sandbox", "--disable-gpu"])
        yield browser
        browser.close()


def _open(browser, html: Path, width: int):
    """The report in a fresh page of `width` px, offline; returns the page, the console
    errors, and every request that was not for the file itself or a data: URL."""
    context = browser.new_context(viewport={"width": width, "height": 800}, offline=True)
    page = context.new_page()
    errors, requests = [], []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("request", lambda r: None if r.url.startswith(("data:", html.as_uri()))
            else requests.append(r.url))
    page.goto(html.as_uri(), wait_until="load")
    return page, errors, requests


def test_report_loads_offline_without_errors_and_every_image_decodes(browser, built_report):
    html, _ = built_report
    page, errors, requests = _open(browser, html, 1200)
    assert errors == [] and requests == []
    images = page.evaluate("""() => Promise.all([...document.images].map(
        image => image.decode().then(() => [image.naturalWidth, image.naturalHeight],
                                     () => [0, 0])))""")
    assert len(images) == 20
    assert all(width >= 600 and height >= 300 for width, height in images), images
    anchors = page.evaluate("() => [...document.querySelectorAll('nav a')].map("
                            "a => document.getElementById(a.hash.slice(1)) !== null)")
    assert anchors and all(anchors)


def test_nothing_is_wider_than_a_phone(browser, built_report):
    html, _ = built_report
    page, errors, _ = _open(browser, html, PHONE_WIDTH)
    assert errors == []
    assert page.evaluate("() => document.documentElement.scrollWidth") <= PHONE_WIDTH
    # Wide tables scroll inside their own box: each box fits, its table may be wider.
    boxes = page.evaluate("""() => [...document.querySelectorAll('.scroll')].map(box => [
        box.getBoundingClientRect().right, box.scrollWidth > box.clientWidth])""")
    assert boxes and all(right <= PHONE_WIDTH for right, _ in boxes)
    assert any(scrolls for _, scrolls in boxes)  # the per-fall table is wider than a phone
    outside = page.evaluate(f"""() => [...document.body.querySelectorAll('*')].filter(element =>
        !element.closest('.scroll') && element.getBoundingClientRect().right > {PHONE_WIDTH})
        .map(element => element.tagName)""")
    assert outside == []
