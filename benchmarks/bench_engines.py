"""Reference (scipy DOP853) vs fast (numba) engine, measured in one run. Not part of the tests.

Prints, all measured here and now:

* the JIT cost: a full compile (a fresh process with an empty cache directory) and the first call
  in a fresh process that loads the compiled engine from the on-disk cache;
* single-case latency on the paper scenario at rtol 1e-8, 1e-9 and 1e-10: the reference engine
  (median of 5 runs of ``simulate``) and the fast engine's core (median of 300 calls), their
  ratio, and the accuracy of each against the reference engine at rtol 1e-13 (largest relative
  error of max sinkage, max force and soil work per fall);
* the same through ``simulate`` (the fast engine plus building the result's tables);
* batch throughput of ``simulate_many`` on 10,000 cases, on one thread and on all cores (best of
  3): the paper case repeated, and the 100 x 100 grid of ``examples/sweep.toml``;
* where the paper case's time goes at rtol 1e-10: each kind of stage's time, with its count of
  DOP853 steps or closed-form pieces;
* what ``simulate()`` costs above the engine (``bench_simulate.py``, run from here);
* the first ``softfall paper`` of a fresh install: a fresh process with an empty compile cache,
  compile and report together, wall time, beside the same with the cache warm.

What is compared is timed in turns (5 rounds of 1 reference run, 60 fast calls, 6 ``simulate``;
3 rounds of 1 and all threads), so that a slow spell of a shared machine falls on both sides.

Run: ``python benchmarks/bench_engines.py`` (3 min 13 s on the 2-core development machine,
with the compiles it measures).
"""

import os
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

warnings.simplefilter("ignore")
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
FIRST_CALL = ("import time, softfall; s = softfall.load_scenario({path!r}); "
              "t = time.perf_counter(); softfall.simulate(s); print(time.perf_counter() - t)")


def timed(functions, rounds, pick=statistics.median):
    """`pick` (median, or min for the best) of the wall times of each function [s], in `rounds`
    rounds that call each in turn (`calls` times, for each ``(function, calls)``): a slow spell
    of the shared machine then falls on all of them alike."""
    times = [[] for _ in functions]
    for _ in range(rounds):
        for spent, (function, calls) in zip(times, functions, strict=True):
            for _ in range(calls):
                start = time.perf_counter()
                function()
                spent.append(time.perf_counter() - start)
    return [pick(spent) for spent in times]


def first_call_seconds(cache_dir=None):
    """Time of the first ``simulate`` in a fresh process (a compile if `cache_dir` is empty)."""
    environment = dict(os.environ, **({"NUMBA_CACHE_DIR": cache_dir} if cache_dir else {}))
    code = FIRST_CALL.format(path=str(EXAMPLES / "paper.toml"))
    output = subprocess.run([sys.executable, "-c", code], env=environment, check=True,
                            capture_output=True, text=True).stdout
    return float(output.split()[-1])


def paper_seconds(cache_dir):
    """Wall time of ``softfall paper`` in a fresh process with numba's cache in `cache_dir`."""
    with tempfile.TemporaryDirectory() as folder:
        environment = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "softfall", "paper", "--out", folder + "/report"],
                       env=environment, check=True, capture_output=True)
        return time.perf_counter() - start


def stage_breakdown(scenario, rounds=300):
    """{kind of stage: (seconds, stages, steps or pieces)} of one run of `scenario`, the engine
    carried by its driver's ``advance`` from Python, one stage a call, each call timed (the least
    of `rounds` runs: a shared machine's noise only adds) less the least cost of a call (of a
    compiled function of the same arrays that does nothing)."""
    from numba import njit

    from softfall.engine import driver, layout
    from softfall.fast import FALL_FIELDS, SAMPLE_FIELDS, load_engine, parameters_of, quadrature

    nothing = njit(lambda p, nodes, weights, falls, samples, state, y, work: None)
    load_engine()
    names = {layout.SINKAGE: "sinkage", layout.ELASTIC: "elastic", layout.DWELL: "dwell"}
    row = parameters_of(scenario)
    nodes, weights = quadrature(scenario.soil.n, scenario.options.force_law)
    falls = np.full((scenario.run.max_falls, len(FALL_FIELDS)), np.nan)
    samples = np.empty((0, len(SAMPLE_FIELDS)))
    spent, calls, kinds, steps = [], [], [], []
    for _ in range(rounds):
        state, y = np.zeros(layout.STATE_SIZE), np.zeros(6)
        work = np.zeros((layout.WORK_ROWS, 6))
        driver.start_case(row, falls, state, y, work)
        start = time.perf_counter()
        nothing(row, nodes, weights, falls, samples, state, y, work)
        calls.append(time.perf_counter() - start)
        times = []
        while state[layout.S_STAGE] != layout.DONE:
            stage, before = int(state[layout.S_STAGE]), state[layout.S_STEPS]
            start = time.perf_counter()
            driver.advance(row, nodes, weights, falls, samples, state, y, work)
            times.append(time.perf_counter() - start)
            if len(spent) == 0:
                kinds.append(names.get(stage, "flight"))
                steps.append(state[layout.S_STEPS] - before)
        spent.append(times)
    least = np.min(np.array(spent), axis=0) - min(calls)
    return {kind: (sum(t for t, k in zip(least, kinds, strict=True) if k == kind),
                   kinds.count(kind),
                   int(sum(n for n, k in zip(steps, kinds, strict=True) if k == kind)))
            for kind in dict.fromkeys(kinds)}


def worst_error(result, truth):
    return max(float(np.nanmax(np.abs(result[c] - truth[c]) / np.abs(truth[c])))
               for c in ("sinkage_max [m]", "force_max [N]", "work_soil [J]"))


def with_rtol(scenario, rtol):
    return replace(scenario, run=replace(scenario.run, rtol=rtol))


def main():
    from softfall import load_scenario, simulate
    from softfall.batch import available_cores, simulate_many
    from softfall.fast import case_arrays, simulate_rows
    from softfall.sweep import load_sweep

    with tempfile.TemporaryDirectory() as empty:
        compile_time = first_call_seconds(empty)
    print(f"JIT: full compile {compile_time:.1f} s (once, then cached on disk); first call in a "
          f"fresh process with the cache warm {first_call_seconds():.2f} s")

    base = load_scenario(EXAMPLES / "paper.toml")
    simulate(base)
    truth = simulate(with_rtol(base, 1e-13), engine="reference").falls
    print(f"\nsingle case, paper scenario ({len(truth)} falls); accuracy = largest relative error "
          "per fall against the reference at rtol 1e-13")
    print(f"{'rtol':>6} {'reference':>11} {'fast':>9} {'ratio':>6}  {'simulate()':>10} "
          f"{'ratio':>6}  {'accuracy: reference':>20} {'fast':>8}")
    for rtol in (1e-8, 1e-9, 1e-10):
        scenario = with_rtol(base, rtol)
        arrays = case_arrays(scenario)
        reference, core, whole = timed(
            [(lambda: simulate(scenario, engine="reference"), 1),  # noqa: B023
             (lambda: simulate_rows(*arrays), 60),  # noqa: B023
             (lambda: simulate(scenario), 6)], rounds=5)  # noqa: B023
        errors = [worst_error(simulate(scenario, engine=engine).falls, truth)
                  for engine in ("reference", "fast")]
        print(f"{rtol:>6.0e} {reference * 1e3:>8.1f} ms {core * 1e6:>6.0f} us "
              f"{reference / core:>5.0f}x  {whole * 1e3:>7.2f} ms {reference / whole:>5.0f}x  "
              f"{errors[0]:>20.1e} {errors[1]:>8.1e}")

    _, grid, _ = load_sweep(EXAMPLES / "sweep.toml")
    batches = {"paper case x 10,000": pd.DataFrame({"drop_height": np.full(10_000,
                                                                           base.drop_height)}),
               "examples/sweep.toml grid": grid}
    cores = available_cores()
    print(f"\nbatch: simulate_many on 10,000 cases, cases/s (best of 3) on 1 and {cores} threads")
    for rtol in (1e-8, 1e-10):
        scenario = with_rtol(base, rtol)
        simulate_many(scenario, grid.iloc[:50])
        for name, cases in batches.items():
            seconds = timed([(lambda threads=threads: simulate_many(scenario, cases,  # noqa: B023
                                                                    workers=threads), 1)
                             for threads in (1, cores)], rounds=3, pick=min)
            rates = [len(cases) / spent for spent in seconds]
            print(f"  rtol {rtol:g}, {name:<26} {rates[0]:>8,.0f} (1 thread) {rates[1]:>8,.0f} "
                  f"({cores} threads)")

    print("\nwhere the paper case's time goes at rtol 1e-10 (the engine carried stage by stage, "
          "each timed: least of 300, less a call's cost)")
    for kind, (seconds, stages, steps) in stage_breakdown(with_rtol(base, 1e-10)).items():
        unit = "DOP853 steps" if kind in ("sinkage", "elastic") else "closed-form pieces"
        print(f"  {kind:<8} {seconds * 1e6:>6.1f} us in {stages:>3} stages, {steps:>4} {unit} "
              f"({seconds / steps * 1e9:.0f} ns each)")

    print()
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import bench_simulate

    bench_simulate.main()

    with tempfile.TemporaryDirectory() as cache:
        cold = paper_seconds(cache)
        warm = paper_seconds(cache)
    print(f"\nfirst 'softfall paper' of a fresh install (empty compile cache): {cold:.1f} s wall "
          f"(target <= 30 s); with the cache warm: {warm:.1f} s")


if __name__ == "__main__":
    main()
