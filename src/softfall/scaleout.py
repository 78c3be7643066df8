"""Studies of many cases in chunks, on threads or a Dask cluster, streamed into a Zarr store that
a killed study resumes from.

:func:`run_study` cuts a table of cases into chunks of :data:`CHUNK_CASES` (one task each: the
compiled batch kernel runs a chunk's cases one after another on one core), runs them on the
scheduler asked for, and reduces each chunk's per-fall dataset to what is kept:

- ``threads``: a thread pool over this machine's cores (the kernel releases the GIL); no
  cluster is started.
- ``local:N``: a :class:`dask.distributed.LocalCluster` of N worker processes, one thread each.
- ``tcp://host:port``: the scheduler of an existing Dask cluster (its workers must have
  softfall installed).

Only this process (the driver) writes the store: each chunk's reduced result goes into its
region of the Zarr store as it arrives, then the chunk is marked complete in the store's
``chunk_complete`` array. A study killed at any point (SIGKILL, Ctrl-C, a lost node) leaves a
store whose marked chunks are whole; ``resume=True`` checks that the study is the same (a
fingerprint of every case's engine parameters, the reduction's name and the chunk size, kept as
attributes of the store) and runs only the unmarked chunks. Every case runs alone, so the
numbers, and the store's files, do not depend on the scheduler, the chunk order or
interruptions.

Workers load the compiled engine from numba's on-disk cache (warmed by the driver first, on
this machine); a worker on another machine whose cache is cold compiles it once, about a
minute, before its first chunk.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import itertools
import os
import re
import shutil
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import click
import numpy as np
import pandas as pd

from . import fast
from .batch import available_cores, batch_dataset, case_matrix, case_table, run_rows
from .errors import SoftfallInputError
from .outputs import interrupts_held
from .rules import RULES

if TYPE_CHECKING:
    import xarray as xr

    from .scenario import Scenario

#: Cases in one task (and one Zarr chunk along ``case``). Besides its cases a task costs 10-30
#: ms on a local Dask cluster (scheduling, transfer, building and reducing its dataset, the
#: driver's write; benchmarks/bench_scaleout.py), beside 50-300 us a case: 20,000 cases, one to
#: six seconds of one core's work, keep that near 1 %, and a stopped study loses at most that
#: much work per worker.
CHUNK_CASES = 20_000
#: Fewest chunks a study is cut into when it is small (so that every core gets work).
MIN_CHUNKS = 16
#: The store's record of complete chunks (1: written whole).
RECORD = "chunk_complete"
#: What each attribute of a store's identity is, as an error names it.
IDENTITY = {"softfall_study": "cases", "softfall_reduce": "reduction",
            "softfall_chunk_cases": "chunk size", "softfall_cases": "number of cases"}
#: How long to wait for a scheduler given by address [s].
CONNECT_TIMEOUT = 5
SCHEDULER_HELP = "threads, local:N (N worker processes) or tcp://HOST:PORT (a Dask scheduler)"
_ADDRESS = re.compile(r"tcp://[^\s:/]+:\d{1,5}")


@dataclasses.dataclass(frozen=True)
class Scheduler:
    """A parsed ``--scheduler``: kind ``threads``, ``local`` (with `workers`) or ``address``."""

    kind: str
    workers: int = 0
    address: str = ""


def parse_scheduler(text: str) -> Scheduler:
    """The scheduler named by `text` (see :data:`SCHEDULER_HELP`), or a one-line error."""
    if text == "threads":
        return Scheduler("threads")
    if text.startswith("local:") and text[6:].isdigit() and 1 <= int(text[6:]) <= 1024:
        return Scheduler("local", workers=int(text[6:]))
    if _ADDRESS.fullmatch(text):
        return Scheduler("address", address=text)
    raise SoftfallInputError(f"--scheduler {text!r}: must be {SCHEDULER_HELP}, with "
                             "1 <= N <= 1024")


def _check_scheduler(context, parameter, value):
    try:
        parse_scheduler(value)
    except SoftfallInputError as error:
        raise click.BadParameter(str(error).removeprefix("--scheduler "), context,
                                 parameter) from None
    return value


def scheduler_option(function):
    """The ``--scheduler`` and ``--resume`` options of a command that runs a study."""
    function = click.option(
        "--resume", is_flag=True,
        help="Continue a study that was stopped (killed, Ctrl-C) into the store in --out: only "
             "its missing chunks run; the cases must be the same (checked).")(function)
    return click.option(
        "--scheduler", default="threads", show_default=True, callback=_check_scheduler,
        metavar="threads|local:N|tcp://HOST:PORT",
        help="Where the cases run: this machine's threads, a local Dask cluster of N worker "
             "processes, or an existing Dask scheduler's address.")(function)


def check_store(store: str | os.PathLike, *, force: bool = False, resume: bool = False) -> Path:
    """Check, before any work, that a study may write `store`: a new store, or (with `resume`)
    an existing study's store, or (with `force`) one to replace. Returns its path."""
    store = Path(store)
    try:
        exists = store.exists()
    except OSError as error:  # (a name too long, say)
        raise SoftfallInputError(f"store {str(store)!r}: {error.strerror}") from None
    if exists and not store.is_dir():
        raise SoftfallInputError(f"store {str(store)!r} is a file, not a Zarr store (folder)")
    if exists and not resume and not force:
        raise SoftfallInputError(f"store {str(store)!r} exists; refusing to overwrite (use "
                                 "--resume to continue it, or --force to start over)")
    if exists and not (store / ".zgroup").exists():
        raise SoftfallInputError(f"store {str(store)!r} is a folder but not a Zarr store; "
                                 "refusing to touch it")
    return store


def chunk_size_of(count: int) -> int:
    """The default cases per chunk of a study of `count` cases (it depends on nothing else, so
    that any scheduler writes the same store)."""
    return max(1, min(CHUNK_CASES, -(-count // MIN_CHUNKS)))


def run_chunk(rows: np.ndarray, cases: pd.DataFrame, first: int, width: int,
              reduce: Callable[[xr.Dataset], xr.Dataset] | None,
              workers: int = 1) -> xr.Dataset:
    """One chunk: the cases `rows` (engine parameters, numbered from `first`) run on `workers`
    threads, their per-fall dataset (`width` falls wide, as the whole study's) reduced by
    `reduce`."""
    falls, summary = run_rows(rows, workers=workers)
    falls = np.pad(falls, ((0, 0), (0, width - falls.shape[1]), (0, 0)))  # NaN-ed as unrun
    dataset = batch_dataset(cases.reset_index(drop=True), falls, summary)
    dataset = dataset.assign_coords(case=("case", np.arange(first, first + len(rows)),
                                           dataset["case"].attrs))
    return reduce(dataset) if reduce is not None else dataset


def _reduce_name(reduce) -> str:
    return "none" if reduce is None else f"{reduce.__module__}.{reduce.__qualname__}"


def _fingerprint(rows: np.ndarray, cases: pd.DataFrame) -> str:
    digest = hashlib.sha256(np.ascontiguousarray(rows).tobytes())
    digest.update(repr(list(cases.columns)).encode())
    return digest.hexdigest()


@dataclasses.dataclass(frozen=True)
class _Study:
    """What a study runs: checked engine rows, the cases, chunking and its identity."""

    rows: np.ndarray
    cases: pd.DataFrame
    chunk_cases: int
    width: int
    reduce: Callable | None

    @property
    def chunks(self) -> int:
        return -(-len(self.rows) // self.chunk_cases)

    def bounds(self, chunk: int) -> tuple[int, int]:
        low = chunk * self.chunk_cases
        return low, min(low + self.chunk_cases, len(self.rows))

    def size(self, chunk: int) -> int:
        low, high = self.bounds(chunk)
        return high - low

    def identity(self) -> dict:
        return {"softfall_study": _fingerprint(self.rows, self.cases),
                "softfall_reduce": _reduce_name(self.reduce),
                "softfall_chunk_cases": self.chunk_cases, "softfall_cases": len(self.rows)}


def _inputs(cases: pd.DataFrame) -> dict:
    """The case inputs as ``input_<column>`` coordinates (choices as strings)."""
    from .batch import input_attrs

    coords = {}
    for column in cases.columns:
        values = cases[column].to_numpy()
        if values.dtype == object:
            values = values.astype(str)
        coords[f"input_{column}"] = ("case", values, input_attrs(column))
    return coords


def _create_store(store: Path, study: _Study, sample: xr.Dataset) -> None:
    """A new store for `study`: every variable of `sample` (one chunk's reduced result) at the
    full number of cases, unwritten, chunked as the tasks; the inputs; the record, all 0."""
    import dask.array
    import xarray as xr

    from . import __version__

    count = len(study.rows)
    template = xr.Dataset(attrs={**sample.attrs, "softfall_version": __version__,
                                 **study.identity()})
    for name, variable in sample.variables.items():
        if name == "case" or str(name).startswith("input_"):
            continue
        if variable.dims[:1] == ("case",):
            shape = (count, *variable.shape[1:])
            lazy = dask.array.zeros(shape, dtype=variable.dtype,
                                    chunks=(study.chunk_cases, *variable.shape[1:]))
            template[name] = xr.Variable(variable.dims, lazy, variable.attrs)
        else:
            template[name] = variable
    template = template.assign_coords(case=("case", np.arange(count), sample["case"].attrs),
                                      **_inputs(study.cases))
    template[RECORD] = ("chunk", np.zeros(study.chunks, dtype=np.int8),
                        {"long_name": "chunk written whole (1) or not yet (0)"})
    encoding = {name: {"chunks": (study.chunk_cases, *template[name].shape[1:])}
                for name in template.variables if template[name].dims[:1] == ("case",)}
    encoding[RECORD] = {"chunks": (1,)}
    template.to_zarr(store, mode="w-", compute=False, encoding=encoding, consolidated=True,
                     zarr_format=2)


@contextlib.contextmanager
def lost_interrupts() -> Iterator[Callable[[], None]]:
    """Yields a check that raises KeyboardInterrupt if a Ctrl-C was lost in the block. Python
    cannot raise an exception out of a finalizer (``__del__``): one that came as it ran (an
    asyncio future's, as Dask's client lets one go) is printed, "Exception ignored in ...", a
    traceback, and the run goes on. Here such a KeyboardInterrupt is kept, unprinted, for the
    check (Python's other unraisable exceptions are handled as before). Only in the main
    thread, where Python handles signals (the hook is the process's)."""
    if threading.current_thread() is not threading.main_thread():
        yield lambda: None
        return
    lost = []
    previous = sys.unraisablehook

    def keep_interrupts(unraisable):
        if isinstance(unraisable.exc_value, KeyboardInterrupt):
            lost.append(unraisable.exc_value)
        else:
            previous(unraisable)

    def check():
        if lost:
            raise KeyboardInterrupt

    sys.unraisablehook = keep_interrupts
    try:
        yield check
    finally:
        sys.unraisablehook = previous


def _open_store(store: Path, study: _Study, resume: bool, keep_chunks: bool):
    """(zarr group, study, chunks to run) of `store`: a new one for `study`, or with `resume`
    an existing one, checked to hold the same study (with `keep_chunks`, in the store's chunk
    size) and cleaned of a killed write's temporary files."""
    import zarr

    if not (resume and store.exists()):
        shutil.rmtree(store, ignore_errors=True)
        _create_store(store, study, run_chunk(study.rows[:1], study.cases[:1], 0, study.width,
                                              study.reduce))
        return zarr.open_group(store, mode="r+", zarr_format=2), study, list(range(study.chunks))
    group = zarr.open_group(store, mode="r+", zarr_format=2)
    stored = group.attrs.get("softfall_chunk_cases")
    if keep_chunks and isinstance(stored, int) and stored >= 1:
        study = dataclasses.replace(study, chunk_cases=stored)
    held = {key: group.attrs.get(key) for key in study.identity()}
    differ = [IDENTITY[key] for key, value in study.identity().items() if held[key] != value]
    if differ:
        raise SoftfallInputError(
            f"--resume: store {str(store)!r} holds a different study (its {', '.join(differ)} "
            "differ); resume with the same cases, or start over with --force")
    if RECORD not in group:
        raise SoftfallInputError(f"--resume: store {str(store)!r} has no record of its chunks "
                                 "(its layout was cut short?); start over with --force")
    for leftover in store.rglob("*.partial"):  # a killed write's temporary file
        leftover.unlink()
    record = zarr.open_array(store / RECORD, mode="r", zarr_format=2)
    return group, study, [int(chunk) for chunk in np.flatnonzero(np.asarray(record[:]) == 0)]


def _write_chunk(group, study: _Study, chunk: int, result: xr.Dataset) -> None:
    """A chunk's result into its region of the store's zarr `group`, then its mark in the
    record (the arrays were laid out, and their encodings fixed, by :func:`_create_store`)."""
    low, high = study.bounds(chunk)
    for name, variable in result.variables.items():
        if variable.dims[:1] == ("case",) and name != "case" and not str(name).startswith(
                "input_"):
            group[str(name)][low:high] = variable.to_numpy()
    group[RECORD][chunk] = 1


def _on_threads(study: _Study, todo) -> Iterator[tuple[int, xr.Dataset]]:
    """(chunk, result) of each chunk in `todo`, in turn, each on all of this machine's cores
    (in small pieces, so that a Ctrl-C stops it within a fraction of a second)."""
    for chunk in todo:
        low, high = study.bounds(chunk)
        yield chunk, run_chunk(study.rows[low:high], study.cases[low:high], low, study.width,
                               study.reduce, workers=available_cores())


@contextlib.contextmanager
def _dask_client(scheduler: Scheduler) -> Iterator[object]:
    """A client of the scheduler (a new local cluster, or an address), with the compiled engine
    loaded on every worker; the client and the cluster are closed on the way out."""
    import logging

    from distributed import Client, LocalCluster

    cluster = None
    if scheduler.kind == "local":
        fast.load_engine()  # compiled here first if the cache is cold: the workers then load it
        cluster = LocalCluster(n_workers=scheduler.workers, threads_per_worker=1,
                               processes=True, dashboard_address=":0",  # (None still took
                               # Dask's port 8787, and clashed with any other cluster there)
                               silence_logs=logging.ERROR, preload=[__name__])
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler.address, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError) as error:
            raise SoftfallInputError(f"--scheduler {scheduler.address!r}: cannot reach the "
                                     f"scheduler ({error})".replace("\n", " ")) from None
    try:
        client.run(fast.load_engine)  # on each worker, once: from numba's cache when warm
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def dask_setup(worker) -> None:
    """Dask's preload hook, run as each worker process of a local cluster starts: a Ctrl-C at
    the terminal reaches the workers too, but the driver handles it (it closes the cluster), so
    the workers ignore it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _on_dask(client, study: _Study, todo) -> Iterator[tuple[int, xr.Dataset]]:
    """(chunk, result) of each chunk in `todo` as the cluster's workers finish them; a few
    chunks a worker are in flight at a time (the driver's memory holds only those); the rest
    are cancelled if the caller stops."""
    from distributed import as_completed

    waiting = iter(todo)
    in_flight = {}

    def submit(chunk):
        low, high = study.bounds(chunk)
        future = client.submit(run_chunk, study.rows[low:high], study.cases[low:high], low,
                               study.width, study.reduce, pure=False)
        in_flight[future] = chunk
        return future

    window = 2 * max(1, len(client.nthreads()))
    finished = as_completed([submit(chunk) for chunk in itertools.islice(waiting, window)])
    try:
        for future in finished:
            chunk = in_flight.pop(future)
            for following in itertools.islice(waiting, 1):
                finished.add(submit(following))
            yield chunk, future.result()
    finally:
        client.cancel(list(in_flight))


def run_study(base: Scenario, cases: pd.DataFrame, *, scheduler: str = "threads",
              store: str | os.PathLike | None = None, resume: bool = False,
              reduce: Callable[[xr.Dataset], xr.Dataset] | None = None,
              chunk_cases: int | None = None,
              progress: Callable[[int], object] | None = None,
              overwrite: bool = False) -> xr.Dataset:
    """Run every case (rows overriding `base`, as :func:`softfall.batch.simulate_many`) in
    chunks of `chunk_cases` (default :func:`chunk_size_of`) on `scheduler` (see
    :func:`parse_scheduler`).

    `reduce`, a picklable top-level function, maps one chunk's ``simulate_many`` Dataset (dims
    ``case``, ``fall``) to what is kept (dims ``case`` first, then any); None keeps it whole. With
    `store` (a Zarr folder), results stream into it as chunks finish; an existing store is
    refused unless `resume` (continue it: the same study, checked, else a one-line
    :class:`SoftfallInputError`; only the missing chunks run) or `overwrite` (start over).
    `progress` is called with the number of cases done.

    Returns the reduced dataset of all cases in case order, with the inputs as ``input_<column>``
    coordinates; read lazily from the store when there is one.
    """
    import xarray as xr

    parsed = parse_scheduler(scheduler)
    cases = case_table(cases)
    rows = case_matrix(base, cases)
    if chunk_cases is not None:
        chunk_cases = RULES["count"].check("chunk_cases", chunk_cases)
    study = _Study(rows, cases, int(chunk_cases or chunk_size_of(len(rows))),
                   int(rows[:, fast.P["max_falls"]].max(initial=1)), reduce)
    results = {}
    with contextlib.ExitStack() as stack:  # the cluster first: one out of reach stops here
        stop_if_interrupted = stack.enter_context(lost_interrupts())
        client = None if parsed.kind == "threads" else stack.enter_context(_dask_client(parsed))
        group, todo = None, list(range(study.chunks))
        if store is not None:
            store = check_store(store, force=overwrite, resume=resume)
            with interrupts_held():
                group, study, todo = _open_store(store, study, resume, chunk_cases is None)
        done = len(rows) - sum(study.size(chunk) for chunk in todo)
        if progress:
            progress(done)
        # closed on the way out before the client is (a chunk's generator left to the garbage
        # collector would cancel its futures on a closed client, printing a traceback)
        finished = stack.enter_context(contextlib.closing(
            _on_threads(study, todo) if client is None else _on_dask(client, study, todo)))
        for chunk, result in finished:
            if group is not None:
                with interrupts_held():
                    _write_chunk(group, study, chunk, result)
            else:
                results[chunk] = result
            done += study.size(chunk)
            if progress:
                progress(done)
            stop_if_interrupted()
    stop_if_interrupted()  # (one lost as the cluster closed)
    if store is not None:
        with interrupts_held():
            return xr.open_zarr(store, consolidated=True).drop_vars(RECORD)
    whole = xr.concat([results[chunk] for chunk in sorted(results)], dim="case",
                      data_vars="minimal", coords="minimal", compat="override", join="override")
    return whole.drop_vars([n for n in whole.coords if str(n).startswith("input_")]
                           ).assign_coords(_inputs(cases))


def chunk_option(function):
    """The ``--chunk-cases`` option of a command that runs a study."""
    return click.option(
        "--chunk-cases", type=click.IntRange(1, RULES["count"].high), default=None,
        help=f"Cases in one task and one chunk of the store [default: up to {CHUNK_CASES:,}; "
             f"fewer for a small study, so that it is cut in {MIN_CHUNKS} chunks at least]. "
             "A resumed study keeps its store's.")(function)
