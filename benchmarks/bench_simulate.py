"""What ``softfall.simulate()`` costs above the compiled engine, measured here. Not a test.

On the paper scenario, timed in turns (rounds of N calls of each, so that a slow spell of the
shared machine falls on all alike), median per call:

* ``simulate(scenario)``: the whole public call, the result's warnings raised;
* the engine's own time: the compiled kernel ``simulate_rows`` alone, called as ``simulate``
  calls it (same parameter row, quadrature, fall and sample arrays);
* their difference, the cost of checking the scenario and building the result (target
  <= 0.3 ms);
* for the record, what reading the tables then costs: ``simulate`` followed by ``.falls``, and
  by all three tables (built on first access).

Run: ``python benchmarks/bench_simulate.py`` (a few seconds once the engine is compiled).
"""

import statistics
import time
import warnings
from pathlib import Path

warnings.simplefilter("ignore")
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def in_turns(functions: dict, rounds: int = 40, calls: int = 25) -> dict:
    """Median wall time [s] of one call of each function, called `calls` times each in turn."""
    spent = {name: [] for name in functions}
    for _ in range(rounds):
        for name, function in functions.items():
            for _ in range(calls):
                start = time.perf_counter()
                function()
                spent[name].append(time.perf_counter() - start)
    return {name: statistics.median(times) for name, times in spent.items()}


def main() -> None:
    from softfall import load_scenario, simulate
    from softfall.fast import case_arrays, simulate_rows

    scenario = load_scenario(EXAMPLES / "paper.toml")
    result = simulate(scenario)  # compiles or loads the engine
    arrays = case_arrays(scenario, 4096)

    def all_tables():
        run = simulate(scenario)
        return run.falls, run.timeseries, run.energy

    times = in_turns({
        "simulate()": lambda: simulate(scenario),
        "engine": lambda: simulate_rows(*arrays),
        "simulate() + .falls": lambda: simulate(scenario).falls,
        "simulate() + all tables": all_tables,
    })
    above = times["simulate()"] - times["engine"]
    print(f"simulate(), paper case ({len(result.falls)} falls, {len(result.timeseries)} samples),"
          f" median of {40 * 25} calls each, in turns:")
    for name, seconds in times.items():
        print(f"  {name:<26} {seconds * 1e3:8.3f} ms")
    print(f"  simulate() above the engine {above * 1e3:8.3f} ms (target <= 0.3 ms)")


if __name__ == "__main__":
    main()
