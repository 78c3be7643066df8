"""Eqs. (1-8) against hand calculations from the paper's Table 1, and Eq. (5) round trips."""

import math

import numpy as np
import pytest

from softfall import get_soil
from softfall.pressure_sinkage import (
    bekker_from_reece,
    bekker_from_upadhyaya,
    bekker_pressure,
    bernstein_pressure,
    meirion_griffith_pressure,
    reece_from_bekker,
    reece_pressure,
    upadhyaya_from_bekker,
    upadhyaya_pressure,
    wong_repetitive_pressure,
    wong_residual_sinkage,
)

# Table 1 as printed (kN units), typed here independently of the shipped data file.
TABLE_1 = {
    "dry-sand": (1.10, 0.99, 1528.40, 1.04),
    "lete-sand": (0.79, 102.00, 5301.00, 1.30),
    "loam": (0.73, 41.60, 2471.00, 0.691),
    "clay": (0.50, 13.19, 692.00, 4.14),
    "heavy-clay": (0.13, 12.70, 1555.59, 68.95),
}


@pytest.mark.parametrize("name", TABLE_1)
@pytest.mark.parametrize("z", [0.01, 0.05, 0.1])
def test_bekker_matches_hand_calculation_from_table_1(name, z):
    n, k_c, k_phi, _ = TABLE_1[name]
    b = 0.1
    by_hand = (k_c * 1e3 / b + k_phi * 1e3) * math.exp(n * math.log(z))
    soil = get_soil(name)
    # Both sides are one product of doubles: agreement to a few ulps.
    assert bekker_pressure(z, soil.k_c, soil.k_phi, soil.n, b) == pytest.approx(by_hand, rel=1e-13)


def test_dry_sand_pressure_at_5_cm_by_hand():
    # (0.99/0.1 + 1528.40) kN/m^3.1 * 0.05^1.1, by hand: 1.1 ln 0.05 = -3.2953055,
    # e^-3.3 = 0.03688317, e^0.0046945 = 1.0047055, so 0.05^1.1 = 0.0370567 and
    # p = 1538.30 * 0.0370567 = 57.004 kPa (5 digits carried).
    soil = get_soil("dry-sand")
    assert bekker_pressure(0.05, soil.k_c, soil.k_phi, soil.n, 0.1) == pytest.approx(
        57.004e3, rel=1e-4)


@pytest.mark.parametrize("name", TABLE_1)
def test_eq5_round_trips(name):
    soil = get_soil(name)
    b, gamma = 0.15, 1.6e3 * 9.81
    k_c_prime, k_phi_prime = reece_from_bekker(soil.k_c, soil.k_phi, soil.n, b, soil.cohesion,
                                               gamma)
    assert np.allclose(bekker_from_reece(k_c_prime, k_phi_prime, soil.n, b, soil.cohesion, gamma),
                       (soil.k_c, soil.k_phi), rtol=1e-14)
    k_1, k_2 = upadhyaya_from_bekker(soil.k_c, soil.k_phi, soil.n, b)
    assert np.allclose(bekker_from_upadhyaya(k_1, k_2, soil.n, b), (soil.k_c, soil.k_phi),
                       rtol=1e-14)
    # Eq. (5) says k_1 = c k'_c and k_2 = gamma k'_phi.
    assert k_1 == pytest.approx(soil.cohesion * k_c_prime, rel=1e-14)
    assert k_2 == pytest.approx(gamma * k_phi_prime, rel=1e-14)
    # And the three forms give one pressure at the plate width they were converted at.
    z = np.array([0.005, 0.02, 0.08])
    bekker = bekker_pressure(z, soil.k_c, soil.k_phi, soil.n, b)
    assert np.allclose(reece_pressure(z, soil.cohesion, gamma, k_c_prime, k_phi_prime, soil.n, b),
                       bekker, rtol=1e-13)
    assert np.allclose(upadhyaya_pressure(z, k_1, k_2, soil.n, b), bekker, rtol=1e-13)


def test_meirion_griffith_reduces_to_bernstein_and_scales_with_diameter():
    z = np.linspace(0, 0.05, 7)
    assert np.allclose(meirion_griffith_pressure(z, 2e6, 1.1, 0.3, 0.0),
                       bernstein_pressure(z, 2e6, 1.1), rtol=1e-15)
    # doubling the diameter multiplies pressure by 2^m
    ratio = meirion_griffith_pressure(0.02, 2e6, 1.1, 0.6, 0.39) / meirion_griffith_pressure(
        0.02, 2e6, 1.1, 0.3, 0.39)
    assert ratio == pytest.approx(2**0.39, rel=1e-14)


def test_wong_unloading_line():
    soil = get_soil("dry-sand")
    b, z_a, k_0, k_ua = 0.1, 0.04, 1e6, 3e8
    args = (soil.k_c, soil.k_phi, soil.n, b, k_0, k_ua)
    p_a = bekker_pressure(z_a, soil.k_c, soil.k_phi, soil.n, b)
    k_a = k_0 + k_ua * z_a  # Eq. (8)
    z_r = wong_residual_sinkage(z_a, *args)
    assert z_r == pytest.approx(z_a - p_a / k_a, rel=1e-14)
    # continuous at z_A, zero at z_r, slope k_A between, virgin curve beyond
    assert wong_repetitive_pressure(z_a, z_a, *args) == pytest.approx(p_a, rel=1e-14)
    assert wong_repetitive_pressure(z_r, z_a, *args) == pytest.approx(0.0, abs=1e-9 * p_a)
    z1, z2 = z_r + 0.3 * (z_a - z_r), z_r + 0.7 * (z_a - z_r)
    slope = (wong_repetitive_pressure(z2, z_a, *args) - wong_repetitive_pressure(z1, z_a, *args)
             ) / (z2 - z1)
    assert slope == pytest.approx(k_a, rel=1e-9)
    assert wong_repetitive_pressure(0.06, z_a, *args) == pytest.approx(
        bekker_pressure(0.06, soil.k_c, soil.k_phi, soil.n, b), rel=1e-14)
    assert wong_repetitive_pressure(0.5 * z_r, z_a, *args) == 0.0
