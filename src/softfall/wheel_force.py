"""Normal force of soft soil on a rigid wheel sinking without rolling (the paper's Eqs. 15-24).

Three force laws, picked by name from :data:`FORCE_LAWS` (docs/model.md):

``triangular`` (default, the paper's Eq. 24)
    ``F = k_z s^(n+1/2)`` with ``k_z = G (c k'_c + gamma b k'_phi)`` (Eqs. 22-23).
``triangular-exact`` (Eq. 17 without the small-angle step of Eqs. 18-19)
    ``F = 2 b S_m s / theta_1``.
``bekker-arc`` (beyond the paper)
    Bekker's pressure at every point of the symmetric contact arc,
    ``F = 2 b r integral_0^theta_1 p(r (cos theta - cos theta_1)) cos theta d theta``.

SI throughout: sinkage ``s`` [m], radius ``r`` and width ``b`` [m], force [N]. The pressure under
the wheel's lowest point is ``S_m = K s^n`` with ``K = (k_c/b + k_phi) (2r)^m`` [N/m^(n+2)],
the Bekker form of Eq. (20) including Meirion-Griffith's diameter factor (Eq. 6).
"""

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.special import gamma as gamma_function
from scipy.special import roots_jacobi

from .errors import SinkageBeyondRadiusError

#: Eq. (19)'s factor in ``theta_1 = f sqrt(z/r)``. Note that ``2/f = 1.4`` while the fitted slope
#: 0.98 of Eq. (17)'s bracket gives ``0.98 sqrt(2) = 1.386``, and the exact small-angle limit of
#: Eq. (17) is ``sqrt(2) = 1.414``: ``f`` is 1.0 % above that limit (docs/model.md:
#: reported, not hidden).
TRIANGLE_FACTOR = 1.4286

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
    return np.arccos(1.0 - np.asarray(sinkage, dtype=float) / radius)


def geometry_factor(radius, width, n, m=0.0, f=TRIANGLE_FACTOR):
    r"""Geometrical constant of Eq. (22): :math:`G = f \sqrt{r} (2r)^m / b^{n-1}`."""
    return f * np.sqrt(radius) * np.power(2.0 * radius, m) / np.power(width, n - 1.0)


def sinkage_modulus(radius, width, n, k_c_prime_c, k_phi_prime_gamma, m=0.0):
    r"""Soil stiffness modulus of Eq. (23): :math:`k_z = G (c k'_c + \gamma b k'_\phi)`.

    ``k_c_prime_c`` is the product ``c k'_c`` [Pa], ``k_phi_prime_gamma`` the product
    ``gamma k'_phi`` [N/m^3]. Returns ``k_z`` [N/m^(n+1/2)].
    """
    return geometry_factor(radius, width, n, m) * (k_c_prime_c + width * k_phi_prime_gamma)


def contact_from_bekker(radius, width, n, k_c, k_phi, m=0.0):
    """The :class:`Contact` of a wheel on a soil with Bekker moduli ``k_c``, ``k_phi`` (SI).

    Uses Eq. (5) for the Reece products: ``c k'_c = b^(n-1) k_c``, ``gamma k'_phi = b^(n-1) k_phi``.
    """
    scale = width ** (n - 1.0)
    return Contact(
        radius=radius,
        width=width,
        n=n,
        pressure_coefficient=(k_c / width + k_phi) * (2.0 * radius) ** m,
        k_z=float(sinkage_modulus(radius, width, n, scale * k_c, scale * k_phi, m)),
    )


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
    return contact.k_z * np.power(sinkage, contact.n + 0.5)


def normal_force_triangular_exact(sinkage, contact: Contact):
    r"""Eq. (17) without the small-angle step: :math:`F = 2 b S_m s / \theta_1` [N].

    :math:`r b S_m \, 2 (1 - \cos\theta_1)/\theta_1` with :math:`1 - \cos\theta_1 = s/r`. As
    ``s/r -> 0`` it tends to ``sqrt(2) b S_m sqrt(r s)``, Eq. (19) with ``f = sqrt(2)``.
    """
    _check_within_radius(sinkage, contact.radius)
    sinkage = np.asarray(sinkage, dtype=float)
    theta_1 = contact_half_angle(sinkage, contact.radius)
    pressure = contact.pressure_coefficient * np.power(sinkage, contact.n)
    safe_theta = np.where(theta_1 > 0, theta_1, 1.0)
    return np.where(theta_1 > 0, 2.0 * contact.width * pressure * sinkage / safe_theta, 0.0)


@lru_cache(maxsize=64)
def jacobi_rule(n: float, nodes: int):
    """Gauss-Jacobi nodes and weights for the weight (1-x)^n on [-1, 1] (cached by n)."""
    return roots_jacobi(nodes, n, 0.0)


def normal_force_bekker_arc(sinkage, contact: Contact, nodes: int = ARC_QUADRATURE_NODES):
    r"""Bekker's pressure integrated over the symmetric contact arc [N] (docs/model.md, law 3).

    .. math:: F = 2 b r \int_0^{\theta_1} K \left[r(\cos\theta - \cos\theta_1)\right]^n
              \cos\theta \, d\theta

    With :math:`\theta = \theta_1 (1+x)/2` the integrand is :math:`(1-x)^n` times an analytic
    function of ``x``, integrated by Gauss-Jacobi quadrature (weight :math:`(1-x)^n`), exact to
    rounding for ``nodes = 24`` (checked against adaptive quadrature in the tests).
    """
    _check_within_radius(sinkage, contact.radius)
    sinkage = np.asarray(sinkage, dtype=float)
    n, r = contact.n, contact.radius
    x, w = jacobi_rule(float(n), nodes)
    theta_1 = contact_half_angle(sinkage, r)[..., None]
    u = 0.5 * (1.0 + x)
    # cos(theta_1 u) - cos(theta_1) = 2 sin(theta_1 (1+u)/2) sin(theta_1 (1-u)/2), and
    # sin(theta_1 (1-u)/2) = (1-x) (theta_1/4) sinc, which takes the weight's (1-x) out.
    half_gap = theta_1 * (1.0 - x) / 4.0
    smooth = 2.0 * np.sin(theta_1 * (1.0 + u) / 2.0) * (theta_1 / 4.0) * np.sinc(half_gap / np.pi)
    integrand = np.power(r * smooth, n) * np.cos(theta_1 * u)
    integral = 0.5 * theta_1[..., 0] * (integrand @ w)
    return 2.0 * contact.width * r * contact.pressure_coefficient * integral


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
        return np.maximum(0.0, self.force - self.slope * (self.depth - sinkage))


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
    pressure_a = contact.pressure_coefficient * z_a**contact.n
    wong_slope = force_a * (k_0 + k_ua * z_a) / pressure_a
    step = 1e-6 * z_a  # second-order backward difference, never past z_A
    tangent = float(3 * law(z_a, contact) - 4 * law(z_a - step, contact)
                    + law(z_a - 2 * step, contact)) / (2 * step)
    floor = max(force_a / z_a, tangent)
    return UnloadingLine(z_a, force_a, max(wong_slope, floor)), wong_slope < floor
