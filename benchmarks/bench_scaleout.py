"""Scale-out, measured here: a study on the thread pool vs a 2-process Dask LocalCluster, the
per-task overhead, the Zarr store's write rate, and the cost of 1e8 cases on N workers. Not a
test.

The study is the paper scenario with the drop height varied (1e6 cases by default), reduced per
case to the first fall's max sinkage and force, the number of falls and the rut after the last
fall (as a sensitivity or uq study keeps). Each part prints its numbers; the last block is the
scaling estimate built from them. The machine's other load is not controlled: run it when the
machine is quiet, and read the threads/cluster ratio rather than the absolute times.

Run: ``python benchmarks/bench_scaleout.py [cases [rounds]]`` (about ten minutes for 1e6 cases
and one round on 2 cores); ``--cold``: instead, the workers' compile when
numba's cache is cold for them.
"""

import resource
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

import softfall
from softfall import scaleout
from softfall.batch import case_matrix
from softfall.fast import load_engine

warnings.simplefilter("ignore")
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def first_fall(dataset: xr.Dataset) -> xr.Dataset:
    """What a study keeps of each case."""
    last = (dataset["falls"] - 1).clip(min=0)
    first = dataset.isel(fall=0).drop_vars("fall")
    return xr.Dataset({"sinkage_first": first["sinkage_max"], "force_first": first["force_max"],
                       "falls": dataset["falls"],
                       "rut_last": dataset["rut_depth"].isel(fall=last).drop_vars("fall")})


def _noop(value):
    return value


def task_overhead(tasks: int = 400) -> float:
    """Seconds a no-op task costs, round trip, on a 2-process LocalCluster (submitted as
    run_study does: a few in flight a worker)."""
    from distributed import Client, LocalCluster, as_completed

    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        client.submit(_noop, 0).result()
        start = time.perf_counter()
        waiting = iter(range(tasks))
        finished = as_completed([client.submit(_noop, i, pure=False) for i, _ in
                                 zip(waiting, range(4), strict=False)])
        for _ in finished:
            for following in zip(waiting, range(1), strict=False):
                finished.add(client.submit(_noop, following[0], pure=False))
        return (time.perf_counter() - start) / tasks


def worker_start() -> tuple[float, float]:
    """(seconds to start a 2-process LocalCluster, seconds for each worker to load the compiled
    engine from numba's warm disk cache)."""
    from distributed import Client, LocalCluster

    start = time.perf_counter()
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        started = time.perf_counter()
        client.run(load_engine)
        loaded = time.perf_counter()
    return started - start, loaded - started


#: Run in a fresh interpreter: a worker process started by "spawn" imports its parent's main
#: module, and this one imports softfall (hence numba, with its cache dir) before Dask sets
#: the worker's environment.
COLD = """
import tempfile, time
from distributed import Client, LocalCluster
with tempfile.TemporaryDirectory() as cache, \\
        LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None,
                     env={"NUMBA_CACHE_DIR": cache}) as cluster, Client(cluster) as client:
    from softfall.fast import load_engine
    start = time.perf_counter()
    client.run(load_engine)
    print(time.perf_counter() - start)
"""


def cold_worker_start() -> float:
    """Seconds for the 2 workers of a new LocalCluster to get the compiled engine when numba's
    cache is cold for them (an empty NUMBA_CACHE_DIR: each compiles it, at the same time)."""
    import subprocess

    done = subprocess.run([sys.executable, "-c", COLD], capture_output=True, text=True,
                          check=True)
    return float(done.stdout.split()[-1])


def _cpu() -> float:
    """CPU seconds of this process and of its ended children (a local cluster's workers)."""
    return sum(resource.getrusage(who).ru_utime + resource.getrusage(who).ru_stime
               for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))


def timed_study(base, cases, scheduler, folder, chunk_cases=None):
    """(seconds, CPU seconds, dataset) of a study into a new store in `folder` (the CPU time
    counts a local cluster's workers: they end with the study)."""
    start, cpu = time.perf_counter(), _cpu()
    result = scaleout.run_study(base, cases, scheduler=scheduler, reduce=first_fall,
                                store=folder / "study.zarr",
                                chunk_cases=chunk_cases, overwrite=True)
    return time.perf_counter() - start, _cpu() - cpu, result


def chunk_overhead(base, cases, folder, small, large):
    """Best-of-2 seconds of `cases` in chunks of `small` and of `large` cases on a running
    2-process LocalCluster, given to run_study by its address (no start in the times)."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
        times = {small: [], large: []}
        for size in (small, large, small, large):
            times[size].append(timed_study(base, cases, cluster.scheduler_address, folder,
                                           size)[0])
    return min(times[small]), min(times[large])


def write_rate(base, folder, chunk_cases):
    """(seconds a chunk's write takes, bytes of it) for the reduced and the whole per-fall
    result of `chunk_cases` cases, written into a store as run_study writes."""
    import zarr

    cases = pd.DataFrame({"drop_height": np.linspace(0.02, 0.5, 8 * chunk_cases)})
    rows = case_matrix(base, cases)
    rates = {}
    for name, reduce in (("reduced", first_fall), ("whole", None)):
        study = scaleout._Study(rows, cases, chunk_cases, 8, reduce)
        result = scaleout.run_chunk(rows[:chunk_cases], cases[:chunk_cases], 0, 8, reduce,
                                    workers=2)
        store = folder / f"write-{name}.zarr"
        scaleout._create_store(store, study, result)
        group = zarr.open_group(store, mode="r+", zarr_format=2)
        start = time.perf_counter()
        for chunk in range(study.chunks):
            scaleout._write_chunk(group, study, chunk, result)
        seconds = (time.perf_counter() - start) / study.chunks
        kept = result.drop_vars([n for n in result.coords if str(n).startswith("input_")])
        rates[name] = seconds, kept.nbytes
    return rates


def _timed(work) -> float:
    start = time.perf_counter()
    work()
    return time.perf_counter() - start


def main(count: int = 1_000_000, rounds: int = 1) -> None:
    base = softfall.load_scenario(EXAMPLES / "paper.toml")
    load_engine()
    chunk = scaleout.chunk_size_of(count)
    cases = pd.DataFrame({"drop_height": np.linspace(0.02, 0.5, count)})
    print(f"study: {count:,} cases of the paper scenario (drop height varied), "
          f"{chunk:,} cases a chunk, {scaleout.available_cores()} cores")

    overhead = task_overhead()
    print(f"per-task overhead (no-op task, 2-process LocalCluster): {overhead * 1e3:.2f} ms")
    started, loaded = worker_start()
    print(f"LocalCluster of 2 started in {started:.2f} s; each worker loaded the compiled engine "
          f"from the warm cache in {loaded:.2f} s")

    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        times = {"threads": [], "local:2": []}
        for _ in range(rounds):  # in turns: the shared machine's load changes over minutes
            for scheduler, seconds in times.items():
                took, cpu, result = timed_study(base, cases, scheduler, folder)
                seconds.append((took, cpu))
                print(f"{scheduler:8s}: {took:7.1f} s  {count / took:9,.0f} cases/s; "
                      f"{cpu:7.1f} CPU s, {cpu / count * 1e6:.0f} us a case"
                      + ("  (cluster start included)" if scheduler != "threads" else ""))
                if scheduler == "threads":
                    by_threads = result.load()
                else:
                    same = all(np.array_equal(by_threads[v], result[v], equal_nan=True)
                               for v in by_threads.data_vars)
                    print(f"  the same numbers as the threads': {same}")
        pairs = list(zip(times["threads"], times["local:2"], strict=True))
        print("cluster/threads, by round: wall time "
              + ", ".join(f"{c[0] / t[0]:.3f}" for t, c in pairs) + "; CPU time "
              + ", ".join(f"{c[1] / t[1]:.3f}" for t, c in pairs))
        fixed = min(_timed(lambda: scaleout.run_chunk(
            case_matrix(base, cases[:1]), cases[:1], 0, 8, first_fall)) for _ in range(5))
        print(f"a chunk's fixed cost on its worker (one case: rows, dataset, reduction): "
              f"{fixed * 1e3:.1f} ms")
        small, sample = max(100, chunk // 20), cases.iloc[:4 * chunk]
        fine, coarse = chunk_overhead(base, sample, folder, small, chunk)
        extra = len(sample) // small - len(sample) // chunk
        print(f"running LocalCluster of 2 (by address), {len(sample):,} cases in chunks of "
              f"{small:,} vs {chunk:,} (best of 2): {fine:.2f} s vs {coarse:.2f} s: "
              f"{(fine - coarse) / extra * 2 * 1e3:.1f} ms a chunk of overhead (a worker's time; "
              "scheduling, transfer, reduction and the driver's write included; at this size "
              "the machine's noise can exceed it)")

        rates = write_rate(base, folder, chunk)
        for what, (seconds, size) in rates.items():
            print(f"store write, {what} result: {seconds * 1e3:.1f} ms a chunk of {chunk:,} "
                  f"cases ({size / 2**20:.2f} MiB): {chunk / seconds:,.0f} cases/s, "
                  f"{size / seconds / 2**20:.0f} MiB/s")

    per_case = min(cpu for _, cpu in times["threads"]) / count  # CPU time a case
    per_chunk = per_case * chunk
    write = rates["reduced"][0]
    chunks = -(-100_000_000 // chunk)
    print(f"\nscaling estimate for 1e8 cases ({chunks:,} chunks of {chunk:,}): a chunk costs "
          f"{per_chunk:.2f} s of one core ({per_case * 1e6:.0f} us a case, measured above) plus "
          f"{(overhead + fixed) * 1e3:.1f} ms (scheduling and the chunk's fixed cost); the "
          f"driver writes a reduced chunk in {write * 1e3:.0f} ms, so it keeps up with up to "
          f"{per_chunk / write:.0f} workers.")
    for workers in (2, 16, 64, 256):
        compute = chunks * (per_chunk + overhead + fixed) / workers
        hours = max(compute, chunks * write) / 3600
        print(f"  {workers:4d} workers: {hours:6.2f} h"
              + ("  (bound by the driver's writes)" if chunks * write > compute else ""))


if __name__ == "__main__":
    if sys.argv[1:] == ["--cold"]:  # a minute or more of both cores: asked for separately
        print(f"2 workers with a cold cache got the compiled engine in {cold_worker_start():.1f} s")
    else:
        main(*(int(float(argument)) for argument in sys.argv[1:3]))
