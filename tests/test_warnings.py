"""One wording per warning, with the fall and the value, from both engines."""

import math
import re
import warnings

import pytest

from softfall import Options, Rover, Run, Scenario, Soil, Wheel, simulate
from softfall.errors import (
    ContactAngleWarning,
    ExtrapolationWarning,
    SoftfallInputError,
    UnloadingLineWarning,
)

from helpers import modified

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
