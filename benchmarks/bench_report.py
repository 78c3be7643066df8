"""The paper report's time, by part. Not part of the tests.

Prints, measured here and now on the bundled paper scenario (after the fast engine is loaded):
the study's simulations (the paper cases, force laws, memories and the 3 x 3 sensitivity grid),
the validation (both engines, closed forms, Chrono SCM, 18 runs), drawing the figures, and
rendering each figure to PNG and SVG; then the whole ``build_report`` (best of 3), and, timed
in turns with it, the part of it that is the section of Sobol' indices (its study, its figure
drawn and rendered).

Run: ``python benchmarks/bench_report.py`` (about a minute).
"""

import tempfile
import time
import warnings
from pathlib import Path

from softfall import load_scenario, plots, simulate
from softfall.report import (
    GRID_GRAVITIES,
    GRID_HEIGHTS,
    build_report,
    draw_figures,
    paper_sensitivity,
    png_bytes,
    run_study,
    svg_bytes,
    validation_results,
)

SCENARIO = Path(__file__).resolve().parent.parent / "src/softfall/data/scenarios/paper.toml"


def timed(action):
    start = time.perf_counter()
    value = action()
    return value, time.perf_counter() - start


def main():
    scenario = load_scenario(SCENARIO)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        simulate(scenario)  # loads (or compiles) the fast engine
    study, seconds = timed(lambda: run_study(scenario, GRID_HEIGHTS, GRID_GRAVITIES,
                                             lambda *_: None))
    print(f"study (simulations): {seconds:.2f} s")
    checks, seconds = timed(lambda: validation_results(study))
    print(f"validation: {seconds:.2f} s")
    figures, seconds = timed(lambda: draw_figures(study))
    figures["validation_scm_depth"] = plots.scm_depth(checks["traces"])
    print(f"drawing {len(figures)} figures: {seconds:.2f} s")
    png = sum(timed(lambda f=f: png_bytes(f))[1] for f, _ in figures.values())
    svg = sum(timed(lambda f=f: svg_bytes(f))[1] for f, _ in figures.values())
    print(f"rendering: PNG {png:.2f} s, SVG {svg:.2f} s")
    runs, sobol = [], []
    for _ in range(3):
        with tempfile.TemporaryDirectory() as folder:
            runs.append(timed(lambda folder=folder: build_report(SCENARIO, folder))[1])
        sobol.append(timed(lambda: sobol_section(scenario))[1])
    print(f"build_report: best {min(runs):.2f} s of {', '.join(f'{r:.2f}' for r in runs)}")
    print(f"of which the Sobol' section: best {min(sobol):.2f} s of "
          f"{', '.join(f'{r:.2f}' for r in sobol)} ({min(sobol) / min(runs):.0%})")


def sobol_section(scenario):
    """The Sobol' section's work: its study, its figure drawn and rendered (PNG, SVG)."""
    from softfall.study_plots import total_index_map

    figure = total_index_map(paper_sensitivity(scenario).indices)
    png_bytes(figure)
    svg_bytes(figure)


if __name__ == "__main__":
    main()
