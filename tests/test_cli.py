"""The command line: bad-input catalogue (exit 2, one line, no traceback), outputs, listing."""

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from click.testing import CliRunner

from softfall.cli import main

from helpers import EXAMPLES

PAPER = (EXAMPLES / "paper.toml").read_text()


def _run(tmp_path, text, *args):
    path = tmp_path / "scenario.toml"
    path.write_text(text)
    return CliRunner().invoke(main, ["run", str(path), *args])


def _replace(old, new):
    assert old in PAPER, old
    return PAPER.replace(old, new)


BAD_INPUTS = {
    "zero sprung mass": (_replace('"sprung_mass [kg]" = 40.0', '"sprung_mass [kg]" = 0.0'),
                         "rover.sprung_mass [kg] = 0.0: must be > 0"),
    "negative wheel mass": (_replace('"unsprung_mass [kg]" = 5.0', '"unsprung_mass [kg]" = -5.0'),
                            "rover.unsprung_mass [kg] = -5.0: must be > 0"),
    "negative stiffness": (_replace("= 40000.0", "= -1.0"),
                           "suspension_stiffness [N/m] = -1.0: must be > 0"),
    "zero width": (_replace('"width [m]" = 0.15', '"width [m]" = 0'),
                   "width [m] = 0: must be > 0"),
    "negative radius": (_replace('"radius [m]" = 0.20', '"radius [m]" = -0.2'),
                        "radius [m] = -0.2: must be > 0"),
    "n zero": (_replace('"n [-]" = 1.0', '"n [-]" = 0.0'), "n [-] = 0.0: must be in (0, 4]"),
    "n negative": (_replace('"n [-]" = 1.0', '"n [-]" = -0.5'), "n [-] = -0.5: must be in (0, 4]"),
    "nan": (_replace('"height [m]" = 0.15', '"height [m]" = nan'),
            "drop.height [m] = nan: must be a finite number"),
    "inf": (_replace('"suspension_damping [N s/m]" = 100.0', '"suspension_damping [N s/m]" = inf'),
            "suspension_damping [N s/m] = inf: must be a finite number"),
    "unknown soil": ('[soil]\nset = "dry-snad"\n' + PAPER.split("[soil]")[0].replace(
        'name = "paper"', 'name = "x"') + PAPER.split("[drop]")[1].join(["[drop]", ""]),
        "soil set 'dry-snad' is unknown. Did you mean 'dry-sand'?"),
    "missing field": (_replace('"radius [m]" = 0.20\n', ""), "[wheel]: missing field 'radius"),
    "missing section": (PAPER.replace("[drop]", "[dropp]"), "unknown field 'dropp'"),
    "wrong type": (_replace('"height [m]" = 0.15', '"height [m]" = "high"'),
                   "drop.height [m] = 'high': must be a number, got str"),
    "wrong type bool": (_replace("max_falls = 8", "max_falls = true"),
                        "run.max_falls = True: must be a whole number"),
    "unknown unit": (_replace('"radius [m]" = 0.20', '"radius [inch]" = 8'),
                     "unit 'inch' is not allowed here; use one of m, cm, mm"),
    "unknown option": (_replace('memory = "reset"', 'memory = "elastic"'),
                       "model.memory = 'elastic': must be one of 'reset', 'plastic', 'wong'"),
    "typo in field": (_replace('"radius [m]"', '"raduis [m]"'),
                      "unknown field 'raduis [m]'; did you mean 'radius'?"),
    "beyond radius": (_replace('"height [m]" = 0.15', '"height [m]" = 100.0').replace(
        'force_law = "triangular"', 'force_law = "bekker-arc"'),
        "exceeds the wheel radius 0.2 m"),
    "not toml": ("[rover\n", "not valid TOML"),
    "wong without moduli": (_replace('"wong_k0 [N/m^3]" = 0.0\n', "").replace(
        'memory = "reset"', 'memory = "wong"'), "add 'wong_k0 [N/m^3]'"),
}


@pytest.mark.parametrize("case", BAD_INPUTS)
def test_bad_input_exits_2_with_one_clean_line(tmp_path, case):
    text, message = BAD_INPUTS[case]
    result = _run(tmp_path, text)
    assert result.exit_code == 2, result.output
    assert message in result.output
    assert "Traceback" not in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)


def test_missing_scenario_file(tmp_path):
    result = CliRunner().invoke(main, ["run", str(tmp_path / "none.toml")])
    assert result.exit_code == 2 and "no such file" in result.output


def test_real_process_prints_no_traceback(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(BAD_INPUTS["zero sprung mass"][0])
    done = subprocess.run([sys.executable, "-m", "softfall", "run", str(path)],
                          capture_output=True, text=True)
    assert done.returncode == 2
    assert "Traceback" not in done.stderr and "must be > 0" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


def test_run_prints_table_and_writes_results_without_clobbering(tmp_path):
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["run", str(EXAMPLES / "paper.toml"), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "energy residual" in result.output and "sinkage max" in result.output
    falls = pd.read_csv(out / "falls.csv")
    assert "sinkage_max [m]" in falls.columns and len(falls) >= 5
    dataset = xr.load_dataset(out / "result.nc")
    assert dataset["sinkage_max"].attrs["units"] == "m"
    assert np.allclose(dataset["sinkage_max"].values, falls["sinkage_max [m]"], rtol=1e-15)
    assert set(dataset["stage"].attrs["flag_meanings"].split()) >= {"sinkage", "dwell"}
    before = (out / "falls.csv").read_bytes()
    (out / "falls.csv").write_text("user data")
    again = CliRunner().invoke(main, ["run", str(EXAMPLES / "paper.toml"), "--out", str(out)])
    assert again.exit_code == 2 and "--force" in again.output
    assert (out / "falls.csv").read_text() == "user data"
    forced = CliRunner().invoke(main, ["run", str(EXAMPLES / "paper.toml"), "--out", str(out),
                                       "--force"])
    assert forced.exit_code == 0 and (out / "falls.csv").read_bytes() == before


def test_soils_lists_the_tables_and_user_files(tmp_path):
    result = CliRunner().invoke(main, ["soils"])
    assert result.exit_code == 0
    for name in ("dry-sand", "lete-sand", "loam", "clay", "heavy-clay", "table2-lunar"):
        assert name in result.output
    mine = tmp_path / "mine.toml"
    mine.write_text('source = "my bevameter"\n[my-sand]\n"n [-]" = 0.9\n'
                    '"k_c [N/m^(n+1)]" = 100\n"k_phi [N/m^(n+2)]" = 2e6\n"cohesion [Pa]" = 50\n')
    listed = CliRunner().invoke(main, ["soils", "--file", str(mine)])
    assert listed.exit_code == 0 and "my-sand" in listed.output


def test_user_soil_file_in_a_scenario(tmp_path):
    (tmp_path / "mine.toml").write_text(
        'source = "my bevameter"\n[my-sand]\n"n [-]" = 0.9\n"k_c [N/m^(n+1)]" = 100\n'
        '"k_phi [N/m^(n+2)]" = 2e6\n"cohesion [Pa]" = 50\n')
    text = PAPER.split("[soil]")[0] + '[soil]\nfile = "mine.toml"\n\n[drop]' + PAPER.split(
        "[drop]")[1].replace('soil_change = "density-law"', 'soil_change = "none"')
    result = _run(tmp_path, text)
    assert result.exit_code == 0, result.output


def test_help_everywhere():
    for args in (["--help"], ["run", "--help"], ["soils", "--help"]):
        result = CliRunner().invoke(main, args)
        assert result.exit_code == 0 and "Usage" in result.output


def test_the_first_run_says_it_compiles_even_when_piped(tmp_path):
    # A fresh install (here: an empty numba cache) compiles the engine before its first run; a
    # newcomer reading a log, or a pipe, must be told so, and told nothing of it once cached.
    import os

    environment = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    paper_path = EXAMPLES / "paper.toml"
    command = [sys.executable, "-m", "softfall", "run", str(paper_path)]
    first = subprocess.run(command, env=environment, capture_output=True, text=True, check=True)
    lines = first.stderr.splitlines()
    assert "compiling the fast engine (once after installing: 20-50 s) ..." in lines
    assert any(line.startswith("compiled in ") and line.endswith(" s") for line in lines)
    again = subprocess.run(command, env=environment, capture_output=True, text=True, check=True)
    assert "compil" not in again.stderr
    assert again.stdout == first.stdout
    # caches written for other sources (their stamp's digest differs: as after an edit of any
    # engine file) are flushed before any is loaded, and the engine compiles anew
    stamps = list((tmp_path / "cache").rglob("softfall-engine.sha256"))
    assert stamps
    for stamp in stamps:
        stamp.write_text("0" * 64)
    # (here the first call of the Python API, which says so too)
    code = f"import softfall; softfall.simulate(softfall.load_scenario({str(paper_path)!r}))"
    edited = subprocess.run([sys.executable, "-W", "ignore", "-c", code], env=environment,
                            capture_output=True, text=True, check=True)
    lines = edited.stderr.splitlines()
    assert lines[0] == "softfall: compiling the fast engine (once after installing: 20-50 s) ..."
    assert lines[1].startswith("softfall: compiled in ") and len(lines) == 2
    rebuilt = subprocess.run(command, env=environment, capture_output=True, text=True, check=True)
    assert "compil" not in rebuilt.stderr
    assert rebuilt.stdout == first.stdout
