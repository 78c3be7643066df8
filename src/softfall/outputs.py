"""Where outputs go: checked before any work starts, written atomically, never half a set.

Every command that writes files first calls :func:`prepare_outputs` with the folder and the
names it will write: the folder must be a folder (or creatable), writable and not full, and
names that exist are refused unless ``force`` is given; a folder holding part of a set says so.
The set is then written by :func:`write_set` (one file: :func:`write_atomically`): each file to
a hidden temporary name tagged with the writer's process id, flushed to disk, and all renamed
into place once all are complete. Temporary files that a killed run left behind are recognised
by that tag and removed by the next run into the folder.
"""

import contextlib
import errno
import os
import re
import shutil
import signal
import threading
import uuid
from collections.abc import Iterator
from pathlib import Path

from .errors import SoftfallInputError

#: The tag of a temporary file: ``.<final name>.<pid>.<random>.partial``.
PARTIAL_SUFFIX = ".partial"
#: The name of the file that checks that a folder can be written.
PROBE = "softfall-probe"
#: Free space asked of an output folder's file system before any work starts [bytes].
MIN_FREE_BYTES = 16 * 2**20


def _existing_ancestor(path: Path) -> Path:
    """The nearest of `path` and its parents that exists, refusing one that is not a folder."""
    for candidate in (path, *path.parents):
        if candidate.exists():
            if not candidate.is_dir():
                raise SoftfallInputError(
                    f"output folder {str(path)!r}: {str(candidate)!r} is a file, not a folder")
            return candidate
    return Path(".")


def _probe_writable(folder: Path, shown: Path) -> None:
    """Create and remove a file in `folder`, so that a read-only or full disk is found now."""
    probe = folder / f".{PROBE}.{os.getpid()}.{uuid.uuid4().hex}{PARTIAL_SUFFIX}"
    try:
        probe.touch(exist_ok=False)
        probe.unlink()
    except OSError as error:
        raise SoftfallInputError(
            f"output folder {str(shown)!r}: cannot write there ({error.strerror})") from None
    if shutil.disk_usage(folder).free < MIN_FREE_BYTES:
        raise SoftfallInputError(
            f"output folder {str(shown)!r}: less than {MIN_FREE_BYTES // 2**20} MiB free")


def _process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _temporary_pattern(name: str, tag_digits: int) -> re.Pattern:
    """The temporary names of `name` that a writer tags with its process id and a random hex
    tag of `tag_digits` digits (:func:`_temporary_name`, the probe's; a Linux process id has
    at most 7 digits)."""
    return re.compile(rf"\.{re.escape(name)}\.(\d{{1,7}})\.[0-9a-f]{{{tag_digits}}}"
                      rf"{re.escape(PARTIAL_SUFFIX)}")


def remove_stale_partials(folder: Path, names) -> list[Path]:
    """Remove the temporary files of runs that were killed while writing `names` into
    `folder` (and their probes): only names of softfall's own pattern whose process is gone."""
    removed = []
    if not folder.is_dir():
        return removed
    patterns = [_temporary_pattern(name, 12) for name in names]
    patterns.append(_temporary_pattern(PROBE, 32))
    for entry in folder.glob(f".*{PARTIAL_SUFFIX}"):
        for pattern in patterns:
            match = pattern.fullmatch(entry.name)
            if match and not _process_alive(int(match.group(1))):
                entry.unlink(missing_ok=True)
                removed.append(entry)
                break
    return removed


def prepare_outputs(out_dir, names, force: bool = False) -> list[Path]:
    """Check that the files `names` can be written into `out_dir`, before any work is done.

    Refuses (one line, :class:`SoftfallInputError`) a folder that is a file or lies under one,
    that cannot be written or is full, and any of `names` that exists unless `force`; when only
    part of the set exists, the message says the set is incomplete. Removes the temporary files
    of killed runs. Creates nothing. Returns the target paths.
    """
    out_dir = Path(out_dir)
    try:
        folder = _existing_ancestor(out_dir)
        targets = [out_dir / name for name in names]
        for target in targets:
            if target.is_dir():
                raise SoftfallInputError(
                    f"output {str(target)!r} is a folder; it must be a file name")
        remove_stale_partials(out_dir, names)
        existing = [target for target in targets if target.exists() or target.is_symlink()]
    except OSError as error:  # (a name too long, say)
        raise SoftfallInputError(f"output folder {str(out_dir)!r}: {error.strerror}") from None
    if existing and not force:
        missing = [target.name for target in targets if target not in existing]
        incomplete = (f"; the set is incomplete ({', '.join(missing)} missing: an earlier run "
                      "was interrupted?)" if missing else "")
        raise SoftfallInputError(f"output {str(existing[0])!r} exists{incomplete}; refusing to "
                                 "overwrite (use --force)")
    _probe_writable(folder, out_dir)
    return targets


def _temporary_name(target: Path) -> Path:
    return target.with_name(
        f".{target.name}.{os.getpid()}.{uuid.uuid4().hex[:12]}{PARTIAL_SUFFIX}")


@contextlib.contextmanager
def interrupts_held() -> Iterator[None]:
    """Hold a Ctrl-C (SIGINT) that comes during the block until its end, where it is raised
    (KeyboardInterrupt): a write (a store's chunk, a set's renames) is never cut halfway by
    it; under the default action (SIG_DFL) it then ends the process. (Only in the main
    thread, where Python handles signals, and where Python set the handler: one set by C, which
    Python cannot put back, is left alone.)"""
    previous = signal.getsignal(signal.SIGINT)
    if threading.current_thread() is not threading.main_thread() or previous is None:
        yield
        return
    caught = []
    signal.signal(signal.SIGINT, lambda number, frame: caught.append(frame))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if caught and callable(previous):
        previous(signal.SIGINT, caught[0])
    elif caught and previous == signal.SIG_DFL:
        signal.raise_signal(signal.SIGINT)


class InterruptedAfterWriting(KeyboardInterrupt):
    """A Ctrl-C that came while a set's files were renamed into place: held until the set was
    whole, then raised (so the set is there, and the command stops)."""


def write_set(writers: dict) -> None:
    """Write a set of files: ``{target path: write}``, each ``write(temporary_path)``.

    Every file is first written whole under a hidden temporary name beside its target, tagged
    with this process's id (a killed run's leftovers are recognisable), and flushed to disk; only
    when all are written are they renamed into place, so an interrupted run leaves none of the
    set under its final name; a Ctrl-C while they are renamed is held until all are, and then
    raised as :class:`InterruptedAfterWriting`. The targets' folders are made as needed (and
    removed again, if empty, when the set is not written). `write` creates its file itself, so
    the file gets the mode ``open()`` gives (the umask applies).
    """
    temporaries = {Path(target): _temporary_name(Path(target)) for target in writers}
    made, renamed = _folders_made_for(temporaries), False
    try:
        for target, write in writers.items():
            temporary = temporaries[Path(target)]
            write(temporary)
            with open(temporary, "rb") as handle:
                os.fsync(handle.fileno())
        with interrupts_held():  # (all renamed, or none)
            for target, temporary in temporaries.items():
                os.replace(temporary, target)
            renamed = True
    except KeyboardInterrupt:
        if renamed:
            raise InterruptedAfterWriting from None
        raise
    except OSError as error:
        if error.errno == errno.ENOSPC:
            raise SoftfallInputError("output: no space left on the disk") from None
        raise
    finally:
        for temporary in temporaries.values():
            temporary.unlink(missing_ok=True)
        for folder in made if not renamed else ():  # (no empty folder of a set not written)
            with contextlib.suppress(OSError):
                folder.rmdir()


def _folders_made_for(paths) -> list[Path]:
    """Make the folders that `paths` go into; returns those made, deepest first."""
    made = []
    for folder in sorted({path.parent for path in paths}, key=lambda p: len(p.parts)):
        for candidate in (*reversed(folder.parents), folder):
            if not candidate.exists():
                candidate.mkdir()
                made.append(candidate)
    return made[::-1]


def write_atomically(target: Path, write) -> None:
    """Write one file as :func:`write_set` does: ``write(temporary_path)``, then rename."""
    write_set({target: write})
