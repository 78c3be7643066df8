"""Normal force of soft soil on a rigid wheel sinking without rolling (the paper's Eqs. 15-24).

Three force laws, picked by name from :data:`FORCE_LAWS` (docs/model.md):

``triangular`` (default, the paper's Eq. 24)
    ``F = k_z s^(n+1/2)`` with ``k_z = G (c k'_c + gamma b k'_phi)`` (Eqs. 22-23).
``triangular-exact`` (Eq. 17 without the small-angle step of Eqs. 18-19)
    ``F = 2 b S_m s / theta_1``.
``bekker-arc`` (beyond the paper)
    Bekker's pressure at every point of the symmetric contact arc,
    ``F = 2 b r integral_0^theta_1 p(r (cos theta - cos theta_1)) cos theta d theta``.

The equations are :mod:`softfall.equations`' (the fast engine's too), on numpy arrays here.
SI throughout: sinkage ``s`` [m], radius ``r`` and width ``b`` [m], force [N]. The pressure under
the wheel's lowest point is ``S_m = K s^n`` with ``K = (k_c/b + k_phi) (2r)^m`` [N/m^(n+2)],
the Bekker form of Eq. (20) including Meirion-Griffith's diameter factor (Eq. 6).
"""

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.special import gamma as gamma_function
from scipy.special import roots_jacobi

from . import equations as eq
from .equations import TRIANGLE_FACTOR
from .errors import SinkageBeyondRadiusError

#: Contact half-angle up to which the triangular stress distribution is taken to hold [rad].
TRIANGULAR_VALID_ANGLE = np.pi / 4

#: Gauss-Jacobi nodes for the arc integral; the integrand left after the weight is analytic.
ARC_QUADRATURE_NODES = 24


@dataclass(frozen=True)
class Contact:
    """What a force law needs of one wheel on one soil state, in SI units.

    ``radius``, ``width`` [m]; ``n`` [-]; ``pressure_coefficient`` ``K`` [N/m^(n+2)] so that the
    pressure under the lowest point is ``K s^n``; ``k_z`` [N/m^(n+1/2)] of Eq. (23).
    """

    radius: float
    width: float
    n: float
    pressure_coefficient: float
    k_z: float


def contact_half_angle(sinkage, radius):
    r"""Contact half-angle :math:`\theta_1 = \arccos(1 - s/r)` [rad] (Eq. 18's geometry)."""
    return eq.contact_half_angle(np.asarray(sinkage, dtype=float), radius)


def geometry_factor(radius, width, n, m=0.0, f=TRIANGLE_FACTOR):
    r"""Geometrical constant of Eq. (22): :math:`G = f \sqrt{r} (2r)^m / b^{n-1}`."""
    return eq.geometry_factor(radius, width, n, m, f)


def sinkage_modulus(radius, width, n, k_c_prime_c, k_phi_prime_gamma, m=0.0):
    r"""Soil stiffness modulus of Eq. (23): :math:`k_z = G (c k'_c + \gamma b k'_\phi)`.

    ``k_c_prime_c`` is the product ``c k'_c`` [Pa], ``k_phi_prime_gamma`` the product
    ``gamma k'_phi`` [N/m^3]. Returns ``k_z`` [N/m^(n+1/2)].
    """
    return eq.sinkage_modulus(radius, width, n, k_c_prime_c, k_phi_prime_gamma, m)


def contact_from_bekker(radius, width, n, k_c, k_phi, m=0.0):
    """The :class:`Contact` of a wheel on a soil with Bekker moduli ``k_c``, ``k_phi`` (SI).

    Uses Eq. (5) for the Reece products: ``c k'_c = b^(n-1) k_c``, ``gamma k'_phi = b^(n-1) k_phi``.
    """
    pressure_coefficient, k_z = eq.contact_moduli(radius, width, n, k_c, k_phi, m)
    return Contact(radius=radius, width=width, n=n, pressure_coefficient=pressure_coefficient,
                   k_z=float(k_z))


def beyond_radius(sinkage, radius) -> SinkageBeyondRadiusError:
    """The clear error for a sinkage [m] that reached the wheel's radius [m]."""
    return SinkageBeyondRadiusError(
        f"sinkage {sinkage:.6g} m reaches or exceeds the wheel radius {radius:.6g} m: no force law "
        "of the model holds there (docs/model.md); use a larger wheel, a stiffer soil or a lower "
        "drop")


def _check_within_radius(sinkage, radius):
    if np.any(np.asarray(sinkage) > radius):
        raise beyond_radius(float(np.max(sinkage)), radius)


def normal_force_triangular(sinkage, contact: Contact):
    r"""Paper's wheel force, Eq. (24): :math:`F = k_z s^{n+1/2}` [N]."""
    _check_within_radius(sinkage, contact.radius)
    with np.errstate(divide="ignore"):  # (s = 0: exp(-inf) = 0)
        return eq.triangular_force(np.asarray(sinkage, dtype=float), contact.k_z,
                                           contact.n)


def normal_force_triangular_exact(sinkage, contact: Contact):
    r"""Eq. (17) without the small-angle step: :math:`F = 2 b S_m s / \theta_1` [N].

    :math:`r b S_m \, 2 (1 - \cos\theta_1)/\theta_1` with :math:`1 - \cos\theta_1 = s/r`. As
    ``s/r -> 0`` it tends to ``sqrt(2) b S_m sqrt(r s)``, Eq. (19) with ``f = sqrt(2)``.
    """
    _check_within_radius(sinkage, contact.radius)
    sinkage = np.asarray(sinkage, dtype=float)
    theta_1 = contact_half_angle(sinkage, contact.radius)
    safe_theta = np.where(theta_1 > 0, theta_1, 1.0)
    with np.errstate(divide="ignore"):
        force = eq.triangular_exact_force(sinkage, safe_theta, contact.width,
                                                  contact.pressure_coefficient, contact.n)
    return np.where(theta_1 > 0, force, 0.0)


@lru_cache(maxsize=64)
def jacobi_rule(n: float, nodes: int):
    """Gauss-Jacobi nodes and weights for the weight (1-x)^n on [-1, 1] (cached by n)."""
    return roots_jacobi(nodes, n, 0.0)


def normal_force_bekker_arc(sinkage, contact: Contact, nodes: int = ARC_QUADRATURE_NODES):
    r"""Bekker's pressure integrated over the symmetric contact arc [N] (docs/model.md, law 3).

    .. math:: F = 2 b r \int_0^{\theta_1} K \left[r(\cos\theta - \cos\theta_1)\right]^n
              \cos\theta \, d\theta

    Integrated by Gauss-Jacobi quadrature (:func:`softfall.equations.arc_force`), exact to
    rounding for ``nodes = 24`` (checked against adaptive quadrature in the tests).
    """
    _check_within_radius(sinkage, contact.radius)
    theta_1 = contact_half_angle(sinkage, contact.radius)
    x, w = jacobi_rule(float(contact.n), nodes)
    force = eq.arc_force(np.where(theta_1 > 0, theta_1, 1.0), contact.radius,
                                 contact.width, contact.pressure_coefficient, contact.n, x, w)
    return np.where(theta_1 > 0, force, 0.0)


def bekker_arc_small_angle_factor(n):
    r"""``2^(3/2) C_n`` with :math:`C_n = \sqrt{\pi}\,\Gamma(n+1) / (2\Gamma(n+3/2))`.

    For small sinkage ``bekker-arc`` is ``2^(3/2) C_n sqrt(r) (k_c + b k_phi) (2r)^m s^(n+1/2)``,
    which is the paper's Eq. (24) with ``f`` replaced by this factor.
    """
    c_n = np.sqrt(np.pi) * gamma_function(n + 1.0) / (2.0 * gamma_function(n + 1.5))
    return 2.0**1.5 * c_n


#: Force laws by name (docs/model.md). Each takes ``(sinkage [m], Contact)`` and returns force [N].
FORCE_LAWS = {
    "triangular": normal_force_triangular,
    "triangular-exact": normal_force_triangular_exact,
    "bekker-arc": normal_force_bekker_arc,
}

def _slope_triangular(sinkage, force, contact: Contact):
    return eq.triangular_slope(force, sinkage, contact.n)


def _slope_triangular_exact(sinkage, force, contact: Contact):
    theta_1 = contact_half_angle(sinkage, contact.radius)
    return eq.triangular_exact_slope(force, sinkage, theta_1, contact.radius, contact.n)


def _slope_bekker_arc(sinkage, force, contact: Contact):
    theta_1 = contact_half_angle(sinkage, contact.radius)
    x, w = jacobi_rule(float(contact.n), ARC_QUADRATURE_NODES)
    return eq.arc_slope(theta_1, contact.radius, contact.width, contact.pressure_coefficient,
                        contact.n, x, w)


#: The slope dF/ds [N/m] of each law of FORCE_LAWS (keyed by it), in closed form, at sinkage
#: s > 0 [m] where its force is F [N]: ``(s, F, Contact)``.
FORCE_LAW_SLOPES = {
    normal_force_triangular: _slope_triangular,
    normal_force_triangular_exact: _slope_triangular_exact,
    normal_force_bekker_arc: _slope_bekker_arc,
}

#: Laws that rest on the triangular stress distribution, valid up to 45 degrees.
TRIANGULAR_LAWS = ("triangular", "triangular-exact")


@dataclass(frozen=True)
class UnloadingLine:
    """Wong's unloading and reloading line on the wheel (Eqs. 7-8; docs/model.md, memory ``wong``).

    ``F = max(0, F_A - slope (z_A - z))`` for sinkage ``z <= z_A`` [m]; ``depth`` is ``z_A``
    [m], ``force`` is ``F_A`` [N], ``slope`` [N/m].
    """

    depth: float
    force: float
    slope: float

    @property
    def release(self) -> float:
        """Sinkage where the line reaches zero force, ``z_r`` [m]."""
        return self.depth - self.force / self.slope

    def __call__(self, sinkage):
        return eq.line_force(self.depth, self.force, self.slope, np.asarray(sinkage, dtype=float))

    def extended(self, sinkage):
        """The line carried on past its release (:func:`softfall.equations.line_extended`)."""
        return eq.line_extended(self.depth, self.force, self.slope,
                                np.asarray(sinkage, dtype=float))


def wong_unloading_line(law, contact: Contact, z_a: float, k_0: float, k_ua: float):
    """The wheel's unloading line from ``z_A`` and whether its slope had to be raised.

    docs/model.md: ``F = F_A max(0, 1 - k_A (z_A - z)/p_A)`` with ``k_A = k_0 + k_uA z_A`` (Eq. 8)
    and ``p_A`` the bottom pressure at ``z_A``: a line of slope ``F_A k_A / p_A``, zero at
    ``z_r = z_A - p_A/k_A``. Where that slope is below both the secant ``F_A/z_A`` and the
    tangent ``dF/dz`` of the virgin curve at ``z_A``, the line would leave the soil above its
    original surface or run above the virgin curve, and the soil would give back more energy than
    it took (small ``z_A`` with ``n < 1`` always does). There the slope is raised to the larger
    of the two, the least that keeps the line under the virgin curve; the paper is silent on it.
    """
    force_a = float(law(z_a, contact))
    tangent = float(FORCE_LAW_SLOPES[law](z_a, force_a, contact))
    slope, raised = eq.unloading_slope(
        force_a, float(eq.power(z_a, contact.n)) * contact.pressure_coefficient, z_a,
        k_0, k_ua, tangent)
    return UnloadingLine(z_a, force_a, float(slope)), bool(raised)
