"""What a change on ``softfall explore``'s page costs, measured here. Not a test.

Two parts, on the paper case, each change a new drop height:

* the server's share, in this process: one page (:class:`softfall.explore.Explorer`) attached to
  a Bokeh document as the server attaches it, timed from the new value to the serialized patch
  the server would send the browser (simulate, redraw the sources, the table and text panes,
  the PATCH-DOC message);
* the whole change in a real headless Chromium (Playwright, Debian's ``chromium``; skipped
  without one) driving the real ``softfall explore`` server, timestamped in the page: Enter
  pressed, first document patch of the server's answer received, the plots' data changed, and the
  plots painted (two animation frames later), so that the server and its messages, applying
  the patch and painting are told apart.

Run: ``python benchmarks/bench_explore.py [CHANGES]`` (about a minute once the engine is
compiled).
"""

import os
import re
import shutil
import socket
import statistics
import subprocess
import sys
import time
import urllib.request
import warnings
from pathlib import Path

import numpy as np
from bokeh.document import Document
from bokeh.protocol import Protocol

import softfall
from softfall.explore import Explorer

warnings.simplefilter("ignore")
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
CHROMIUM = os.environ.get("SOFTFALL_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
HEIGHTS = np.linspace(0.10, 0.20, 12)

#: Page-side clocks: Enter, each document patch received, each change of the plotted series, and two
#: animation frames after it (the plots painted).
CLOCKS = """() => {
    window.marks = {received: [], changed: [], painted: []};
    const Socket = window.WebSocket;
    window.WebSocket = function (...args) {
        const socket = new Socket(...args);
        socket.addEventListener('message', message => {
            if (typeof message.data === 'string' && message.data.includes('"PATCH-DOC"'))
                window.marks.received.push(performance.now()); });
        return socket;
    };
    window.WebSocket.prototype = Socket.prototype;
    document.addEventListener('keydown', key => {
        if (key.key === 'Enter') window.marks = {entered: performance.now(), received: [],
                                                 changed: [], painted: []}; }, true);
}"""
WATCH = """() => Bokeh.documents[0].get_model_by_name('current-series').change.connect(() => {
    window.marks.changed.push(performance.now());
    requestAnimationFrame(() => requestAnimationFrame(() =>
        window.marks.painted.push(performance.now())));
})"""


def spread(values) -> str:
    values = np.asarray(values)
    return (f"median {statistics.median(values):6.1f} ms (quartiles {np.percentile(values, 25):.0f}"
            f"-{np.percentile(values, 75):.0f}, min {values.min():.0f}, max {values.max():.0f})")


def server_share(changes: int) -> None:
    page = Explorer(softfall.load_scenario(EXAMPLES / "paper.toml"))
    document = Document()
    document.add_root(page.layout().get_root(document))
    events = []
    document.callbacks.on_change(events.append)
    protocol = Protocol()
    height = page.numbers["drop", "height"][0]
    times, sizes = [], []
    for value in np.resize(HEIGHTS, changes):
        events.clear()
        start = time.perf_counter()
        height.value = float(value)
        message = protocol.create("PATCH-DOC", events)
        text = message.content_json
        times.append(time.perf_counter() - start)
        sizes.append(len(text) + sum(len(buffer.to_bytes()) for buffer in message.buffers))
    print(f"server side of a change, {changes - 2} changes: {spread(np.array(times[2:]) * 1e3)};"
          f" patch {statistics.median(sizes) / 1e3:.0f} kB")


def _serve():
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    server = subprocess.Popen([sys.executable, "-m", "softfall", "explore",
                               str(EXAMPLES / "paper.toml"), "--port", str(port), "--no-browser"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}/"
    while True:
        try:
            with urllib.request.urlopen(url, timeout=5):
                return server, url
        except OSError:
            if server.poll() is not None:
                raise RuntimeError("softfall explore did not start") from None
            time.sleep(0.5)


def in_the_browser(changes: int) -> None:
    from playwright.sync_api import sync_playwright

    server, url = _serve()
    try:
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=CHROMIUM)
            page = browser.new_page(viewport={"width": 1500, "height": 1250})
            page.add_init_script(f"({CLOCKS})()")
            page.goto(url)
            page.wait_for_function("() => window.Bokeh && Bokeh.documents.length > 0 && "
                                   "Bokeh.documents[0].get_model_by_name('current-series')")
            page.evaluate(WATCH)
            height = page.get_by_label(re.compile(r"^height \[m\]"))
            marks = []
            for value in np.resize(HEIGHTS, changes):
                height.fill(f"{value:.4f}")
                height.press("Enter")
                page.wait_for_function("() => window.marks.painted.length > 0")
                page.wait_for_timeout(200)  # the range updates the page sends back, settled
                marks.append(page.evaluate("() => window.marks"))
            browser.close()
    finally:
        server.terminate()
        server.wait(timeout=30)
    marks = marks[2:]
    entered = np.array([mark["entered"] for mark in marks])
    answered = np.array([mark["received"][0] for mark in marks]) - entered
    changed = np.array([mark["changed"][0] for mark in marks]) - entered
    painted = np.array([mark["painted"][0] for mark in marks]) - entered
    print(f"in headless Chromium, {len(marks)} changes, from Enter:")
    print(f"  server's patch received       {spread(answered)}")
    print(f"  plotted data changed          {spread(changed)}")
    print(f"  plots painted (the latency)   {spread(painted)}  (target < 150 ms)")


def main(changes: int = 40) -> None:
    server_share(changes)
    if Path(CHROMIUM).exists():
        in_the_browser(changes)
    else:
        print(f"no Chromium at {CHROMIUM}: the browser part is skipped")


if __name__ == "__main__":
    main(*(int(argument) for argument in sys.argv[1:]))
