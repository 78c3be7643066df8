"""Scale-out with the real parts: a Dask LocalCluster of 2 worker processes gives the thread
pool's store bit for bit; a sweep killed (SIGKILL) or stopped (Ctrl-C to its process group,
cluster and all) midway resumes to the store of an uninterrupted run, file for file; a resume
of another study is refused. The expected values are independent runs: the whole batch through
``simulate_many`` (no chunks, no store) and an uninterrupted sweep."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from click.testing import CliRunner

from softfall.batch import simulate_many
from softfall.cli import main
from softfall.scaleout import run_study
from softfall.sweep import plan_sweep, run_sweep

from helpers import EXAMPLES

#: 30,000 cases in 80 chunks: several seconds on 2 cores (each chunk written whole, per fall),
#: long enough to be stopped midway even when the machine is busy.
SPEC = """scenario = "{paper}"
[axes]
drop_height = {{ start = 0.02, stop = {top}, num = 150 }}
suspension_damping = {{ start = 0.0, stop = 400.0, num = 200 }}
"""
CHUNK = 375
CHUNKS = 80


def first_fall(dataset: xr.Dataset) -> xr.Dataset:
    """A reduction as a study keeps: the first fall's sinkage and the number of falls."""
    return xr.Dataset({"sinkage_first": dataset["sinkage_max"].isel(fall=0, drop=True),
                       "falls": dataset["falls"]})


def files_of(store):
    """Every file of a store (path inside it -> bytes)."""
    return {str(path.relative_to(store)): path.read_bytes()
            for path in sorted(store.rglob("*")) if path.is_file()}


def complete_chunks(store):
    """Chunks the store's record marks complete (its files, but a write's temporary)."""
    record = store / "chunk_complete"
    if not record.is_dir():
        return 0
    return sum(1 for p in record.iterdir()
               if not p.name.startswith(".") and not p.name.endswith(".partial"))


def test_a_local_cluster_of_two_processes_writes_the_threads_store_bit_for_bit(tmp_path, paper):
    rng = np.random.default_rng(3)
    cases = pd.DataFrame({"drop_height": rng.uniform(0.02, 0.5, 240),
                          "k_phi": rng.uniform(1.0e6, 1.8e6, 240),
                          "force_law": ["triangular", "bekker-arc", "triangular-exact"] * 80})
    threads = run_study(paper, cases, store=tmp_path / "threads.zarr", chunk_cases=40)
    cluster = run_study(paper, cases, scheduler="local:2", store=tmp_path / "cluster.zarr",
                        chunk_cases=40, reduce=None)
    assert files_of(tmp_path / "threads.zarr") == files_of(tmp_path / "cluster.zarr")
    alone = simulate_many(paper, cases)  # one batch: no chunks, no store, no cluster
    for name in alone.data_vars:
        np.testing.assert_array_equal(threads[name], alone[name], err_msg=name)
        np.testing.assert_array_equal(cluster[name], alone[name], err_msg=name)
    np.testing.assert_array_equal(cluster["input_force_law"], cases["force_law"])
    reduced = run_study(paper, cases, reduce=first_fall, chunk_cases=70)  # in memory
    np.testing.assert_array_equal(reduced["sinkage_first"], alone["sinkage_max"][:, 0])
    np.testing.assert_array_equal(reduced["falls"], alone["falls"])


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """The spec and the output folder of the sweep run without a stop."""
    folder = tmp_path_factory.mktemp("scaleout")
    spec = folder / "spec.toml"
    spec.write_text(SPEC.format(paper=EXAMPLES / "paper.toml", top=0.5))
    run_sweep(plan_sweep(spec, folder / "whole"), chunk_cases=CHUNK)
    assert complete_chunks(folder / "whole" / "sweep.zarr") == CHUNKS
    return spec, folder / "whole"


def _default_interrupt():
    """A terminal gives a command Ctrl-C's default handling, whatever this process has."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(spec, out, *options, **popen):
    return subprocess.Popen(
        [sys.executable, "-m", "softfall", "sweep", str(spec), "--out", str(out),
         "--chunk-cases", str(CHUNK), *options],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        preexec_fn=_default_interrupt, **popen)


def _wait_for_chunks(process, store, chunks):
    deadline = time.monotonic() + 180
    while complete_chunks(store) < chunks:
        assert process.poll() is None, process.stderr.read()
        assert time.monotonic() < deadline, "no chunk was written in time"
        time.sleep(0.01)


def _resume_and_compare(spec, out, reference):
    """Resume the study in `out`: it runs only the missing chunks and ends with the reference's
    store and sweep.nc, byte for byte."""
    store = out / "sweep.zarr"
    before = complete_chunks(store)
    assert 0 < before < CHUNKS, f"stopped with {before} of {CHUNKS} chunks: not midway"
    print(f"stopped with {before} of {CHUNKS} chunks complete")
    seen = []
    run_sweep(plan_sweep(spec, out, resume=True), progress=seen.append)
    assert seen[0] == before * CHUNK and seen[-1] == CHUNKS * CHUNK  # the rest, not all
    assert files_of(store) == files_of(reference / "sweep.zarr")
    assert (out / "sweep.nc").read_bytes() == (reference / "sweep.nc").read_bytes()


def test_a_sweep_killed_midway_resumes_to_the_uninterrupted_store(uninterrupted, tmp_path):
    spec, reference = uninterrupted
    out = tmp_path / "out"
    process = _start(spec, out)
    _wait_for_chunks(process, out / "sweep.zarr", 3)
    process.kill()
    process.communicate()
    assert not (out / "sweep.nc").exists()
    _resume_and_compare(spec, out, reference)


def test_ctrl_c_to_a_cluster_sweep_stops_it_cleanly_and_it_resumes(uninterrupted, tmp_path):
    """SIGINT to the whole process group, as a terminal's Ctrl-C: the driver and the
    cluster's processes. One line, exit 130, no process left, a store that resumes."""
    spec, reference = uninterrupted
    out = tmp_path / "out"
    process = _start(spec, out, "--scheduler", "local:2", start_new_session=True)
    _wait_for_chunks(process, out / "sweep.zarr", 2)
    os.killpg(process.pid, signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, (stderr, signal.getsignal(signal.SIGINT))
    assert stderr.splitlines() == [f"interrupted: stopped; {out / 'sweep.zarr'} keeps the cases "
                                   "done: run the same command with --resume to continue"]
    deadline = time.monotonic() + 30
    while True:  # the cluster's workers end with the driver
        try:
            os.killpg(process.pid, 0)
        except ProcessLookupError:
            break
        assert time.monotonic() < deadline, "processes of the cluster were left running"
        time.sleep(0.1)
    _resume_and_compare(spec, out, reference)


class _CtrlCInAFinalizer:
    """A Ctrl-C that comes while Python runs a finalizer, as an asyncio future's in Dask's
    client (seen in CI): Python cannot raise it out of ``__del__``."""

    def __del__(self):
        signal.raise_signal(signal.SIGINT)
        sum(range(3))  # a call: Python runs the handler here, inside __del__


def test_a_ctrl_c_lost_in_a_finalizer_still_stops_the_study_at_the_chunks_end(
        tmp_path, paper, capfd):
    """Python drops it with a traceback printed and runs on; the study stops silently at the
    chunk's end all the same, and resumes to the uninterrupted result."""
    cases = pd.DataFrame({"drop_height": np.linspace(0.02, 0.5, 200)})
    seen = []

    def progress(done):
        seen.append(done)
        if done == 40:
            _CtrlCInAFinalizer()

    store = tmp_path / "study.zarr"
    with pytest.raises(KeyboardInterrupt):
        run_study(paper, cases, store=store, chunk_cases=40, progress=progress)
    assert seen == [0, 40]
    assert complete_chunks(store) == 1
    assert capfd.readouterr().err == ""
    resumed = run_study(paper, cases, store=store, resume=True)
    whole = run_study(paper, cases, chunk_cases=40)
    for name in whole.data_vars:
        np.testing.assert_array_equal(resumed[name], whole[name], err_msg=name)


def test_a_resume_of_a_different_study_is_refused_and_changes_nothing(uninterrupted, tmp_path):
    spec, reference = uninterrupted
    other = tmp_path / "other.toml"
    other.write_text(SPEC.format(paper=EXAMPLES / "paper.toml", top=0.49))  # same count
    before = files_of(reference / "sweep.zarr")
    result = CliRunner().invoke(main, ["sweep", str(other), "--out", str(reference),
                                       "--chunk-cases", str(CHUNK), "--resume"])
    assert result.exit_code == 2, result.output
    assert result.stderr.strip().splitlines() == [
        f"error: --resume: store {str(reference / 'sweep.zarr')!r} holds a different study "
        "(its cases differ); resume with the same cases, or start over with --force"]
    assert files_of(reference / "sweep.zarr") == before
