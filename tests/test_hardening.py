"""Hardening: the compiled kernel never writes outside its arrays, a run always ends, Ctrl-C
stops a long sweep cleanly, output sets are whole or visibly incomplete, and random mutations
of the examples never give a traceback."""

import dataclasses
import os
import signal
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import softfall
from softfall import fast, sensitivity, uq
from softfall.batch import NUMERIC, available_cores
from softfall.cli import main
from softfall.errors import SoftfallInputError
from softfall.outputs import InterruptedAfterWriting, write_set
from softfall.study import Marginal, Study

from helpers import EXAMPLES

PAPER = (EXAMPLES / "paper.toml").read_text()
EXTREMES = 6  # values tried in each column: 0, -1, nan, inf, 1e300, 1e-300


def _python(code: str, timeout: float) -> subprocess.CompletedProcess:
    """Run `code` in a fresh interpreter: a crash of the compiled kernel is a signal there."""
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, timeout=timeout)


def test_extreme_rows_in_every_column_give_clean_errors_never_a_signal_or_a_hang():
    code = f"""
        import warnings
        import softfall
        from softfall.batch import NUMERIC, simulate_many
        from softfall.errors import SoftfallInputError
        warnings.simplefilter("ignore")
        base = softfall.load_scenario({str(EXAMPLES / "paper.toml")!r})
        refused = ran = 0
        for column in NUMERIC:
            for value in (0.0, -1.0, float("nan"), float("inf"), 1e300, 1e-300):
                try:
                    simulate_many(base, {{column: [value]}})
                    ran += 1
                except SoftfallInputError as error:
                    assert len(str(error).splitlines()) == 1
                    refused += 1
        print(refused, ran)
    """
    done = _python(code, 300)
    assert done.returncode == 0, done.stderr[-3000:]
    refused, ran = map(int, done.stdout.split())
    assert refused + ran == len(NUMERIC) * EXTREMES
    assert refused >= 3 * len(NUMERIC)  # nan, inf and 1e300 at least are refused everywhere


def test_the_kernel_never_writes_past_the_arrays_it_is_given():
    """Rows that skip the checks (max_falls 0.5, 0, NaN, 1e12) and tables too small."""
    code = """
        import numpy as np
        import softfall
        from softfall import fast
        base = softfall.load_scenario({paper!r})
        row = fast.parameters_of(base)
        nodes, weights = np.zeros((1, 24)), np.zeros((1, 24))
        codes = []
        for max_falls, rows in ((0.5, 0), (0.0, 0), (np.nan, 1), (1e12, 2), (8, 2), (8, 0)):
            given = row.copy()
            given[fast.P["max_falls"]] = max_falls
            size = rows * len(fast.FALL_FIELDS)
            memory = np.full(size + 4 * len(fast.FALL_FIELDS), 7.0)  # the table, then a guard
            table = memory[:size].reshape(1, rows, len(fast.FALL_FIELDS))
            summary = np.zeros((1, len(fast.SUMMARY_FIELDS)))
            no_samples = np.empty((1, 0, len(fast.SAMPLE_FIELDS)))
            fast.simulate_rows(given[None], nodes, weights, table, summary, no_samples,
                               *fast.workspace())
            assert np.all(memory[size:] == 7.0), "wrote past the table"
            codes.append(int(summary[0, 2]))
        narrow = np.empty((1, 8, len(fast.SAMPLE_FIELDS) - 1))
        for shape, samples in (((1, 5), no_samples), ((2, len(fast.PARAMETERS)), no_samples),
                               ((1, len(fast.PARAMETERS)), narrow)):  # too few parameters,
            try:                                           # rows, or sample fields
                fast.simulate_rows(np.ones(shape), nodes, weights, table, summary, samples,
                                   *fast.workspace())
            except ValueError:
                codes.append(-1)
        print(*codes)
    """.replace("{paper!r}", repr(str(EXAMPLES / "paper.toml")))
    done = _python(code, 120)
    assert done.returncode == 0, done.stderr[-3000:]
    codes = list(map(int, done.stdout.split()))
    bad_arrays = fast.ERRORS.index("bad_arrays")
    assert codes[:3] == [bad_arrays] * 3 and codes[5] == bad_arrays
    assert codes[3] == codes[4] == 0  # a table of 2 rows: the run stops at 2 falls
    assert codes[6:] == [-1, -1, -1]  # refused before any row runs


@pytest.mark.parametrize(("damping_ratio", "drop_height", "termination"), [
    (None, None, "max_falls"), (2.0, 1.0, "rest")])
def test_a_run_does_not_depend_on_t_end_beyond_its_end(damping_ratio, drop_height,
                                                       termination):
    """Flight pieces once ran to t_end when the wheel's speed provably kept its sign: at
    t_end = 1e200 the touch's root was lost ('sinkage reaches the radius'), at 1e300 the run
    never ended. The kernel is given such rows directly (the run-length rule refuses them
    before they reach it): the falls must be those of t_end = 3 s. The paper case, and an
    overdamped suspension (twice critical) dropped from 1 m, whose flight has no turns of the
    wheel's acceleration to end its pieces: only the bound on the touch's time does."""
    paper = softfall.load_scenario(EXAMPLES / "paper.toml")
    row = fast.parameters_of(paper)
    row[fast.P["max_falls"]] = 5
    if damping_ratio is not None:
        m_s, m_us = row[fast.P["sprung_mass"]], row[fast.P["unsprung_mass"]]
        reduced = m_s * m_us / (m_s + m_us)
        row[fast.P["suspension_damping"]] = 2.0 * damping_ratio * np.sqrt(
            row[fast.P["suspension_stiffness"]] * reduced)
        row[fast.P["drop_height"]] = drop_height
    rows = np.tile(row, (4, 1))
    rows[:, fast.P["t_end"]] = (3.0, 1e100, 1e200, 1e300)
    falls = np.full((4, 5, len(fast.FALL_FIELDS)), np.nan)
    summary = np.zeros((4, len(fast.SUMMARY_FIELDS)))
    fast.simulate_rows(rows, np.zeros((4, 24)), np.zeros((4, 24)), falls, summary,
                       np.empty((4, 0, len(fast.SAMPLE_FIELDS))), *fast.workspace())
    assert list(summary[:, 1]) == [fast.TERMINATIONS.index(termination)] * 4
    assert list(summary[:, 2]) == [0] * 4
    assert summary[0, 0] >= 2  # a flight, and a touch after it
    deepest = fast.FALL_FIELDS.index("sinkage_max")
    # the same falls to well within the engine's tolerance (rtol 1e-10)
    assert np.allclose(falls[1:, :, deepest], falls[0, :, deepest], rtol=1e-9, atol=0,
                       equal_nan=True)


def test_a_flight_that_reaches_t_end_ends_there():
    """A closed-form stage ends its last piece at t_end - t0 from its start t0, and t0 +
    (t_end - t0) can round below t_end: the search then went on in pieces of no length until
    the step budget ran out (20 million; found in review). Here the paper case on the Moon,
    dropped from 1 m, is in flight at t_end, where that rounding happens."""
    paper = softfall.load_scenario(EXAMPLES / "paper.toml")
    t_end = 0.45759606848957707
    scenario = dataclasses.replace(paper, gravity=1.62, drop_height=1.0,
                                   run=dataclasses.replace(paper.run, t_end=t_end))
    result = softfall.simulate(scenario)
    lift = result.falls["liftoff_time [s]"].iloc[-1]
    assert lift + (t_end - lift) < t_end  # the rounding
    assert result.termination == "t_end"
    assert result.timeseries["stage"].iloc[-1] == "pull-out"
    assert result.timeseries["time [s]"].iloc[-1] == pytest.approx(t_end, rel=1e-15)


def test_a_run_too_long_for_its_periods_is_refused_by_both_engines():
    paper = softfall.load_scenario(EXAMPLES / "paper.toml")
    stiff = dataclasses.replace(paper, rover=dataclasses.replace(paper.rover,
                                                                 unsprung_mass=1e-9))
    for engine in ("fast", "reference"):
        with pytest.raises(SoftfallInputError, match="shortest natural period"):
            softfall.simulate(stiff, engine=engine)


LONG_SWEEP = ('scenario = "paper.toml"\n[axes]\n'
              "drop_height = { start = 0.02, stop = 0.5, num = 1000 }\n"
              "suspension_damping = { start = 0.0, stop = 400.0, num = 500 }\n")


def _started(process, out, command, wait):
    """Wait until `command` computes: the paper report until it has used `wait` seconds of
    CPU (its imports took 1.5-2.8 s of CPU on the 2-core machine, the more the busier, and
    5 s of wall time when busy; it forks its figures' renderers after 6.9-7.2 s of its CPU
    there); a sweep until its store is laid out (its cases then stream into it), and `wait`
    seconds more."""
    deadline = time.monotonic() + 120
    if command == "sweep":
        while not (out / "sweep.zarr" / "chunk_complete").exists():
            assert time.monotonic() < deadline, "the sweep's store never appeared"
            time.sleep(0.05)
        time.sleep(wait)
        return
    ticks = os.sysconf("SC_CLK_TCK")
    while True:  # (utime and stime, fields 14 and 15 of /proc/PID/stat, in clock ticks)
        fields = Path(f"/proc/{process.pid}/stat").read_text().rsplit(")", 1)[1].split()
        if (int(fields[11]) + int(fields[12])) / ticks >= wait:
            return
        assert time.monotonic() < deadline and process.poll() is None, "it never computed"
        time.sleep(0.05)


@pytest.mark.parametrize("command, wait", [("sweep", 2.0), ("paper", 4.0)])
def test_ctrl_c_stops_a_long_command_within_seconds_and_leaves_nothing(tmp_path, command, wait):
    """SIGINT a sweep of 500,000 cases (tens of seconds) or the paper report (about ten) while
    it computes: it exits 130 with one line, quickly, with no output and no temporary file;
    the sweep keeps only its store of the cases done, and says how to continue it.
    (The time is printed, not asserted tightly: the machine is shared; the bound says it did
    not finish the remaining work.)"""
    (tmp_path / "paper.toml").write_text(PAPER)
    (tmp_path / "spec.toml").write_text(LONG_SWEEP)
    out = tmp_path / "out"
    arguments = {"sweep": ["sweep", str(tmp_path / "spec.toml")], "paper": ["paper"]}[command]
    process = subprocess.Popen([sys.executable, "-m", "softfall", *arguments, "--out", str(out)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _started(process, out, command, wait)
    assert process.poll() is None, "the command ended before it could be interrupted"
    sent = time.monotonic()
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    stopped = time.monotonic() - sent
    print(f"{command} stopped {stopped:.2f} s after SIGINT")
    assert process.returncode == 130, stderr
    said = {"sweep": f"interrupted: stopped; {out / 'sweep.zarr'} keeps the cases done: run the "
                     "same command with --resume to continue",
            "paper": "interrupted: stopped; no output was written"}[command]
    assert stderr.splitlines() == [said], stderr
    assert stopped < 10.0
    kept = {path.relative_to(out).parts[0] for path in out.rglob("*")} if out.exists() else set()
    assert kept == ({"sweep.zarr"} if command == "sweep" else set())
    assert not list(tmp_path.rglob("*.partial"))


def _children(pid):
    """Ids of the live child processes of `pid` (Linux's /proc)."""
    found = []
    for stat_file in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat_file.read_text().rsplit(")", 1)[1].split()
        except OSError:  # (gone meanwhile)
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            found.append(int(stat_file.parent.name))
    return found


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads Linux's /proc")
def test_ctrl_c_at_the_terminal_while_the_figures_render_stops_the_report_cleanly(tmp_path):
    """A terminal's Ctrl-C goes to the whole process group: the report's forked renderers
    (children whose command line is the report's own) as well as the report. It stops with
    its one line, writes nothing, and leaves no renderer running."""
    out = tmp_path / "out"
    arguments = [sys.executable, "-m", "softfall", "paper", "--out", str(out)]
    process = subprocess.Popen(arguments, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, start_new_session=True)  # (a group: a terminal's job)
    command_line = b"".join(argument.encode() + b"\0" for argument in arguments)
    deadline, renderers = time.monotonic() + 300, []
    while not renderers:
        assert process.poll() is None, "the report ended before its figures were rendered"
        assert time.monotonic() < deadline, "no renderer appeared"
        renderers = [child for child in _children(process.pid)
                     if Path(f"/proc/{child}/cmdline").read_bytes() == command_line]
        time.sleep(0.02)
    os.killpg(process.pid, signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    assert stderr.splitlines() == ["interrupted: stopped; no output was written"], stderr
    assert not out.exists() or not any(out.iterdir())
    assert not [child for child in renderers if Path(f"/proc/{child}").exists()]


#: Renders 4 figures a core of ~1 s each (PNG and SVG) and Ctrl-Cs itself 1 s in (a timer's
#: SIGINT), as the renderers work; prints the renderers' exit codes, their count and how many
#: children are left. (In a process of its own: the figures are shared out over forks only where
#: no other thread runs, and pytest-xdist runs one beside its tests.)
RENDERING_INTERRUPTED = """
import multiprocessing, os, signal
import matplotlib; matplotlib.use("Agg")
import matplotlib.pyplot as plt, numpy as np
from softfall.batch import available_cores
from softfall.report import rendered
figures = []
for seed in range(4 * available_cores()):
    figure, axes = plt.subplots()
    axes.scatter(*np.random.default_rng(seed).random((2, 20_000)), s=4)
    figures.append(figure)
renderers = []
def ctrl_c(*_):
    renderers.extend(multiprocessing.active_children())
    raise KeyboardInterrupt
signal.signal(signal.SIGINT, ctrl_c)  # (held by rendered() while it forks)
signal.signal(signal.SIGALRM, lambda *_: os.kill(os.getpid(), signal.SIGINT))
signal.setitimer(signal.ITIMER_REAL, 1.0)
try:
    rendered(figures)
    print("finished")
except KeyboardInterrupt:
    codes = {renderer.exitcode for renderer in renderers}
    print(sorted(codes), len(renderers), len(multiprocessing.active_children()))
"""


@pytest.mark.skipif(sys.platform != "linux" or available_cores() < 2,
                    reason="the figures render in forked processes on Linux with 2 cores")
def test_a_ctrl_c_while_the_figures_render_stops_the_renderers_at_once():
    """The renderers are stopped (SIGTERM) at a Ctrl-C of the report, not waited for through
    the figures they have begun and queued (seconds on a busy machine), and none is left."""
    done = subprocess.run([sys.executable, "-c", RENDERING_INTERRUPTED], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "finished" not in done.stdout, "the figures were rendered before the Ctrl-C"
    codes, renderers, left = done.stdout.split("\n")[0].rsplit(" ", 2)
    assert (codes, left) == (f"[{-signal.SIGTERM}]", "0") and int(renderers) >= 2, done.stdout


def test_an_interrupted_set_leaves_no_file_under_its_final_name(tmp_path):
    def second(path):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_set({tmp_path / "a.csv": lambda p: p.write_text("a"),
                   tmp_path / "new" / "sub" / "b.nc": second})
    assert list(tmp_path.iterdir()) == []  # (nor the folders made for it)


def test_a_ctrl_c_as_a_set_is_put_in_place_is_held_until_the_set_is_whole(tmp_path, monkeypatch):
    """The Ctrl-C comes after the first of the set's renames (os.replace, which still renames,
    sends it): the rest are renamed before it is raised, and the command says so."""
    rename = os.replace

    def rename_then_ctrl_c(source, target):
        rename(source, target)
        signal.raise_signal(signal.SIGINT)

    monkeypatch.setattr(os, "replace", rename_then_ctrl_c)
    with pytest.raises(InterruptedAfterWriting):
        write_set({tmp_path / name: lambda p, name=name: p.write_text(name)
                   for name in ("a.csv", "b.csv", "c.nc")})
    assert sorted(os.listdir(tmp_path)) == ["a.csv", "b.csv", "c.nc"]
    done = CliRunner().invoke(main, ["run", str(EXAMPLES / "paper.toml"), "--out",
                                     str(tmp_path / "out")])
    assert done.exit_code == 130 and done.stderr.splitlines()[-1] == (
        "interrupted: stopped; its outputs had been written whole (the Ctrl-C came as they "
        "were put in place)"), done.output
    assert sorted(os.listdir(tmp_path / "out")) == ["energy.csv", "falls.csv", "result.nc",
                                                    "timeseries.csv"]


def _with_sigint_default():
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # (Python then sets its own handler)


def test_a_ctrl_c_while_the_command_exits_is_ignored(tmp_path):
    """Its work is done: no traceback from an exit handler, status 0 (an exit handler sends
    the Ctrl-C, as Python runs them when the command has ended)."""
    (tmp_path / "s.toml").write_text((EXAMPLES / "paper.toml").read_text().replace(
        'soil_change = "density-law"', 'soil_change = "none"'))  # (no warnings on stderr)
    code = ("import atexit, os, signal, sys; from softfall.cli import softfall_command; "
            "atexit.register(lambda: os.kill(os.getpid(), signal.SIGINT)); "
            f"sys.argv = ['softfall', 'run', {str(tmp_path / 's.toml')!r}, '--out', "
            f"{str(tmp_path / 'out')!r}]; softfall_command()")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, preexec_fn=_with_sigint_default)
    assert done.returncode == 0 and done.stderr == "", (done.returncode, done.stderr)
    assert (tmp_path / "out" / "falls.csv").exists()


def test_a_ctrl_c_inside_code_run_by_exec_still_exits_130_under_python_m(tmp_path):
    """A library may run a string with ``exec`` (scipy.stats does, building a distribution);
    a Ctrl-C raised inside it made ``python -m softfall`` die of SIGINT (status -2 here; 2 of
    49 reports stopped in their study, on Python 3.11.7), though the command had handled it
    and said so. Here a command of its own sends the Ctrl-C from inside such a string, so that
    it always lands there."""
    (tmp_path / "stops_in_exec.py").write_text(
        "import os, signal\n"
        "from softfall.cli import clean_errors, main, softfall_command\n"
        "@main.command()\n"
        "@clean_errors\n"
        "def stop():\n"
        "    exec('os.kill(os.getpid(), signal.SIGINT)\\nfor _ in range(1000): pass')\n"
        "softfall_command()\n")
    done = subprocess.run([sys.executable, "-m", "stops_in_exec", "stop"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120,
                          preexec_fn=_with_sigint_default)
    assert done.returncode == 130, (done.returncode, done.stderr)
    assert done.stderr.splitlines() == ["interrupted: stopped; no output was written"]


SOBOL_DRAWS = """
import os, signal, sys, traceback, zipfile
import numpy as np
from softfall import sensitivity, uq
from softfall.study import Marginal, Study
module = {"sobol": sensitivity, "qmc": uq}[sys.argv[1]]
study = Study(None, [Marginal.uniform(name, 0.0, 1.0) for name in "abcde"], sys.argv[1], 256, 1,
              options={"second_order": False})
read = zipfile.ZipExtFile.read
def read_after_a_ctrl_c(self, *args):  # a Ctrl-C as scipy reads its direction numbers' file
    zipfile.ZipExtFile.read = read
    if any(frame.filename.endswith("scipy/stats/_qmc.py")
           for frame in traceback.extract_stack()):
        print("sent inside scipy's Sobol' set-up")
    os.kill(os.getpid(), signal.SIGINT)
    return read(self, *args)
zipfile.ZipExtFile.read = read_after_a_ctrl_c
try:
    module.unit_samples(study)
    sys.exit("the Ctrl-C was lost")
except KeyboardInterrupt:
    pass
np.save(sys.argv[2], module.unit_samples(study))
"""


@pytest.mark.parametrize("method", ["sobol", "qmc"])
def test_a_ctrl_c_as_scipy_loads_its_sobol_numbers_stops_the_study(tmp_path, method):
    """scipy's Sobol' sequence (SALib's Saltelli sample draws on it) loads its direction
    numbers at its first use, in compiled code that swallows a KeyboardInterrupt (it prints
    "Exception ignored in ..."): the Ctrl-C was lost (a report stopped in its study ran to the
    end, 1 of 19 times) and that draw's 256 rows were all one point. The Ctrl-C is held to the
    load's end: the draw stops, and the next draw equals this process's own."""
    saved = tmp_path / "draws.npy"
    done = subprocess.run([sys.executable, "-c", SOBOL_DRAWS, method, str(saved)],
                          capture_output=True, text=True, timeout=120,
                          preexec_fn=_with_sigint_default)
    assert done.returncode == 0 and done.stderr == "", (done.returncode, done.stderr)
    assert done.stdout == "sent inside scipy's Sobol' set-up\n"
    study = Study(None, [Marginal.uniform(name, 0.0, 1.0) for name in "abcde"], method, 256, 1,
                  options={"second_order": False})
    uninterrupted = {"sobol": sensitivity, "qmc": uq}[method].unit_samples(study)
    assert np.array_equal(np.load(saved), uninterrupted)


def test_a_ctrl_c_held_under_the_default_action_still_ends_the_process():
    """Where SIGINT had its default action (no Python handler), a Ctrl-C held by
    `interrupts_held` was dropped at the block's end and the process ran on."""
    code = ("import os, signal; from softfall.outputs import interrupts_held; "
            "signal.signal(signal.SIGINT, signal.SIG_DFL)\n"
            "with interrupts_held():\n    os.kill(os.getpid(), signal.SIGINT)\n"
            "print('ran on')")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == -signal.SIGINT and done.stdout == "", (done.returncode,
                                                                     done.stdout)


def test_temporary_files_of_a_killed_run_are_cleaned_by_the_next_run(tmp_path):
    """Only softfall's own temporaries of the files it writes, whose process is gone: not a
    user's file that looks like one, not even when the run is refused."""
    out = tmp_path / "out"
    out.mkdir()
    dead = out / ".falls.csv.4999999.0123456789ab.partial"  # above Linux's largest process id
    alive = out / f".falls.csv.{os.getpid()}.0123456789ab.partial"  # a run still writing
    users = [out / ".thesis.4999999.v2.partial", out / ".falls.csv.4999999.draft.partial",
             out / ".notes.txt.4999999.0123456789ab.partial",  # (not a file this run writes)
             out / ".falls.csv.99999999999999999999.0123456789ab.partial"]
    for path in (dead, alive, *users):
        path.write_text("kept")
    (out / "falls.csv").write_text("mine")
    refused = CliRunner().invoke(main, ["run", str(EXAMPLES / "paper.toml"), "--out", str(out)])
    assert refused.exit_code == 2, refused.output
    assert all(path.exists() for path in users)
    result = CliRunner().invoke(main, ["run", str(EXAMPLES / "paper.toml"), "--out", str(out),
                                       "--force"])
    assert result.exit_code == 0, result.output
    assert not dead.exists() and alive.exists()
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [alive.name, *(p.name for p in users), "energy.csv", "falls.csv", "result.nc",
         "timeseries.csv"])


def test_a_dangling_link_under_an_outputs_name_is_refused_and_kept(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "falls.csv").symlink_to(tmp_path / "elsewhere.csv")  # (which does not exist)
    result = CliRunner().invoke(main, ["run", str(EXAMPLES / "paper.toml"), "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert "falls.csv' exists" in result.stderr
    assert (out / "falls.csv").is_symlink() and sorted(os.listdir(out)) == ["falls.csv"]


def test_an_output_file_goes_into_folders_made_for_it(tmp_path):
    target = tmp_path / "new" / "sub" / "plates.csv"
    result = CliRunner().invoke(main, ["synth-bevameter", "--out", str(target)])
    assert result.exit_code == 0, result.output
    assert target.read_text().startswith("plate_size [m]")


def test_outputs_get_the_mode_open_gives_them(tmp_path):
    old = os.umask(0o022)
    try:
        result = CliRunner().invoke(main, ["run", str(EXAMPLES / "paper.toml"), "--out",
                                           str(tmp_path / "out")])
    finally:
        os.umask(old)
    assert result.exit_code == 0, result.output
    for path in (tmp_path / "out").iterdir():
        assert stat.S_IMODE(path.stat().st_mode) == 0o644, path


# --- random mutations of the examples ---------------------------------------------------------

VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**15, 10**15),
                   st.sampled_from(['"x"', "true", "[]", "{}", '"reset"', '"bekker-arc"', "nan",
                                    "-inf", "1e308", "0", "-0.0", "[1, 2]"]))


@st.composite
def mutated(draw, text):
    """`text` with one line's value replaced, a line dropped or doubled, or bytes inserted."""
    lines = text.splitlines()
    index = draw(st.integers(0, len(lines) - 1))
    kind = draw(st.sampled_from(["value", "drop", "double", "bytes"]))
    if kind == "value" and "=" in lines[index]:
        key = lines[index].split("=", 1)[0]
        lines[index] = f"{key}= {str(draw(VALUES))}"
    elif kind == "drop":
        del lines[index]
    elif kind == "double":
        lines.insert(index, lines[index])
    else:
        data = "\n".join(lines).encode()
        at = draw(st.integers(0, len(data)))
        return data[:at] + draw(st.binary(min_size=1, max_size=4)) + data[at:]
    return "\n".join(lines).encode()


def _outcome_is_clean(result):
    assert result.exit_code in (0, 2), (result.exit_code, result.output, result.exception)
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    assert "Traceback" not in result.output
    if result.exit_code == 2:
        assert len(result.stderr.strip().splitlines()) == 1, result.stderr


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(data=mutated(PAPER))
def test_mutated_scenarios_never_give_a_traceback(tmp_path, data):
    path = tmp_path / "s.toml"
    path.write_bytes(data)
    started = time.monotonic()
    _outcome_is_clean(CliRunner().invoke(main, ["run", str(path)]))
    assert time.monotonic() - started < 60  # bounded: the run-length rule keeps runs short


SPEC = ('scenario = "paper.toml"\nsamples = 2\nseed = 3\n[axes]\n'
        "drop_height = { start = 0.05, stop = 0.3, num = 3 }\n"
        "suspension_damping = { values = [50.0, 150.0] }\n"
        'n = { distribution = "uniform", low = 0.8, high = 1.2 }\n'
        '[plot]\nx = "drop_height"\ny = "suspension_damping"\n')


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(data=mutated(SPEC))
def test_mutated_sweep_specs_never_give_a_traceback(tmp_path, data):
    (tmp_path / "paper.toml").write_text(PAPER)
    (tmp_path / "spec.toml").write_bytes(data)
    out = tmp_path / f"out-{time.monotonic_ns()}"
    _outcome_is_clean(CliRunner().invoke(main, ["sweep", str(tmp_path / "spec.toml"), "--out",
                                                str(out)]))


CSV = "\n".join((EXAMPLES / "bevameter.csv").read_text().splitlines()[:60])


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(data=mutated(CSV), cell=st.integers(0, 400), value=VALUES)
def test_mutated_plate_tests_never_give_a_traceback(tmp_path, data, cell, value):
    cells = data.decode(errors="replace").split(",")
    cells[cell % len(cells)] = str(value)
    (tmp_path / "data.csv").write_text(",".join(cells))
    out = tmp_path / f"fit-{time.monotonic_ns()}"
    _outcome_is_clean(CliRunner().invoke(main, ["fit", str(tmp_path / "data.csv"), "--out",
                                                str(out)]))


def test_overriding_the_density_of_a_density_law_soil_recomputes_its_moduli(tmp_path):
    """A soil file's density-law set, its density overridden in the scenario: k_c and k_phi
    must be Eqs. (13-14) at the new density (typed out here, g/cm^3 and kgf/cm^.. with Eq. 31's
    10^(2(n+1)), 10^(2(n+2))), not the file's density's (they were kept, stale, before)."""
    (tmp_path / "mine.toml").write_text(
        'source = "mine"\n[law-sand]\nmoduli = "density-law"\n"n [-]" = 1.0\n'
        '"density [g/cm^3]" = 1.6\n"cohesion [Pa]" = 220.0\n')
    text = PAPER.split("[soil]")[0] + ('[soil]\nfile = "mine.toml"\n"density [g/cm^3]" = 1.7\n'
                                       "\n[drop]") + PAPER.split("[drop]")[1].replace(
        'soil_change = "density-law"', 'soil_change = "none"')
    (tmp_path / "s.toml").write_text(text)
    soil = softfall.load_scenario(tmp_path / "s.toml").soil
    rho, n, g = 1.7, 1.0, 9.80665
    k_c = (54.1103 * rho**3 - 297.7516 * rho**2 + 533.0698 * rho - 312.9684) * g * 10 ** (
        2 * (n + 1))
    k_phi = (6.7547 * rho**3 - 20.5060 * rho**2 + 16.4391 * rho - 1.0548) * g * 10 ** (
        2 * (n + 2))
    assert soil.density == pytest.approx(1700.0)
    assert soil.k_c == pytest.approx(k_c, rel=1e-12) and soil.k_phi == pytest.approx(k_phi,
                                                                                   rel=1e-12)
    (tmp_path / "t.toml").write_text(text.replace('"density [g/cm^3]" = 1.7',
                                                  '"k_phi [N/m^(n+2)]" = 1e6'))
    with pytest.raises(SoftfallInputError, match="takes k_c and k_phi from the density law"):
        softfall.load_scenario(tmp_path / "t.toml")


def test_a_run_whose_energies_pass_the_largest_double_says_nan(tmp_path):
    """A sprung mass of 5.5e157 kg (drawn by the mutation test above): the suspension's static
    stretch m_s g / k_s is 1.3e154 m, its spring energy past 1e308 J, so the energy audit
    overflows. The run ends as usual and reports the residual as NaN; numpy's overflow warning
    once escaped `run` as an exception under this suite's warnings filter."""
    text = (EXAMPLES / "paper.toml").read_text()
    assert '"sprung_mass [kg]" = 40.0' in text
    path = tmp_path / "heavy.toml"
    path.write_text(text.replace('"sprung_mass [kg]" = 40.0',
                                 '"sprung_mass [kg]" = 5.4669960978359207e+157'))
    result = CliRunner().invoke(main, ["run", str(path)])
    assert result.exit_code == 0, (result.output, result.exception)
    assert "energy residual: nan (relative)" in result.output
