"""Eqs. (17-24) and the arc integral: closed forms, limits and a second quadrature."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from softfall import get_soil
from softfall.errors import SinkageBeyondRadiusError
from softfall.wheel_force import (
    FORCE_LAW_SLOPES,
    bekker_arc_small_angle_factor,
    contact_from_bekker,
    contact_half_angle,
    geometry_factor,
    normal_force_bekker_arc,
    normal_force_triangular,
    normal_force_triangular_exact,
    sinkage_modulus,
)


def _contact(name="dry-sand", radius=0.2, width=0.15, m=0.0):
    soil = get_soil(name)
    return soil, contact_from_bekker(radius, width, soil.n, soil.k_c, soil.k_phi, m)


def test_k_z_by_hand_for_dry_sand():
    # Eq. (22-23) with m = 0: k_z = f sqrt(r) (k_c + b k_phi)
    # = 1.4286 * 0.4472136 * (990 + 0.15 * 1528400) = 0.63888935 * 230250 = 147104.3
    _, contact = _contact()
    assert contact.k_z == pytest.approx(147104.3, rel=1e-6)


def test_reece_form_of_eq_23_by_hand():
    # Dry sand, m = 0.39: G = f sqrt(r) (2r)^m / b^(n-1) = 1.4286 * 0.4472136 * 0.4^0.39
    # (0.6995253) / 0.15^0.1 (e^-0.1897120 = 0.8271973) = 0.5402813 (Eq. 22); with Eq. (5)'s
    # c k'_c = b^(n-1) k_c, gamma k'_phi = b^(n-1) k_phi, Eq. (23) gives k_z = 0.4469192 *
    # (990 + 0.15 * 1528400) = 102,903.2 by both the Reece and the Bekker path.
    soil, contact = _contact(m=0.39)
    radius, width = 0.2, 0.15
    assert geometry_factor(radius, width, soil.n, 0.39) == pytest.approx(0.5402813, rel=1e-6)
    c_kc = 0.15**0.1 * 990.0  # c k'_c by Eq. (5), in Pa
    gamma_kphi = 0.15**0.1 * 1528400.0  # gamma k'_phi by Eq. (5), in N/m^3
    assert sinkage_modulus(radius, width, soil.n, c_kc, gamma_kphi, 0.39) == pytest.approx(
        102903.2, rel=1e-6)
    assert contact.k_z == pytest.approx(102903.2, rel=1e-6)


def test_triangular_tends_to_sqrt2_form_of_eq_19():
    # As z/r -> 0, Eq. (17) tends to sqrt(2) b S_m sqrt(r z); the paper's f = 1.4286 is 1.02 %
    # above sqrt(2). At z/r = 1e-6 the remaining geometric error is O(z/r).
    _, contact = _contact()
    z = 0.2e-6
    ratio = normal_force_triangular_exact(z, contact) / normal_force_triangular(z, contact)
    assert ratio == pytest.approx(math.sqrt(2) / 1.4286, rel=1e-6)
    assert 1 - ratio == pytest.approx(0.0101, abs=1e-4)


def test_triangular_exact_equals_eq_17():
    soil, contact = _contact()
    z, r, b = 0.03, 0.2, 0.15
    theta = math.acos(1 - z / r)
    s_m = (soil.k_c / b + soil.k_phi) * z**soil.n
    assert normal_force_triangular_exact(z, contact) == pytest.approx(
        r * b * s_m * 2 * (1 - math.cos(theta)) / theta, rel=1e-13)


@pytest.mark.parametrize("name", ["dry-sand", "lete-sand", "clay", "heavy-clay"])
@pytest.mark.parametrize("depth", [1e-4, 0.01, 0.05, 0.12, 0.199])
def test_bekker_arc_matches_adaptive_quadrature(name, depth):
    soil, contact = _contact(name)
    r, b = 0.2, 0.15
    theta_1 = math.acos(1 - depth / r)

    def integrand(theta):
        return (r * (math.cos(theta) - math.cos(theta_1))) ** soil.n * math.cos(theta)

    reference = 2 * b * r * contact.pressure_coefficient * quad(
        integrand, 0, theta_1, epsabs=0, epsrel=1e-13, limit=200)[0]
    assert normal_force_bekker_arc(depth, contact) == pytest.approx(reference, rel=1e-11)


@pytest.mark.parametrize("law", list(FORCE_LAW_SLOPES), ids=lambda law: law.__name__)
@pytest.mark.parametrize("name", ["dry-sand", "clay"])
@pytest.mark.parametrize("depth", [1e-5, 0.01, 0.12, 0.199])
def test_each_laws_slope_integrates_to_its_rise(law, name, depth):
    """The closed-form dF/ds (which raises Wong's line to the tangent) integrated by adaptive
    quadrature over [depth/2, depth] must give the law's rise F(depth) - F(depth/2), a second
    method. Tolerance 1e-12 of F(depth), ten times quad's epsrel (measured: at most 2.5e-15)."""
    _, contact = _contact(name)
    slope = FORCE_LAW_SLOPES[law]
    rise = quad(lambda s: float(slope(s, law(s, contact), contact)), depth / 2, depth,
                epsabs=0, epsrel=1e-13, limit=200)[0]
    force = law(depth, contact)
    assert rise == pytest.approx(force - law(depth / 2, contact), abs=1e-12 * force)


def test_the_half_angle_is_eq_18s_and_zero_without_contact():
    """theta_1 = arccos(1 - s/r), computed as 2 arcsin(sqrt(s/2r)): to 1e-12 where the arccos
    keeps its digits (s/r >= 1e-3), and 0, quietly, at s = 0 and at the -3.2e-22 m a Wong
    fall's rounding once gave (the arcsin's sqrt of it had warned and given NaN)."""
    r = 0.2
    depths = r * np.array([1e-3, 0.01, 0.1, 0.5, 1.0])
    expected = [math.acos(1 - s / r) for s in depths]
    assert contact_half_angle(depths, r) == pytest.approx(expected, rel=1e-12)
    assert np.all(contact_half_angle(np.array([-3.2e-22, 0.0]), r) == 0.0)


def test_bekker_arc_small_sinkage_closed_form():
    soil, contact = _contact()
    z = 2e-7  # z/r = 1e-6: the closed form's relative error is O(z/r)
    closed = bekker_arc_small_angle_factor(soil.n) * math.sqrt(0.2) * (
        soil.k_c + 0.15 * soil.k_phi) * z ** (soil.n + 0.5)
    assert normal_force_bekker_arc(z, contact) == pytest.approx(closed, rel=1e-5)
    # docs/model.md: at n = 1.1 the arc law is 1.28 times the paper's force
    assert bekker_arc_small_angle_factor(1.1) / 1.4286 == pytest.approx(1.28, abs=0.005)


def test_forces_are_vectorised_and_zero_at_zero():
    _, contact = _contact()
    z = np.array([0.0, 0.01, 0.02])
    for law in (normal_force_triangular, normal_force_triangular_exact, normal_force_bekker_arc):
        forces = law(z, contact)
        assert forces.shape == (3,) and forces[0] == 0.0 and np.all(np.diff(forces) > 0)


def test_past_the_radius_is_a_clear_error():
    _, contact = _contact()
    for law in (normal_force_triangular, normal_force_triangular_exact, normal_force_bekker_arc):
        with pytest.raises(SinkageBeyondRadiusError, match="exceeds the wheel radius"):
            law(0.21, contact)
