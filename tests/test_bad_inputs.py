"""Every command refuses bad input the same way: exit status 2, exactly one line on stderr that
names the field or file, no traceback, and no file created or changed.

The catalogue covers each class of the hardening issue: wrong values and types, limits the
engine cannot run (memory, run length), table shapes, encodings, CSV contents, command-line
options and output paths. Each case is run in-process through click's runner (so that 130 of
them stay quick); `test_real_processes_...` runs a sample through the installed entry point.
"""

import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from softfall.cli import main

from helpers import EXAMPLES

PAPER = (EXAMPLES / "paper.toml").read_text()
BEVAMETER = (EXAMPLES / "bevameter.csv").read_text()
LATIN1 = "name = \"sable fin \xe9tal\xe9\"\n".encode("latin-1") + PAPER.encode()
BINARY = bytes(range(256)) * 4
SOIL_FILE = ('source = "mine"\n[my-sand]\n"n [-]" = 0.9\n"k_c [N/m^(n+1)]" = 100\n'
             '"k_phi [N/m^(n+2)]" = 2e6\n"cohesion [Pa]" = 50\n')
CSV_HEADER = "plate_size [m],plate_shape,sinkage [m],pressure [Pa],branch,cycle\n"


def scenario(*replacements):
    """The paper scenario with each (old, new) text replaced; old must be there."""
    text = PAPER
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new)
    return text


def run_with(text, *options):
    return (["run", "{tmp}/s.toml", *options], {"s.toml": text})


def sweep_with(body, scenario_text=PAPER):
    return (["sweep", "{tmp}/spec.toml", "--out", "{tmp}/out"],
            {"paper.toml": scenario_text, "spec.toml": body})


GRID = 'scenario = "paper.toml"\n[axes]\ndrop_height = { values = [0.1, 0.2] }\n'


def sweep_on(*options, files=None):
    """A good sweep with command-line `options` and further `files` laid out."""
    arguments, laid = sweep_with(GRID)
    return [*arguments, *options], {**laid, **(files or {})}


def fit_with(text, *options):
    return (["fit", "{tmp}/data.csv", "--out", "{tmp}/fit", *options], {"data.csv": text})


def csv_rows(rows):
    return CSV_HEADER + "".join(",".join(map(str, row)) + "\n" for row in rows)


TWO_PLATES = [(size, "rectangular", z, 1e5 * z * (1 + size), "loading", 1)
              for size in (0.05, 0.2) for z in (0.01, 0.02, 0.03)]


def synth(*options):
    return (["synth-bevameter", "--out", "{tmp}/synth.csv", *options], {})


def soils_with(text):
    return (["soils", "--file", "{tmp}/soils.toml"], {"soils.toml": text})


#: name -> ((arguments, files to create), text the one line must contain)
CASES = {
    # --- run: values, types and limits ----------------------------------------------------
    "max_falls zero": (run_with(scenario(("max_falls = 8", "max_falls = 0"))), "run.max_falls"),
    "max_falls fraction": (run_with(scenario(("max_falls = 8", "max_falls = 0.5"))),
                           "run.max_falls = 0.5"),
    "max_falls 1e12": (run_with(scenario(("max_falls = 8", "max_falls = 1000000000000"))),
                       "run.max_falls = 1000000000000: must be a whole number in [1, 100000]"),
    "max_falls negative": (run_with(scenario(("max_falls = 8", "max_falls = -3"))),
                           "run.max_falls = -3"),
    "max_falls string": (run_with(scenario(("max_falls = 8", 'max_falls = "8"'))),
                         "run.max_falls = '8'"),
    "t_end zero": (run_with(scenario(('"t_end [s]" = 3.0', '"t_end [s]" = 0.0'))),
                   "run.t_end [s] = 0.0: must be > 0"),
    "t_end 1e300": (run_with(scenario(('"t_end [s]" = 3.0', '"t_end [s]" = 1e300'))),
                    "t_end = 1e+300 s is"),
    "t_end negative ms": (run_with(scenario(('"t_end [s]" = 3.0', '"t_end [ms]" = -1'))),
                          "run.t_end [ms] = -1 (= -0.001 s): must be > 0 s"),
    "t_end unknown unit": (run_with(scenario(('"t_end [s]" = 3.0', '"t_end [h]" = 1'))),
                           "unit 'h' is not allowed here"),
    "stiffness 1e300": (run_with(scenario(("= 40000.0", "= 1e300"))),
                        "shortest natural period"),
    "unsprung mass 1e-12": (run_with(scenario(('"unsprung_mass [kg]" = 5.0',
                                               '"unsprung_mass [kg]" = 1e-12'))),
                            "shortest natural period"),
    "rtol 0.5": (run_with(scenario(("[run]", '[run]\n"rtol [-]" = 0.5'))),
                 "run.rtol [-] = 0.5: must be in [1e-14, 0.001]"),
    "rtol zero": (run_with(scenario(("[run]", '[run]\n"rtol [-]" = 0'))), "run.rtol [-] = 0"),
    "slip above 1": (run_with(scenario(('"slip [-]" = 0.0', '"slip [-]" = 2.0'))),
                     "model.slip [-] = 2.0: must be in [0, 1]"),
    "slip negative": (run_with(scenario(('"slip [-]" = 0.0', '"slip [-]" = -0.1'))),
                      "model.slip [-] = -0.1"),
    "friction angle 95": (run_with(scenario(('= 33.1', '= 95.0'))),
                          "friction_angle [deg] = 95.0: must be in [0, 90)"),
    "density zero": (run_with(scenario(('"density [g/cm^3]" = 1.6', '"density [g/cm^3]" = 0'))),
                     "density [g/cm^3] = 0: must be in (0, 10000]"),
    "cohesion negative": (run_with(scenario(('"cohesion [Pa]" = 220.0',
                                             '"cohesion [Pa]" = -1.0'))),
                          "cohesion [Pa] = -1.0: must be >= 0"),
    "multipass k1 zero": (run_with(scenario(('"multipass_k1 [-]" = 0.1178',
                                             '"multipass_k1 [-]" = 0'))),
                          "multipass_k1 [-] = 0: must be > 0"),
    "wong k0 negative": (run_with(scenario(('"wong_k0 [N/m^3]" = 0.0',
                                            '"wong_k0 [N/m^3]" = -1.0'))),
                         "wong_k0 [N/m^3] = -1.0: must be >= 0"),
    "drop negative": (run_with(scenario(('"height [m]" = 0.15', '"height [m]" = -0.1'))),
                      "drop.height [m] = -0.1: must be >= 0"),
    "drop as list": (run_with(scenario(('"height [m]" = 0.15', '"height [m]" = [1, 2]'))),
                     "drop.height [m] = [1, 2]: must be a number"),
    "gravity zero": (run_with(scenario(('body = "earth"', '"gravity [m/s^2]" = 0.0'))),
                     "environment.gravity [m/s^2] = 0.0: must be > 0"),
    "gravity and body": (run_with(scenario(('body = "earth"',
                                            'body = "earth"\n"gravity [m/s^2]" = 3.7'))),
                         "give either body or 'gravity [m/s^2]'"),
    "unknown body": (run_with(scenario(('body = "earth"', 'body = "jupiter"'))),
                     "environment.body = 'jupiter'"),
    "force law not a string": (run_with(scenario(('force_law = "triangular"',
                                                  "force_law = 5"))),
                               "model.force_law = 5: must be a str"),
    "gravity scaling not a bool": (run_with(scenario(("[model]",
                                                      '[model]\nreece_gravity_scaling = "yes"'))),
                                   "model.reece_gravity_scaling = 'yes'"),
    "wide contact unknown": (run_with(scenario(("[model]", '[model]\nwide_contact = "ignore"'))),
                             "model.wide_contact = 'ignore'"),
    "name not a string": (run_with(scenario(('name = "paper"', "name = 5"))),
                          "scenario.name = 5"),
    "rover not a table": (run_with('rover = 5\n' + PAPER.split("[rover]")[0]), "[rover]"),
    "soil not a table": (run_with(scenario(("[soil]", "soil = 5\n[soilx]"))),
                         "unknown field 'soilx'"),
    "soil file not a string": (run_with(scenario(('moduli = "density-law"', "file = 5"))),
                               "soil.file = 5"),
    "soil file missing": (run_with(scenario(('moduli = "density-law"',
                                             'file = "nowhere.toml"'))),
                          "nowhere.toml"),
    "soil stiffness not positive": (run_with(scenario(
        ('moduli = "density-law"\n', ""), ('"density [g/cm^3]" = 1.6\n',
                                           '"k_c [N/m^(n+1)]" = -1e6\n"k_phi [N/m^(n+2)]" = 1e5\n'),
        ('soil_change = "density-law"', 'soil_change = "none"'))),
        "k_c/b + k_phi"),
    "soil stiffness not positive under gravity scaling": (run_with(scenario(
        ('moduli = "density-law"\n', ""), ('"density [g/cm^3]" = 1.6\n',
                                           '"k_c [N/m^(n+1)]" = -5e5\n"k_phi [N/m^(n+2)]" = 4e6\n'),
        ('soil_change = "density-law"', 'soil_change = "none"'),
        ('body = "earth"', 'body = "moon"'), ("[model]", "[model]\nreece_gravity_scaling = true"))),
        "k_c/b + k_phi = -2.67256e+06 N/m^(n+2) at wheel width b = 0.15 m, with k_phi times "
        "g/g_0 = 0.165194 (model.reece_gravity_scaling): must be > 0"),
    "density law on given moduli": (run_with(scenario(
        ('moduli = "density-law"\n', ""), ('"density [g/cm^3]" = 1.6\n',
                                           '"k_c [N/m^(n+1)]" = 1e3\n"k_phi [N/m^(n+2)]" = 1e6\n'
                                           '"density [g/cm^3]" = 1.6\n'))),
        "model.soil_change = 'density-law' needs a soil"),
    "scenario not UTF-8": ((["run", "{tmp}/s.toml"], {"s.toml": LATIN1}),
                           "not UTF-8 text (byte 0xe9 at offset 18)"),
    "scenario binary": ((["run", "{tmp}/s.toml"], {"s.toml": BINARY}), "not UTF-8 text"),
    "scenario folder": ((["run", "{tmp}/folder"], {"folder/x": ""}), "is a folder"),
    "scenario empty": (run_with(""), "[rover]: missing field"),
    "scenario not toml": (run_with("[rover\n"), "not valid TOML"),
    "engine unknown": (run_with(PAPER, "--engine", "turbo"), "'--engine'"),
    "run unknown option": (run_with(PAPER, "--fast"), "No such option '--fast'"),
    "run missing argument": ((["run"], {}), "Missing argument 'SCENARIO'"),
    "unknown command": ((["rnu"], {}), "No such command 'rnu'"),
    "run out is a file": (run_with(PAPER, "--out", "{tmp}/s.toml"), "is a file, not a folder"),
    "run out under a file": (run_with(PAPER, "--out", "{tmp}/s.toml/sub"), "is a file"),
    "run out incomplete set": ((["run", "{tmp}/s.toml", "--out", "{tmp}/out"],
                                {"s.toml": PAPER, "out/falls.csv": "mine"}),
                               "the set is incomplete"),
    "run out unwritable": (run_with(PAPER, "--out", "/proc/softfall-out"), "cannot write there"),
    # --- soil files ---------------------------------------------------------------------------
    "soil file source a number": ((["run", "{tmp}/s.toml"], {
        "s.toml": scenario(('moduli = "density-law"', 'file = "mine.toml"')),
        "mine.toml": SOIL_FILE.replace('source = "mine"', "source = 5")}),
        "source = 5: must be a string"),
    "soils file missing": ((["soils", "--file", "{tmp}/none.toml"], {}), "no such file"),
    "soils source a number": (soils_with(SOIL_FILE.replace('"mine"', "5")), "source = 5"),
    "soils not UTF-8": ((["soils", "--file", "{tmp}/s.toml"], {"s.toml": LATIN1}),
                        "not UTF-8"),
    "soils bad field": (soils_with(SOIL_FILE.replace('"n [-]" = 0.9', '"n [-]" = -1')),
                        "n [-] = -1: must be in (0, 4]"),
    "soils no set": (soils_with('source = "mine"\n'), "holds no soil set"),
    "soils set not a table": (soils_with('source = "mine"\nsand = 5\n'), "must be a table"),
    "soils unknown field": (soils_with(SOIL_FILE + '"colour [-]" = 1\n'),
                            "unknown field 'colour [-]'"),
    # --- paper -------------------------------------------------------------------------------
    "paper scenario missing": ((["paper", "--scenario", "{tmp}/none.toml", "--out", "{tmp}/r"],
                                {}), "no such file"),
    "paper constant soil": ((["paper", "--scenario", "{tmp}/s.toml", "--out", "{tmp}/r"],
                             {"s.toml": scenario(('soil_change = "density-law"',
                                                  'soil_change = "none"'))}),
                            "model.soil_change = 'none'"),
    "paper bad mass": ((["paper", "--scenario", "{tmp}/s.toml", "--out", "{tmp}/r"],
                        {"s.toml": scenario(('"sprung_mass [kg]" = 40.0',
                                             '"sprung_mass [kg]" = -40.0'))}),
                       "rover.sprung_mass [kg] = -40.0"),
    "paper report exists": ((["paper", "--out", "{tmp}/r"], {"r/report.html": "mine"}),
                            "r/report.html' exists; the set is incomplete"),
    "paper out is a file": ((["paper", "--out", "{tmp}/r"], {"r": "mine"}), "is a file"),
    "paper out unwritable": ((["paper", "--out", "/proc/softfall-report"], {}),
                             "cannot write there"),
    "paper unknown option": ((["paper", "--quick"], {}), "No such option '--quick'"),
    # --- sweep -------------------------------------------------------------------------------
    "sweep max_falls fraction": (sweep_with(GRID + "max_falls = { values = [0.5] }\n"),
                                 "axes.max_falls.values[0] = 0.5: must be a whole number"),
    "sweep max_falls 1e12": (sweep_with(GRID + "max_falls = { values = [1e12] }\n"),
                             "axes.max_falls.values[0] = 1000000000000.0"),
    "sweep rtol 0.5": (sweep_with(GRID + "rtol = { values = [0.5] }\n"),
                       "axes.rtol.values[0] = 0.5: must be in [1e-14, 0.001]"),
    "sweep num fraction": (sweep_with(GRID + "n = { start = 0.5, stop = 1, num = 2.5 }\n"),
                           "axes.n.num = 2.5: must be a whole number"),
    "sweep num zero": (sweep_with(GRID + "n = { start = 0.5, stop = 1, num = 0 }\n"),
                       "axes.n.num = 0"),
    "sweep num text": (sweep_with(GRID + 'n = { start = 0.5, stop = 1, num = "many" }\n'),
                       "axes.n.num = 'many': must be a number"),
    "sweep start negative": (sweep_with(GRID + "n = { start = -0.5, stop = 1, num = 3 }\n"),
                             "axes.n.start = -0.5: must be in (0, 4]"),
    "sweep scenario a number": (sweep_with("scenario = 5\n[axes]\nn = { values = [1.0] }\n"),
                                "scenario = 5: must be the path"),
    "sweep scenario missing": (sweep_with('scenario = "none.toml"\n[axes]\nn = {values=[1.0]}\n'),
                               "none.toml"),
    "sweep no scenario": (sweep_with("[axes]\nn = { values = [1.0] }\n"), "scenario = None"),
    "sweep axes a list": (sweep_with('scenario = "paper.toml"\naxes = [1, 2]\n'),
                          "axes = [1, 2]: must be a table"),
    "sweep axes empty": (sweep_with('scenario = "paper.toml"\n[axes]\n'), "[axes] is empty"),
    "sweep plot a string": (sweep_with('scenario = "paper.toml"\nplot = "drop_height"\n[axes]\n'
                                       "drop_height = { values = [0.1, 0.2] }\n"),
                            "plot = 'drop_height': must be a table"),
    "sweep plot not a grid axis": (sweep_with(GRID + '[plot]\nx = "drop_height"\ny = "n"\n'),
                                   "plot.y = 'n': must be a numeric grid axis"),
    "sweep plot same axis": (sweep_with(GRID + "suspension_damping = { values = [1.0, 2.0] }\n"
                                        '[plot]\nx = "drop_height"\ny = "drop_height"\n'),
                             "x and y are both 'drop_height'"),
    "sweep plot unknown key": (sweep_with(GRID + '[plot]\nx = "drop_height"\nz = "n"\n'),
                               "plot: unknown field 'z'"),
    "sweep negative sd": (sweep_with(GRID + 'n = { distribution = "normal", mean = 1, sd = -1 }'
                                     "\n"), "axes.n.sd = -1: must be >= 0"),
    "sweep uniform reversed": (sweep_with(GRID + 'n = { distribution = "uniform", low = 2, '
                                          "high = 1 }\n"), "low = 2 is above high = 1"),
    "sweep lognormal no sigma": (sweep_with(GRID + 'n = { distribution = "lognormal", '
                                            "mean = 0 }\n"), "lognormal needs mean and sigma"),
    "sweep unknown distribution": (sweep_with(GRID + 'n = { distribution = "poisson" }\n'),
                                   "axes.n.distribution = 'poisson'"),
    "sweep samples zero": (sweep_with("samples = 0\n" + GRID), "samples = 0"),
    "sweep samples text": (sweep_with('samples = "many"\n' + GRID), "samples = 'many'"),
    "sweep seed negative": (sweep_with("seed = -1\n" + GRID), "seed = -1"),
    "sweep 1e10 cases": (sweep_with('scenario = "paper.toml"\n[axes]\n'
                                    "n = { start = 0.5, stop = 1, num = 100000 }\n"
                                    "drop_height = { start = 0.1, stop = 1, num = 100000 }\n"),
                         "1e+10 cases; at most 1e+08"),
    "sweep table too large": (sweep_with('scenario = "paper.toml"\n[axes]\n'
                                         "n = { start = 0.5, stop = 1, num = 1000 }\n"
                                         "max_falls = { values = [8, 100000] }\n"),
                              "GiB; at most 4 GiB"),
    "sweep unknown axis": (sweep_with(GRID + "mass = { values = [1.0] }\n"),
                           "axes.mass: unknown axis"),
    "sweep axis not a table": (sweep_with(GRID + "n = 5\n"), "axes.n = 5: must be a table"),
    "sweep scheduler unknown": (sweep_on("--scheduler", "dask"),
                                "Invalid value for '--scheduler': 'dask': must be threads, "
                                "local:N (N worker processes) or tcp://HOST:PORT"),
    "sweep scheduler local zero": (sweep_on("--scheduler", "local:0"),
                                   "'local:0': must be threads, local:N"),
    "sweep scheduler no port": (sweep_on("--scheduler", "tcp://localhost"),
                                "'tcp://localhost': must be threads, local:N"),
    "sweep scheduler unreachable": (sweep_on("--scheduler", "tcp://127.0.0.1:9"),
                                    "--scheduler 'tcp://127.0.0.1:9': cannot reach the "
                                    "scheduler"),
    "sweep chunk-cases zero": (sweep_on("--chunk-cases", "0"),
                               "Invalid value for '--chunk-cases': 0 is not in the range 1<=x<="),
    "sweep store exists": (sweep_on(files={"out/sweep.zarr/.zgroup": '{"zarr_format": 2}'}),
                           "sweep.zarr' exists; refusing to overwrite (use --resume to "
                           "continue it, or --force to start over)"),
    "sweep store not zarr": (sweep_on("--force", files={"out/sweep.zarr/notes.txt": "mine"}),
                             "is a folder but not a Zarr store; refusing to touch it"),
    "sweep values empty": (sweep_with(GRID + "n = { values = [] }\n"),
                           "axes.n.values = []: must be a non-empty list"),
    "sweep values text": (sweep_with(GRID + 'n = { values = ["a"] }\n'),
                          "axes.n.values[0] = 'a': must be a number"),
    "sweep law unknown": (sweep_with(GRID + 'force_law = { values = ["x"] }\n'),
                          "axes.force_law.values[0] = 'x': must be one of triangular"),
    "sweep random negative mass": (sweep_with("seed = 1\n" + GRID + 'sprung_mass = { '
                                              'distribution = "normal", mean = 1, sd = 50 }\n'),
                                   "sweep case.sprung_mass["),
    "sweep stiffness 1e300": (sweep_with(GRID + "suspension_stiffness = { values = [1e300] }\n"),
                              "sweep case[0]: t_end = 3 s is"),
    "sweep unknown key": (sweep_with("colour = 1\n" + GRID), "unknown field 'colour'"),
    "sweep spec not UTF-8": ((["sweep", "{tmp}/spec.toml"], {"spec.toml": LATIN1}),
                             "not UTF-8"),
    "sweep spec missing": ((["sweep", "{tmp}/none.toml"], {}), "no such file"),
    "sweep out is a file": ((["sweep", "{tmp}/spec.toml", "--out", "{tmp}/paper.toml"],
                             {"paper.toml": PAPER, "spec.toml": GRID}), "is a file"),
    "sweep set incomplete": ((["sweep", "{tmp}/spec.toml", "--out", "{tmp}/out"],
                              {"paper.toml": PAPER, "out/sweep.nc": "mine",
                               "spec.toml": GRID + "suspension_damping = {values = [1.0, 2.0]}\n"
                               '[plot]\nx = "drop_height"\ny = "suspension_damping"\n'}),
                             "heatmap.png missing"),
    "sweep base scenario bad": (sweep_with(GRID, scenario(('"radius [m]" = 0.20',
                                                           '"radius [m]" = -1'))),
                                "radius [m] = -1"),
    # --- fit ---------------------------------------------------------------------------------
    "fit empty file": (fit_with(""), "is empty"),
    "fit header only": (fit_with(CSV_HEADER), "no readings"),
    "fit unloading only": (fit_with(csv_rows([(0.05, "rectangular", z, 1e4, "unloading", 1)
                                              for z in (0.01, 0.02)])),
                           "two or more loading readings"),
    "fit zero pressures": (fit_with(csv_rows([row[:3] + (0.0,) + row[4:]
                                              for row in TWO_PLATES])),
                           "two or more loading readings"),
    "fit plate size zero": (fit_with(csv_rows([(0.0,) + row[1:] for row in TWO_PLATES])),
                            "column 'plate_size [m]'[0] = 0.0: must be > 0"),
    "fit data a folder": ((["fit", "{tmp}/data", "--out", "{tmp}/fit"], {"data/x": ""}),
                          "is a folder"),
    "fit two pressure columns": (fit_with("plate_size [m],sinkage [m],pressure [Pa],"
                                          "pressure [kPa]\n0.05,0.01,1000,2\n"),
                                 "the same quantity 'pressure' is given twice"),
    "fit cycle text": (fit_with(csv_rows([row[:5] + ("first",) for row in TWO_PLATES])),
                       "column 'cycle'[0] = nan"),
    "fit cohesion negative": (fit_with(csv_rows(TWO_PLATES), "--cohesion", "-100"),
                              "--cohesion = -100.0: must be >= 0"),
    "fit cohesion nan": (fit_with(csv_rows(TWO_PLATES), "--cohesion", "nan"),
                         "--cohesion = nan: must be a finite number"),
    "fit unit weight negative": (fit_with(csv_rows(TWO_PLATES), "--unit-weight", "-1"),
                                 "--unit-weight = -1.0"),
    "fit not UTF-8": ((["fit", "{tmp}/d.csv"], {"d.csv": CSV_HEADER.encode() + b"0.05,\xe9\n"}),
                      "not UTF-8 text (byte 0xe9"),
    "fit binary": ((["fit", "{tmp}/d.csv"], {"d.csv": BINARY}), "not UTF-8"),
    "fit missing column": (fit_with("plate_size [m],sinkage [m]\n0.05,0.01\n"),
                           "missing column 'pressure [unit]'"),
    "fit text pressure": (fit_with(csv_rows([row[:3] + ("high",) + row[4:]
                                             for row in TWO_PLATES])),
                          "column 'pressure [Pa]'[0] = 'high': must be a number"),
    "fit negative sinkage": (fit_with(csv_rows([row[:2] + (-0.01,) + row[3:]
                                                for row in TWO_PLATES[:1]] + TWO_PLATES[1:])),
                             "column 'sinkage [m]'[0] = -0.01: must be >= 0"),
    "fit square plate": (fit_with(csv_rows([(0.05, "square") + row[2:] for row in TWO_PLATES])),
                         "'square' is not 'rectangular' or 'circular'"),
    "fit branch unknown": (fit_with(csv_rows([row[:4] + ("up", 1) for row in TWO_PLATES])),
                           "'up' is not 'loading' or 'unloading'"),
    "fit one plate": (fit_with(csv_rows(TWO_PLATES[:3])), "needs plates of two or more sizes"),
    "fit one unloading branch, all models": (
        fit_with(csv_rows(TWO_PLATES + [(0.05, "rectangular", z, 1e5 * 1.05 * z - 800.0,
                                         "unloading", 1) for z in (0.029, 0.028)]),
                 "--model", "all"), "model 'wong' needs two or more unloading branches"),
    "fit not monotonic": (fit_with(csv_rows(TWO_PLATES[:3][::-1] + TWO_PLATES[3:])),
                          "loading sinkage must increase"),
    "fit ragged rows": (fit_with(CSV_HEADER + "0.05,rectangular,0.01,1,loading,1,9,9\n"),
                        "a row has more fields than the header"),
    "fit missing file": ((["fit", "{tmp}/none.csv"], {}), "no such file"),
    "fit out under a file": ((["fit", "{tmp}/data.csv", "--out", "{tmp}/data.csv/x"],
                              {"data.csv": csv_rows(TWO_PLATES)}), "is a file"),
    "fit model unknown": (fit_with(csv_rows(TWO_PLATES), "--model", "bernstein"), "'--model'"),
    "fit cohesion text": (fit_with(csv_rows(TWO_PLATES), "--cohesion", "much"), "'--cohesion'"),
    "fit outputs exist": ((["fit", "{tmp}/data.csv", "--out", "{tmp}/fit"],
                           {"data.csv": csv_rows(TWO_PLATES), "fit/soil.toml": "mine"}),
                          "fit.png, summary.csv, soil-covariance.csv missing"),
    # --- an audit's finds -------------------------------------------------------------------
    "sprung mass subnormal": (run_with(scenario(('"sprung_mass [kg]" = 40.0',
                                                 '"sprung_mass [kg]" = 1e-320'))),
                              "shortest natural period (0 s"),
    "max_falls with a unit": (run_with(scenario(("max_falls = 8", '"max_falls [-]" = 2'))),
                              "[run]: field 'max_falls [-]' takes no unit"),
    "memory with a unit": (run_with(scenario(('memory = "reset"', '"memory [-]" = "plastic"'))),
                           "[model]: field 'memory [-]' takes no unit"),
    "body with a unit": (run_with(scenario(('body = "earth"', '"body [planet]" = "moon"'))),
                         "field 'body [planet]' takes no unit"),
    "name with a unit": (run_with(scenario(('name = "paper"', '"name [x]" = "paper"'))),
                         "scenario: field 'name [x]' takes no unit"),
    "soil notes with a unit": (run_with(scenario(("[soil]", '[soil]\n"notes [x]" = "mine"'))),
                               "field 'notes [x]' takes no unit"),
    "description a number": (run_with(scenario(('description = "Quarter', 'description = 7\n'
                                                '# "Quarter'))),
                             "scenario.description = 7: must be a str"),
    "body a list": (run_with(scenario(('body = "earth"', 'body = ["earth"]'))),
                    "environment.body = ['earth']: must be one of"),
    "newline in a key": (run_with(scenario(('"sprung_mass [kg]" = 40.0',
                                            '"sprung_mass [kg]\\n" = 40.0'))),
                         "field 'sprung_mass [kg]\\n': not of the form 'name [unit]'"),
    "damping 1e300": (run_with(scenario(('"suspension_damping [N s/m]" = 100.0',
                                         '"suspension_damping [N s/m]" = 1e300'))),
                      "run: suspension_damping = 1e+300 N s/m relaxes the suspension in "
                      "mu/c = 4.44e-300 s"),
    "damping past the step limit": (run_with(scenario(('"suspension_damping [N s/m]" = 100.0',
                                                       '"suspension_damping [N s/m]" = 1.8e8'))),
                                    "would take more than 2e+07 steps"),
    "mass 1e308 overflows": (run_with(scenario(('"sprung_mass [kg]" = 40.0',
                                                '"sprung_mass [kg]" = 1e308'))),
                             "the state overflowed floating point"),
    "gravity 1e300 overflows": (run_with(scenario(('body = "earth"',
                                                   '"gravity [m/s^2]" = 1e300'))),
                                "the state overflowed floating point"),
    "scenario a device": ((["run", "/dev/zero"], {}),
                          "scenario '/dev/zero': not a regular file (a device or a pipe?)"),
    "out name too long": (run_with(PAPER, "--out", "{tmp}/" + "a" * 300),
                          "File name too long"),
    "sweep choice as a range": (sweep_with('scenario = "paper.toml"\n[axes]\nforce_law = '
                                           '{ start = 0, stop = 1, num = 2 }\n'),
                                "axes.force_law: a choice takes values = [...]"),
    "sweep choice a list": (sweep_with('scenario = "paper.toml"\n[axes]\nforce_law = '
                                       '{ values = [["triangular"]] }\n'),
                            "axes.force_law.values[0] = ['triangular']: must be one of"),
    "sweep axis key unknown": (sweep_with('scenario = "paper.toml"\n[axes]\ndrop_height = '
                                          '{ start = 0.1, stop = 0.2, num = 2, step = 0.01 }\n'),
                               "axes.drop_height: unknown field 'step' here"),
    "sweep values and distribution": (sweep_with(
        'scenario = "paper.toml"\n[axes]\ndrop_height = { values = [0.1], '
        'distribution = "uniform", low = 0, high = 1 }\n'),
        "axes.drop_height: unknown field 'distribution' here"),
    "sweep distribution key unknown": (sweep_with(
        'scenario = "paper.toml"\nsamples = 2\n[axes]\ndrop_height = { distribution = '
        '"uniform", low = 0.1, high = 0.2, sd = 5 }\n'),
        "axes.drop_height: unknown field 'sd' here"),
    "sweep range overflows": (sweep_with(
        'scenario = "paper.toml"\nsamples = 4\n[axes]\nk_c = { distribution = "uniform", '
        'low = -1.7e308, high = 1.7e308 }\n'), "high - low = 1.7e+308 - -1.7e+308 must be"),
    "sweep chunk huge": (sweep_on("--chunk-cases", "99999999999999999999"),
                         "'--chunk-cases'"),
    "sweep resume onto a user's file": (sweep_on("--resume", files={"out/sweep.nc": "mine"}),
                                        "sweep.nc' exists"),
    # --- synth-bevameter -----------------------------------------------------------------------
    "synth size zero": (synth("--sizes", "0,0.2"), "--sizes = 0.0: must be > 0"),
    "synth size negative": (synth("--sizes", "-0.1"), "--sizes = -0.1"),
    "synth sizes text": (synth("--sizes", "a,b"), "--sizes 'a,b': must be comma-separated"),
    "synth sizes empty": (synth("--sizes", ","), "give one or more plate sizes"),
    "synth seed negative": (synth("--seed", "-1"), "--seed = -1: must be a whole number"),
    "synth noise nan": (synth("--noise", "nan"), "--noise = nan: must be a finite number"),
    "synth noise negative": (synth("--noise", "-0.1"), "--noise = -0.1: must be >= 0"),
    "synth unload past depth": (synth("--unload-at", "0.07", "--k0", "1e6", "--kua", "5e9"),
                                "unload_at = 0.07 m: must be in (0, 0.05) m"),
    "synth unload negative": (synth("--unload-at", "-0.01", "--k0", "1e6", "--kua", "5e9"),
                              "--unload-at = -0.01: must be > 0"),
    "synth unload without moduli": (synth("--unload-at", "0.02"), "needs --k0 and --kua"),
    "synth k0 negative": (synth("--unload-at", "0.02", "--k0", "-1", "--kua", "5e9"),
                          "--k0 = -1.0: must be >= 0"),
    "synth kua negative": (synth("--unload-at", "0.02", "--k0", "1e6", "--kua", "-5"),
                           "--kua = -5.0"),
    "synth flat line": (synth("--unload-at", "0.02", "--k0", "0", "--kua", "0"),
                        "k_A = k_0 + k_uA z_A must be > 0"),
    "synth soil unknown": (synth("--soil", "moon-dust"), "soil set 'moon-dust' is unknown"),
    "synth out a folder": ((["synth-bevameter", "--out", "{tmp}/folder"], {"folder/x": ""}),
                           "is a folder; it must be a file name"),
    "synth out under a file": ((["synth-bevameter", "--out", "{tmp}/f/x.csv"], {"f": "mine"}),
                               "is a file"),
    "synth out exists": ((["synth-bevameter", "--out", "{tmp}/x.csv"], {"x.csv": "mine"}),
                         "x.csv' exists"),
    "synth out missing": ((["synth-bevameter"], {}), "Missing option '--out'"),
    "synth seed text": (synth("--seed", "one"), "'--seed'"),
}


def _snapshot(folder: Path) -> dict:
    return {path: path.read_bytes() for path in sorted(folder.rglob("*")) if path.is_file()}


def _lay_out(tmp_path, files):
    for name, content in files.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)


def test_the_catalogue_covers_every_command_with_at_least_a_hundred_cases():
    commands = {args[0] for (args, _), _ in CASES.values()}
    assert commands >= {"run", "paper", "sweep", "fit", "synth-bevameter", "soils"}
    assert len(CASES) >= 100


@pytest.mark.parametrize("case", CASES)
def test_bad_input_gives_one_line_exit_2_and_writes_nothing(tmp_path, case):
    (arguments, files), expected = CASES[case]
    _lay_out(tmp_path, files)
    before = _snapshot(tmp_path)
    arguments = [a.replace("{tmp}", str(tmp_path)) for a in arguments]
    result = CliRunner().invoke(main, arguments)
    lines = result.stderr.strip().splitlines()
    assert result.exit_code == 2, (result.output, result.exception)
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.output
    assert lines[0].startswith("error: ")
    assert expected in lines[0], lines[0]
    assert _snapshot(tmp_path) == before
    assert not list(tmp_path.rglob("*.partial"))


def test_real_processes_print_one_line_and_exit_2(tmp_path):
    """Through the installed entry point, as a user runs it (a sample of the catalogue)."""
    for case in ("max_falls fraction", "sweep max_falls fraction", "fit empty file",
                 "synth size zero", "unknown command", "scenario not UTF-8"):
        (arguments, files), expected = CASES[case]
        folder = tmp_path / case.replace(" ", "-")
        folder.mkdir()
        _lay_out(folder, files)
        done = subprocess.run(
            [sys.executable, "-m", "softfall"] + [a.replace("{tmp}", str(folder))
                                                   for a in arguments],
            capture_output=True, text=True, timeout=120, env={**os.environ, "COLUMNS": "80"})
        assert done.returncode == 2, (case, done.stderr)
        assert done.stderr.count("\n") == 1 and expected in done.stderr, (case, done.stderr)
        assert "Traceback" not in done.stderr


def test_a_batch_refuses_a_case_whose_soil_bears_nothing_under_gravity_scaling():
    """k_c/b + k_phi = -5e5/0.15 + 4e6 = 6.67e5 > 0 on Earth; under Reece's gravity scaling on
    the Moon, k_phi times 1.62/9.80665: -3.33e6 + 6.61e5 = -2.67e6 (by hand). The reference
    engine once failed on it with a TypeError (a complex period), the fast one with a sinkage
    past the radius; a batch names the case instead."""
    import pandas as pd

    from softfall import Options, Rover, Run, Scenario, Soil, Wheel
    from softfall.batch import simulate_many
    from softfall.errors import SoftfallInputError

    earth = Scenario(rover=Rover(40.0, 5.0, 4e4, 100.0), wheel=Wheel(0.2, 0.15),
                     soil=Soil(name="s", n=1.0, k_c=-5e5, k_phi=4e6, cohesion=220.0),
                     drop_height=0.15, gravity=9.81,
                     options=Options(reece_gravity_scaling=True), run=Run(t_end=0.5))
    with pytest.raises(SoftfallInputError, match=r"cases\[1\]: k_c/b \+ k_phi = -2\.67256e\+06 "
                                                 r"\(k_phi times g/g_0"):
        simulate_many(earth, pd.DataFrame({"gravity": [9.81, 1.62]}))


#: A batch's arguments a caller may get wrong -> (keywords of simulate_many, what the error says)
BAD_BATCHES = {
    "chunk size negative": ({"cases": {"n": [1.0, 1.1]}, "chunk_size": -1},
                            "chunk_size = -1: must be a whole number in [1,"),
    "chunk size fraction": ({"cases": {"n": [1.0]}, "chunk_size": 2.5}, "chunk_size = 2.5"),
    "workers negative": ({"cases": {"n": [1.0]}, "workers": -1}, "workers = -1"),
    "workers text": ({"cases": {"n": [1.0]}, "workers": "2"}, "workers = '2': must be a number"),
    "column twice": ({"cases": pd.DataFrame([[1.0, 1.1]], columns=["n", "n"])},
                     "cases: column 'n' is given twice"),
    "choice a list": ({"cases": {"force_law": [["triangular"]]}},
                      "cases.force_law = ['triangular']: must be one of"),
    "scalars": ({"cases": {"n": 1.0}}, "cases: must be a table of columns"),
    "boolean": ({"cases": {"n": [True]}}, "cases.n[0] = True: must be a number"),
    "text": ({"cases": {"max_falls": ["3"]}}, "cases.max_falls[0] = '3': must be a number"),
    "complex": ({"cases": {"n": [1 + 1j]}}, "cases.n[0] = (1+1j): must be a number"),
    "base a path": ({"base": "paper.toml", "cases": {"n": [1.0]}},
                    "base = 'paper.toml': must be a Scenario"),
}


@pytest.mark.parametrize("case", BAD_BATCHES)
def test_a_batch_refuses_bad_arguments_in_one_line(case, paper):
    from softfall.batch import simulate_many
    from softfall.errors import SoftfallInputError

    keywords, expected = BAD_BATCHES[case]
    keywords = {"base": paper, **keywords}
    with pytest.raises(SoftfallInputError) as refused:
        simulate_many(keywords.pop("base"), **keywords)
    assert expected in str(refused.value) and "\n" not in str(refused.value), refused.value


def test_names_and_paths_with_brackets_are_shown_as_written(tmp_path):
    """Text a user wrote is not taken for console markup: "[/b]" in a scenario's name, a soil
    set's name and source, and an output folder."""
    (tmp_path / "s.toml").write_text(scenario(('name = "paper"', 'name = "[/bold]"')))
    out = tmp_path / "r[/i]"
    done = CliRunner().invoke(main, ["run", str(tmp_path / "s.toml"), "--out", str(out)])
    assert done.exit_code == 0, (done.output, done.exception)
    assert f"wrote {out / 'falls.csv'}" in done.stdout
    (tmp_path / "soils.toml").write_text(SOIL_FILE.replace("[my-sand]", '["[/x]"]').replace(
        'source = "mine"', 'source = "[/src]"'))
    done = CliRunner().invoke(main, ["soils", "--file", str(tmp_path / "soils.toml")])
    assert done.exit_code == 0, (done.output, done.exception)
    assert "[/x]" in done.stdout and "[/src]" in done.stdout


def test_the_damper_limit_is_the_step_budget_at_the_largest_stable_step():
    """By hand for the paper's rover: mu = 40 x 5 / 45 = 4.444 kg; a run to 3 s within 2e7
    steps of at most 6 mu/c each allows c up to 2e7 x 6 x 4.444 / 3 = 1.778e8 N s/m."""
    from softfall.errors import SoftfallInputError
    from softfall.rules import check_damper_steps

    check_damper_steps("rover", 3.0, 40.0, 5.0, 1.77e8)
    check_damper_steps("rover", 3.0, 40.0, 5.0, 0.0)
    with pytest.raises(SoftfallInputError, match=r"mu/c = 2\.4\de-08 s"):
        check_damper_steps("rover", 3.0, 40.0, 5.0, 1.79e8)


def test_a_pipe_given_as_the_scenario_is_refused_not_waited_on(tmp_path):
    """Opening a FIFO to read waits for a writer that never comes: the run once hung there
    (a real process, so that the old code fails by its timeout rather than hang the suite)."""
    os.mkfifo(tmp_path / "pipe.toml")
    done = subprocess.run([sys.executable, "-m", "softfall", "run", str(tmp_path / "pipe.toml")],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, done.stderr
    assert done.stderr.splitlines() == [f"error: scenario '{tmp_path / 'pipe.toml'}': not a "
                                        "regular file (a device or a pipe?); give a file"]
