import subprocess
import sys

import pytest

from softfall import load_scenario

from helpers import EXAMPLES


def pytest_configure(config):
    """Compile the fast engine (if its cache is cold) in a process of its own before the suite,
    as a first run does (in two processes at once): every process of the suite, this one too,
    then loads it from the disk cache, and no test's time includes the compile (with
    pytest-xdist, the controller's compile is done before its workers start). If that fails
    (the bundled paper scenario it runs is rejected, say), the tests say what is wrong."""
    if hasattr(config, "workerinput"):  # a pytest-xdist worker: the controller has done it
        return
    warm_up = subprocess.run([sys.executable, "-c",
                              "import softfall.fast as f; f.load_engine()"])
    if warm_up.returncode != 0:
        print(f"conftest: compiling the fast engine ahead failed (exit {warm_up.returncode}); "
              "the tests compile it as they need it", file=sys.stderr)


@pytest.fixture
def paper():
    return load_scenario(EXAMPLES / "paper.toml")


REDUCED = (EXAMPLES / "paper.toml").read_text().replace(
    '"t_end [s]" = 3.0', '"t_end [s]" = 1.2').replace("max_falls = 8", "max_falls = 4")


@pytest.fixture(scope="session")
def built_report(tmp_path_factory):
    """The paper report of a reduced paper scenario (4 falls, one grid cell), built once."""
    from softfall.report import build_report

    folder = tmp_path_factory.mktemp("report")
    scenario = folder / "reduced.toml"
    scenario.write_text(REDUCED)
    seen = []
    html = build_report(scenario, folder / "out", heights=(0.15,), gravities=(9.81,),
                        progress=lambda what, done: seen.append(done))
    return html, seen
