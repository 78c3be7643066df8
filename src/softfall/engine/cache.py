"""Numba keys a cached function by its own source file alone: an edit to a helper in another
file would leave its callers' cached machine code stale, and silently wrong. So the engine's
caches are keyed here by all of its sources: when any has changed since the caches were
written, every cache of the engine is flushed and it compiles anew."""

import hashlib
from pathlib import Path
from types import ModuleType, SimpleNamespace

from numba.core.dispatcher import Dispatcher

STAMP = "softfall-engine.sha256"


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
