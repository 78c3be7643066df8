"""The engine's compiled code on disk, and how it gets there.

Numba keys a cached function by its own source file alone: an edit to a helper in another
file would leave its callers' cached machine code stale, and silently wrong. So the engine's
caches are keyed here by all of its sources: when any has changed since the caches were
written, every cache of the engine is flushed and it compiles anew. No function of the engine
is compiled when it is imported (none has its signature in its decorator), so that the flush
comes before any compiled code is loaded.

A compile on an empty cache runs in parts, two at once (:func:`compile_stages`)."""

import hashlib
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
    variant for each (the root finder took seven). What both parts call (the root finder, the
    force law, the equations) is compiled in both, into the same cache files: numba writes its
    index without a lock, which is safe only because both write the same entries (the same
    argument types), so a helper shared by the parts must be called alike in both."""
    from . import contact, dop853, driver, events, records, stages

    root = (events.root, events.ROOT_TYPES, True)
    return [[root, (dop853.rhs, dop853.RHS_TYPES, True),
             (stages.sinkage_stage, stages.STAGE_TYPES, False),
             (stages.elastic_stage, stages.STAGE_TYPES, False)],
            [root, (contact.soil_of_fall, contact.SOIL_OF_FALL_TYPES, True),
             (contact.shortest_periods, contact.SHORTEST_PERIODS_TYPES, False),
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
    cores the whole compile takes 19.5-21.1 s instead of 25.0-27.9 s. If the child fails (its
    error is shown), this process compiles its part after its own; Ctrl-C stops both."""
    from ..batch import available_cores

    if available_cores() < 2:
        compile_part(0)
        compile_part(1)
        return
    # the child runs this very file's engine: -P keeps the working folder off its path, and
    # the folder holding this softfall goes last (ahead of the standard library, a site folder
    # could shadow it); if another softfall comes first, the child stops at once
    root, here = str(Path(__file__).resolve().parents[2]), str(Path(__file__).resolve())
    code = (f"import sys, pathlib; sys.path.append({root!r}); from softfall.engine import cache; "
            f"sys.exit(3) if str(pathlib.Path(cache.__file__).resolve()) != {here!r} "
            "else cache.compile_part(1)")
    child = subprocess.Popen([sys.executable, "-P", "-c", code], stdin=subprocess.DEVNULL,
                             stdout=subprocess.DEVNULL)
    try:
        compile_part(0)
        failed = child.wait() != 0
    except BaseException:  # (Ctrl-C too)
        child.kill()
        child.wait()
        raise
    if failed:
        compile_part(1)
