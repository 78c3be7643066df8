"""The server's share of a change on ``softfall explore``'s page, measured here. Not a test.

For the paper case, one page (:class:`softfall.explore.Explorer`) is attached to a Bokeh
document as the server attaches it; each change of the drop height is timed from the new value
to the serialized patch the server would send the browser (simulate, redraw the sources, the
table and text panes, the PATCH-DOC message). The browser's share (applying the patch, painting
the plots) is measured end to end by ``tests/test_explore.py``, which prints it.

Run: ``python benchmarks/bench_explore.py`` (a few seconds once the engine is compiled).
"""

import statistics
import time
import warnings
from pathlib import Path

import numpy as np
from bokeh.document import Document
from bokeh.protocol import Protocol

import softfall
from softfall.explore import Explorer

warnings.simplefilter("ignore")
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def main(changes: int = 60) -> None:
    page = Explorer(softfall.load_scenario(EXAMPLES / "paper.toml"))
    document = Document()
    document.add_root(page.layout().get_root(document))
    events = []
    document.callbacks.on_change(events.append)
    protocol = Protocol()
    height = page.numbers["drop", "height"][0]
    times, sizes = [], []
    for value in np.resize(np.linspace(0.10, 0.20, 12), changes):
        events.clear()
        start = time.perf_counter()
        height.value = float(value)
        message = protocol.create("PATCH-DOC", events)
        text = message.content_json
        times.append(time.perf_counter() - start)
        sizes.append(len(text) + sum(len(buffer.to_bytes()) for buffer in message.buffers))
    times = np.array(times[2:]) * 1e3
    print(f"server side of a change, paper case, {len(times)} changes: median "
          f"{statistics.median(times):.1f} ms, min {times.min():.1f} ms, max {times.max():.1f} ms;"
          f" patch {statistics.median(sizes) / 1e3:.0f} kB")


if __name__ == "__main__":
    main()
