"""One wording per warning, with the fall and the value, from both engines."""

import math
import re
import warnings

import pytest

from softfall import Options, Rover, Run, Scenario, Soil, Wheel, simulate
from softfall.errors import (
    ContactAngleWarning,
    CutShortWarning,
    ExtrapolationWarning,
    SoftfallInputError,
    UnloadingLineWarning,
)

from helpers import EXAMPLES, modified

DEEP = Soil(name="soft", n=1.0, k_c=0.0, k_phi=5.0e5, cohesion=100.0)


def _deep(**options):
    return Scenario(rover=Rover(40.0, 5.0, 4.0e4, 100.0), wheel=Wheel(0.2, 0.15), soil=DEEP,
                    drop_height=0.15, gravity=9.81, options=Options(**options),
                    run=Run(t_end=0.6, max_falls=2))


def _both(scenario):
    """Each engine's result and the warnings it emitted (category, message)."""
    found = {}
    for engine in ("fast", "reference"):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = simulate(scenario, engine=engine)
        found[engine] = (result, [(w.category, str(w.message)) for w in caught])
    return found


def test_density_law_warnings_name_the_fall_and_its_density(paper):
    found = _both(paper)
    (fast, fast_emitted), (reference, reference_emitted) = found["fast"], found["reference"]
    assert fast.warnings == reference.warnings and fast.warnings
    assert fast_emitted == reference_emitted
    assert all(category is ExtrapolationWarning for category, _ in fast_emitted)
    for message in fast.warnings:
        fall, density = re.match(r"fall (\d+): density ([\d.]+) kg/m\^3 is outside 1500-1800",
                                 message).groups()
        recorded = fast.falls.set_index("fall").loc[int(fall), "density [kg/m^3]"]
        assert float(density) == pytest.approx(recorded, abs=0.05)  # printed to 0.1 kg/m^3
        assert not 1500 <= recorded <= 1800
    inside = fast.falls[fast.falls["density [kg/m^3]"].between(1500, 1800)]["fall"]
    assert not any(message.startswith(f"fall {f}:") for f in inside for message in fast.warnings)


def test_wide_contact_warnings_name_the_fall_and_its_angle():
    found = _both(_deep())
    (fast, emitted), (reference, _) = found["fast"], found["reference"]
    assert fast.warnings == reference.warnings and fast.warnings
    assert {category for category, _ in emitted} == {ContactAngleWarning}
    for message in fast.warnings:
        fall, angle = re.match(r"fall (\d+): contact half-angle ([\d.]+) deg passes 45 deg, "
                               r"where the 'triangular' law stops holding", message).groups()
        sinkage = fast.falls.set_index("fall").loc[int(fall), "sinkage_max [m]"]
        # the half-angle of a chord at depth s in a circle of radius r: cos(theta) = 1 - s / r
        assert float(angle) == pytest.approx(math.degrees(math.acos(1 - sinkage / 0.2)),
                                             abs=0.051)
        assert float(angle) > 45


def test_wide_contact_refused_alike_by_both_engines():
    messages = []
    for engine in ("fast", "reference"):
        with pytest.raises(SoftfallInputError) as error:
            simulate(_deep(wide_contact="error"), engine=engine)
        messages.append(str(error.value))
    assert re.match(r"fall 1: contact half-angle [\d.]+ deg passes 45 deg, where the "
                    r"'triangular' law stops holding, and model.wide_contact = 'error'",
                    messages[0])
    fast_angle, reference_angle = (float(m.split()[4]) for m in messages)
    assert fast_angle == pytest.approx(reference_angle, abs=0.15)  # two integrators' turns


def test_raised_unloading_line_worded_alike(paper):
    soft = modified(paper, soil=Soil(name="soft-wong", n=0.5, k_c=2.0e4, k_phi=8.0e5,
                                     cohesion=1e3, wong_k0=1.0, wong_kuA=1.0),
                    options={"memory": "wong", "soil_change": "none"}, run={"max_falls": 2})
    found = _both(soft)
    (fast, emitted), (reference, _) = found["fast"], found["reference"]
    assert fast.warnings == reference.warnings == [
        "soil 'soft-wong': Wong's k_A = k_0 + k_uA z_A is too soft at small sinkage for the "
        "wheel's unloading line to stay under the virgin curve; its slope was raised to the "
        "least that does (no energy is created)"]
    assert [category for category, _ in emitted] == [UnloadingLineWarning]


def test_a_run_cut_short_while_sinking_is_worded_alike(paper, tmp_path):
    """Fall 1 of the paper case first stops at 21 ms: a run to 10 ms ends with the wheel still
    sinking. Both engines say so alike, and `run` as one line."""
    from click.testing import CliRunner

    from softfall.cli import main

    cut = modified(paper, options={"soil_change": "none"}, run={"t_end": 0.01})
    found = _both(cut)
    (fast, emitted), (reference, _) = found["fast"], found["reference"]
    message = ("fall 1: the wheel was still sinking when the run ended at t_end = 0.01 s; its "
               "sinkage_max and force_max are those it had reached by then, not its deepest "
               "point (a later run.t_end gives that)")
    assert fast.warnings == reference.warnings == [message]
    assert [category for category, _ in emitted] == [CutShortWarning]
    text = (EXAMPLES / "paper.toml").read_text()
    assert '"t_end [s]" = 3.0' in text
    (tmp_path / "cut.toml").write_text(text.replace('"t_end [s]" = 3.0', '"t_end [s]" = 0.01'))
    run = CliRunner().invoke(main, ["run", str(tmp_path / "cut.toml")])
    assert run.exit_code == 0, (run.output, run.exception)
    assert [line for line in run.stderr.splitlines() if "still sinking" in line] == [
        f"warning: {message}"]


def test_the_command_line_prints_a_warning_of_loading_as_one_line(tmp_path):
    """A scenario whose initial density is outside the density law's range: `run` says it of
    each fall whose soil the density law gives (the first too, once), or once of the soil if
    it stays constant, and `sweep` of the base scenario, each as one line ``warning: ...``, not
    as Python's warning with a source path (under this suite's warnings filter, "error", the
    warning once escaped `run` as an exception)."""
    from click.testing import CliRunner

    from softfall.cli import main

    text = (EXAMPLES / "paper.toml").read_text()
    assert '"density [g/cm^3]" = 1.6' in text
    (tmp_path / "loose.toml").write_text(text.replace('"density [g/cm^3]" = 1.6',
                                                      '"density [g/cm^3]" = 1.0'))
    (tmp_path / "sweep.toml").write_text('scenario = "loose.toml"\n[axes]\n'
                                         'drop_height = { start = 0.1, stop = 0.2, num = 2 }\n')
    outside = "is outside 1500-1800 kg/m^3"
    run = CliRunner().invoke(main, ["run", str(tmp_path / "loose.toml")])
    assert run.exit_code == 0, (run.output, run.exception)
    lines = [line for line in run.stderr.splitlines() if outside in line]
    assert lines[0] == ("warning: fall 1: density 1000.0 kg/m^3 is outside 1500-1800 kg/m^3, "
                        "the range taken for the density law (Eqs. 13-14): its moduli are an "
                        "extrapolation")
    assert all(re.match(r"warning: fall \d+: density", line) for line in lines)
    assert len(lines) == len({line.split(":")[1] for line in lines})  # one a fall
    constant = text.replace('"density [g/cm^3]" = 1.6', '"density [g/cm^3]" = 1.0').replace(
        'soil_change = "density-law"', 'soil_change = "none"')
    assert constant.count('soil_change = "none"') == 1
    (tmp_path / "constant.toml").write_text(constant)
    run = CliRunner().invoke(main, ["run", str(tmp_path / "constant.toml")])
    assert run.exit_code == 0, (run.output, run.exception)
    assert [line for line in run.stderr.splitlines() if outside in line] == [  # (no fall says it)
        "warning: density 1000.0 kg/m^3 is outside 1500-1800 kg/m^3, the range taken for the "
        "density law (Eqs. 13-14): its moduli are an extrapolation"]
    sweep = CliRunner().invoke(main, ["sweep", str(tmp_path / "sweep.toml"), "--out",
                                      str(tmp_path / "out")])
    assert sweep.exit_code == 0, (sweep.output, sweep.exception)
    assert [line for line in sweep.stderr.splitlines() if outside in line] == [
        "warning: density 1000.0 kg/m^3 is outside 1500-1800 kg/m^3, the range taken for the "
        "density law (Eqs. 13-14): its moduli are an extrapolation"]
    assert ".py:" not in run.stderr + sweep.stderr
