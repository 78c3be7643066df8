"""Eqs. (9-14, 30-31): multipass, density law, Reece constants; Table 3 reproduced."""

import math
from dataclasses import replace

import numpy as np
import pytest

from softfall import get_soil
from softfall.errors import ExtrapolationWarning
from softfall.pressure_sinkage import reece_from_bekker
from softfall.soil_change import (
    STANDARD_GRAVITY,
    density_law_moduli,
    density_law_units,
    multipass_factor,
    soil_of_fall,
)
from softfall.soils import soil_from_table
from softfall.wheel_force import sinkage_modulus


def test_table_3_exactly():
    # Table 3: relative change 3.48, 6.96, 10.44, 13.92, 17.40 % for n_p = 1..5 (k_3 = 0.0348).
    percent = (multipass_factor(np.arange(1, 6)) - 1.0) * 100
    assert [round(float(p), 2) for p in percent] == [3.48, 6.96, 10.44, 13.92, 17.40]


def test_untouched_soil_ignores_slip_and_slip_term_saturates_at_k2():
    assert multipass_factor(0, slip=0.9) == 1.0
    # Full slip adds (1 - e^(-1/0.1178)) 0.1672 = 16.7 %: the paper's "up to 16.7 %".
    slip_term = multipass_factor(1, slip=1.0) - multipass_factor(1, slip=0.0)
    assert slip_term == pytest.approx((1 - math.exp(-1 / 0.1178)) * 0.1672, rel=1e-14)
    assert round(100 * float(slip_term), 1) == 16.7


def test_density_law_by_hand_at_1_6():
    # Eq. (14) at 1.6 g/cm^3 by hand: 6.7547*4.096 - 20.5060*2.56 + 16.4391*1.6 - 1.0548
    # = 27.6672512 - 52.49536 + 26.30256 - 1.0548 = 0.4196512 kgf/cm^3 (n = 1);
    # Eq. (13): 54.1103*4.096 - 297.7516*2.56 + 533.0698*1.6 - 312.9684 = -0.6650272 kgf/cm^2.
    u_c, u_phi = density_law_units(1.0)
    assert u_c == pytest.approx(9.80665e4, rel=1e-15)
    assert u_phi == pytest.approx(9.80665e6, rel=1e-15)
    k_c, k_phi = density_law_moduli(1600.0, 1.0)
    assert k_phi == pytest.approx(0.4196512 * 9.80665e6, rel=1e-12)
    assert k_c == pytest.approx(-0.6650272 * 9.80665e4, rel=1e-12)


def test_density_rise_of_3_5_percent_raises_k_phi_about_45_percent():
    _, before = density_law_moduli(1600.0, 1.0)
    _, after = density_law_moduli(1600.0 * 1.0348, 1.0)
    assert after / before == pytest.approx(1.45, abs=0.01)


def test_density_law_warns_outside_its_range():
    with pytest.warns(ExtrapolationWarning, match="1900"):
        density_law_moduli(1900.0, 1.0)


def _sand(cohesion):
    return soil_from_table("sand", {"moduli": "density-law", "n [-]": 1.0,
                                    "density [g/cm^3]": 1.6, "cohesion [Pa]": cohesion,
                                    "multipass_k1 [-]": 0.1178, "multipass_k2 [-]": 0.1672,
                                    "multipass_k3 [-]": 0.0348})


def test_cohesion_cancels_from_k_z_under_eq_30():
    radius, width, gravity = 0.2, 0.15, 9.81
    k_z = [soil_of_fall(_sand(c), 3, radius, width, gravity, "density-law").contact.k_z
           for c in (50.0, 220.0, 5000.0)]
    assert k_z[0] == pytest.approx(k_z[1], rel=1e-14) == pytest.approx(k_z[2], rel=1e-14)
    # And through the Reece constants of Eq. (30), Eq. (23) gives the same k_z.
    fall = soil_of_fall(_sand(220.0), 3, radius, width, gravity, "density-law")
    k_c_prime, k_phi_prime = reece_from_bekker(fall.k_c, fall.k_phi, 1.0, width, fall.cohesion,
                                               fall.unit_weight)
    via_reece = sinkage_modulus(radius, width, 1.0, fall.cohesion * k_c_prime,
                                fall.unit_weight * k_phi_prime)
    assert via_reece == pytest.approx(fall.contact.k_z, rel=1e-13)


@pytest.mark.parametrize("fall", [1, 2, 3, 4, 5, 6])
def test_reece_update_grows_k_z_as_table_3(fall):
    soil = get_soil("table2-lunar")
    first = soil_of_fall(soil, 1, 0.3, 0.2, 1.62, "reece").contact.k_z
    later = soil_of_fall(soil, fall, 0.3, 0.2, 1.62, "reece")
    assert later.contact.k_z / first == pytest.approx(1 + 0.0348 * (fall - 1), rel=1e-13)
    assert later.cohesion == pytest.approx(220.0 * (1 + 0.0348 * (fall - 1)), rel=1e-14)


def test_constant_soil_never_changes():
    soil = get_soil("table2-lunar")
    assert {soil_of_fall(soil, k, 0.3, 0.2, 1.62, "none").contact.k_z for k in range(1, 6)} == {
        soil_of_fall(soil, 1, 0.3, 0.2, 1.62, "none").contact.k_z}


def test_reece_gravity_scaling_softens_the_frictional_term():
    soil = replace(get_soil("dry-sand"), k_c=0.0)
    earth = soil_of_fall(soil, 1, 0.2, 0.1, STANDARD_GRAVITY, reece_gravity_scaling=True)
    mars = soil_of_fall(soil, 1, 0.2, 0.1, 3.71, reece_gravity_scaling=True)
    assert earth.k_phi == pytest.approx(soil.k_phi, rel=1e-15)
    assert mars.contact.k_z / earth.contact.k_z == pytest.approx(3.71 / STANDARD_GRAVITY,
                                                                 rel=1e-14)
