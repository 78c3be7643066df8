"""The engine's compiled code on disk, and how it gets there.

Numba keys a cached function by its own source file alone: an edit to a helper in another
file would leave its callers' cached machine code stale, and silently wrong. So the engine's
caches are keyed here by all of its sources: when any has changed since the caches were
written, every cache of the engine is flushed and it compiles anew. No function of the engine
is compiled when it is imported (none has its signature in its decorator), so that the flush
comes before any compiled code is loaded.

A compile on an empty cache runs in parts, two at once (:func:`compile_stages`)."""

import hashlib
import os
import subprocess
import sys
from pathlib import Path
from types import ModuleType, SimpleNamespace

from numba.core.dispatcher import Dispatcher

STAMP = "softfall-engine.sha256"


def is_cached(dispatcher: Dispatcher) -> bool:
    """Whether `dispatcher` has compiled code on disk (its cache's index lists some): if not,
    its first call compiles it."""
    return bool(dispatcher._cache._cache_file._load_index())


def flush_if_stale(modules: list[ModuleType]) -> None:
    """Flush the disk caches of the compiled functions of `modules` unless they were written
    for these exact sources (a stamp of their digest is kept beside the caches)."""
    sources = sorted({Path(module.__file__).resolve() for module in modules})
    digest = hashlib.sha256(b"".join(path.read_bytes() for path in sources)).hexdigest()
    values = [value for module in modules for value in vars(module).values()]
    values += [inner for value in values if isinstance(value, SimpleNamespace)
               for inner in vars(value).values()]  # (softfall.equations.compiled)
    caches = [value._cache for value in values
              if isinstance(value, Dispatcher) and value._cache.cache_path]
    stamps = {Path(cache.cache_path) / STAMP for cache in caches}
    if all(stamp.is_file() and stamp.read_text() == digest for stamp in stamps):
        return
    for cache in caches:
        cache.flush()
    for stamp in stamps:
        try:
            stamp.parent.mkdir(parents=True, exist_ok=True)
            stamp.write_text(digest)
        except OSError:  # a read-only install: numba then caches elsewhere or not at all
            pass


def parts():
    """The engine's stages in two parts of about equal compile time that share little (the
    integrated stages, with DOP853 and the force law; flight, dwell and a case's start), each
    as (function, argument types, fixed) in the order to compile them. A fixed function is
    compiled for those types alone: called with constants, numba would otherwise compile a
    variant for each (the root finder took seven)."""
    from . import contact, dop853, driver, events, records, stages

    root = (events.root, events.ROOT_TYPES, True)
    return [[root, (dop853.rhs, dop853.RHS_TYPES, True),
             (stages.sinkage_stage, stages.STAGE_TYPES, False),
             (stages.elastic_stage, stages.STAGE_TYPES, False)],
            [root, (contact.soil_of_fall, contact.SOIL_OF_FALL_TYPES, True),
             (records.interior_samples, records.INTERIOR_SAMPLES_TYPES, True),
             (stages.flight_leg, stages.FLIGHT_LEG_TYPES, True),
             (stages.flight_stage, stages.STAGE_TYPES, False),
             (stages.dwell_stage, stages.STAGE_TYPES, False),
             (driver.start_case, driver.START_CASE_TYPES, False)]]


def compile_part(part: int) -> None:
    """Compile part `part` of :func:`parts` into the disk cache (from it, where it is there)."""
    for function, argument_types, fixed in parts()[part]:
        if argument_types not in function.overloads:
            function.compile(argument_types)
        if fixed:
            function.disable_compile()


def compile_stages() -> None:
    """Compile the engine's stages into the disk cache, where the machine has two cores in two
    processes at once (part 1 of :func:`parts` in a child process; numba compiles under a
    lock, so threads would not help): the driver, compiled next, then finds them there. On two
    cores the whole compile takes ~15 s instead of ~23 s. If the child fails, this process
    compiles its part after its own."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    if (cores or 1) < 2:
        compile_part(0)
        compile_part(1)
        return
    source_root = str(Path(__file__).resolve().parents[2])  # the softfall this process runs
    path = os.pathsep.join(filter(None, [source_root, os.environ.get("PYTHONPATH")]))
    child = subprocess.Popen(
        [sys.executable, "-c", "from softfall.engine import cache; cache.compile_part(1)"],
        env=dict(os.environ, PYTHONPATH=path), stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        compile_part(0)
    except BaseException:  # (Ctrl-C too: the child stops with this process)
        child.kill()
        child.wait()
        raise
    if child.wait() != 0:
        compile_part(1)
