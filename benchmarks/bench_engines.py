"""Reference (scipy DOP853) vs fast (numba) engine, measured in one run. Not part of the tests.

Prints: first-call cost of the fast engine in this process (JIT from the on-disk cache, or a
compile when the cache is cold), single-case latency of both engines (median of repeats) and
their ratio, batch throughput on all cores, and the accuracy of each engine against a
tight-tolerance reference run (rtol 1e-13). Run: python benchmarks/bench_engines.py
"""

import statistics
import time
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

warnings.simplefilter("ignore")
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def median_time(function, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main():
    start = time.perf_counter()
    from softfall import load_scenario, simulate
    from softfall.batch import simulate_many
    from softfall.fast import FALL_FIELDS, SAMPLE_FIELDS, parameters_of, quadrature, simulate_case

    import_time = time.perf_counter() - start
    base = load_scenario(EXAMPLES / "paper.toml")
    start = time.perf_counter()
    simulate(base, engine="fast")
    first_call = time.perf_counter() - start
    print(f"import softfall: {import_time:.2f} s; first fast call in this process: "
          f"{first_call:.2f} s (warm disk cache: load only; cold: compile)")

    truth = simulate(replace(base, run=replace(base.run, rtol=1e-13))).falls
    print(f"\n{'rtol':>6} {'reference':>12} {'fast':>10} {'ratio':>7}   accuracy of max sinkage, "
          "max force, work per fall vs rtol 1e-13 (largest relative error)")
    for rtol in (1e-8, 1e-10):
        scenario = replace(base, run=replace(base.run, rtol=rtol))
        row = parameters_of(scenario)
        nodes, weights = quadrature(scenario.soil.n, scenario.options.force_law)
        falls = np.full((scenario.run.max_falls, len(FALL_FIELDS)), np.nan)
        empty = np.empty((0, len(SAMPLE_FIELDS)))
        reference = median_time(lambda: simulate(scenario), 5)  # noqa: B023
        core = median_time(lambda: simulate_case(row, nodes, weights, falls, empty), 200)  # noqa: B023
        errors = []
        for engine in ("reference", "fast"):
            result = simulate(scenario, engine=engine).falls
            worst = max(float(np.nanmax(np.abs(result[c] - truth[c]) / np.abs(truth[c])))
                        for c in ("sinkage_max [m]", "force_max [N]", "work_soil [J]"))
            errors.append(worst)
        print(f"{rtol:>6.0e} {reference * 1e3:>9.1f} ms {core * 1e6:>7.0f} us "
              f"{reference / core:>6.0f}x   reference {errors[0]:.1e}, fast {errors[1]:.1e}")

    heights = np.linspace(0.02, 0.5, 100)
    dampings = np.linspace(0.0, 400.0, 100)
    grid_h, grid_c = np.meshgrid(heights, dampings)
    cases = pd.DataFrame({"drop_height": grid_h.ravel(), "suspension_damping": grid_c.ravel()})
    simulate_many(base, cases.iloc[:50])
    start = time.perf_counter()
    simulate_many(base, cases)
    elapsed = time.perf_counter() - start
    import numba

    print(f"\nbatch: {len(cases)} cases in {elapsed:.2f} s = {len(cases) / elapsed:,.0f} cases/s "
          f"on {numba.get_num_threads()} threads (rtol {base.run.rtol:g})")


if __name__ == "__main__":
    main()
