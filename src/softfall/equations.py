"""The soil and force equations of the model, written once: the paper's Eqs. (6), (8), (9-10),
(13-14) with (31), (17), (20), (22-24) and the arc law.

Each is written once, as plain Python on numpy: the public functions of
:mod:`softfall.soil_change` and :mod:`softfall.wheel_force` (and through them the reference
engine) call it on arrays, so it uses numpy's functions, and its branches are on parameters
(the exponent, the soil change), never on the arrays. :data:`compiled` holds the same functions
compiled by numba for scalars, calling each other compiled, which the fast engine calls (each
compiled once; LLVM inlines them into its loop).
"""

import types

import numpy as np
from numba import njit

#: As the fast engine's (softfall.engine.layout.CALLED); not inlined by numba, which would type
#: each copy anew at every use (~3 s of the engine's compile)
KERNEL = dict(cache=True, nogil=True, error_model="numpy", fastmath={"contract"},
              _nrt=False)

#: Standard gravity [m/s^2]: Eq. (31)'s kgf to N factor, a unit conversion, not a planet's
#: gravity.
STANDARD_GRAVITY = 9.80665
#: Eq. (19)'s factor in ``theta_1 = f sqrt(z/r)``. Note that ``2/f = 1.4`` while the fitted
#: slope 0.98 of Eq. (17)'s bracket gives ``0.98 sqrt(2) = 1.386``, and the exact small-angle
#: limit of Eq. (17) is ``sqrt(2) = 1.414``: ``f`` is 1.0 % above that limit (docs/model.md:
#: reported, not hidden).
TRIANGLE_FACTOR = 1.4286
#: Mass densities [kg/m^3] over which Eqs. (13-14) are taken as fitted. The paper does not
#: state the range of its source data [16]; 1500-1800 kg/m^3 is an assumption: the cubic for
#: k_phi rises monotonically from 1473 kg/m^3 on, and loose-to-dense dry sands lie in this band.
DENSITY_LAW_RANGE = (1500.0, 1800.0)
#: Coefficients of Eqs. (13) and (14), highest power first, density in g/cm^3.
K_C_CUBIC = (54.1103, -297.7516, 533.0698, -312.9684)
K_PHI_CUBIC = (6.7547, -20.5060, 16.4391, -1.0548)


def power(x, exponent):
    """x^exponent for x > 0. The force law is on the integrator's critical path (each stage
    waits for the last), so the half-integer exponents of n = 0, 1/2, 1, 3/2 are formed from a
    square root and a product, about 2.5 times quicker than exp and log."""
    twice = 2.0 * exponent
    if twice == 1.0:
        return np.sqrt(x)
    if twice == 2.0:
        return x
    if twice == 3.0:
        return x * np.sqrt(x)
    if twice == 4.0:
        return x * x
    return np.exp(exponent * np.log(x))


def multipass_factor(previous_passes, slip, k_1, k_2, k_3):
    r"""``X_n / X_o`` after ``n_p`` previous passes at slip ``i_p``, Eqs. (9-10):
    :math:`1 + (1 - e^{-i_p/k_1}) k_2 + k_3 n_p`, the slip term only once there was a pass."""
    slip_term = (1.0 - np.exp(-slip / k_1)) * k_2
    return 1.0 + (previous_passes > 0) * slip_term + k_3 * previous_passes


def density_law_units(n):
    r"""Eq. (31): kgf/cm^(n+1), kgf/cm^(n+2) in N/m^(n+1), N/m^(n+2):
    :math:`(g_0 10^{2(1+n)}, g_0 10^{2(2+n)})`."""
    return (STANDARD_GRAVITY * 10.0 ** (2.0 * (1.0 + n)),
            STANDARD_GRAVITY * 10.0 ** (2.0 * (2.0 + n)))


def density_law_moduli(density, n):
    """Bekker's k_c, k_phi [SI] of sand of mass density [kg/m^3]: Eqs. (13-14) in g/cm^3 and
    kgf/cm^..., converted by Eq. (31)."""
    rho = density / 1000.0
    c, f = K_C_CUBIC, K_PHI_CUBIC
    u_c, u_phi = density_law_units(n)
    return ((((c[0] * rho + c[1]) * rho + c[2]) * rho + c[3]) * u_c,
            (((f[0] * rho + f[1]) * rho + f[2]) * rho + f[3]) * u_phi)


def pressure_coefficient(radius, width, k_c, k_phi, m):
    """``K`` [N/m^(n+2)] such that the pressure under the wheel's lowest point is ``K s^n``:
    Bekker's form of Eq. (20) with Meirion-Griffith's diameter factor (2r)^m (Eq. 6)."""
    return (k_c / width + k_phi) * (2.0 * radius) ** m


def geometry_factor(radius, width, n, m, f):
    r"""Geometrical constant of Eq. (22): :math:`G = f \sqrt{r} (2r)^m / b^{n-1}`."""
    return f * np.sqrt(radius) * (2.0 * radius) ** m / width ** (n - 1.0)


def sinkage_modulus(radius, width, n, k_c_prime_c, k_phi_prime_gamma, m):
    r"""``k_z`` [N/m^(n+1/2)] of Eq. (23): :math:`G (c k'_c + \gamma b k'_\phi)` with the
    products ``c k'_c`` [Pa], ``gamma k'_phi`` [N/m^3]."""
    geometry = geometry_factor(radius, width, n, m, TRIANGLE_FACTOR)
    return geometry * (k_c_prime_c + width * k_phi_prime_gamma)


def contact_moduli(radius, width, n, k_c, k_phi, m):
    """``(K, k_z)`` of a wheel on a soil of Bekker moduli k_c, k_phi: Eq. (20) and Eqs. (22-23)
    with Eq. (5)'s Reece products ``c k'_c = b^(n-1) k_c``, ``gamma k'_phi = b^(n-1) k_phi``."""
    scale = width ** (n - 1.0)
    return (pressure_coefficient(radius, width, k_c, k_phi, m),
            sinkage_modulus(radius, width, n, scale * k_c, scale * k_phi, m))


def bearing_modulus(k_c, k_phi, width, gravity, gravity_scaling):
    """``k_c/b + k_phi`` of Eq. (2) [N/m^(n+2)] as the soil meets the wheel: k_phi times
    gravity / g_0 under Reece's gravity scaling (as in :func:`fall_soil`). At zero or below the
    soil bears nothing. Scalars or arrays."""
    return k_c / width + k_phi * np.where(gravity_scaling, gravity / STANDARD_GRAVITY, 1.0)


def fall_soil(fall, changing, density_law, gravity_scaling, slip, k_1, k_2, k_3, density,
              cohesion, k_c, k_phi, n, radius, width, gravity, m):
    """The soil of fall number `fall` on one spot (1: untouched): ``(density, unit weight,
    cohesion, k_c, k_phi, K, k_z)``, SI.

    With a soil change (`changing`), density and cohesion are scaled by Eqs. (9-12); the moduli
    too (Reece's k'_c, k'_phi held in Eq. 4), or with `density_law` taken from Eqs. (13-14, 31)
    at the new density. `gravity_scaling`: k_phi times gravity / g_0 (Reece's frictional term
    under the planet's gravity). Then Eqs. (20, 22-23) for the wheel.
    """
    factor = multipass_factor(fall - 1.0, slip, k_1, k_2, k_3) if changing else 1.0
    density, cohesion = density * factor, cohesion * factor
    if density_law:
        k_c, k_phi = density_law_moduli(density, n)
    else:
        k_c, k_phi = k_c * factor, k_phi * factor
    if gravity_scaling:
        k_phi *= gravity / STANDARD_GRAVITY
    modulus, k_z = contact_moduli(radius, width, n, k_c, k_phi, m)
    return density, density * gravity, cohesion, k_c, k_phi, modulus, k_z


def contact_half_angle(sinkage, radius):
    r"""Contact half-angle :math:`\theta_1 = \arccos(1 - s/r)` [rad] (Eq. 18's geometry), as
    :math:`2 \arcsin\sqrt{s/(2r)}` (:math:`1 - \cos\theta_1 = 2 \sin^2(\theta_1/2)`): the
    arccos of a number near 1 keeps only ~1e-16 r/s of theta_1, the arcsin all of it. 0 at
    s <= 0 (no contact; a sinkage of -1e-22 m is a zero's rounding)."""
    return 2.0 * np.arcsin(np.sqrt(np.maximum(0.5 * sinkage / radius, 0.0)))


def triangular_force(sinkage, k_z, n):
    """The paper's wheel force, Eq. (24): ``F = k_z s^(n+1/2)`` [N], s > 0."""
    return k_z * power(sinkage, n + 0.5)


def triangular_slope(force, sinkage, n):
    """dF/ds of Eq. (24) [N/m] at sinkage s > 0 [m] where the force is `force` [N]:
    ``(n + 1/2) F / s``."""
    return (n + 0.5) * force / sinkage


def triangle_work(force_max, sinkage_max, sinkage_touch):
    """Eq. (32): a fall's work of the normal force taken as the triangle of a force rising
    linearly from the touch to F_max at the deepest point, ``F_max (z_max - z_touch) / 2`` [J]
    (the exact work, the integral of F ds, is reported beside it)."""
    return 0.5 * force_max * (sinkage_max - sinkage_touch)


def triangular_exact_force(sinkage, theta_1, width, pressure_coefficient, n):
    r"""Eq. (17) without the small-angle step: :math:`F = 2 b S_m s / \theta_1` [N] with
    :math:`S_m = K s^n` (``r b S_m 2 (1 - \cos\theta_1)/\theta_1``, ``1 - \cos\theta_1 = s/r``);
    theta_1 > 0."""
    return 2.0 * width * pressure_coefficient * power(sinkage, n + 1.0) / theta_1


def triangular_exact_slope(force, sinkage, theta_1, radius, n):
    r"""dF/ds of :func:`triangular_exact_force` [N/m] at sinkage s > 0 [m] where the force is
    `force` [N]: :math:`F ((n+1)/s - \theta_1'/\theta_1)` with
    :math:`\theta_1' = d\theta_1/ds = 1/(r \sin\theta_1)`."""
    return force * ((n + 1.0) / sinkage - 1.0 / (theta_1 * radius * np.sin(theta_1)))


def arc_force(theta_1, radius, width, pressure_coefficient, n, nodes, weights):
    r"""Bekker's pressure over the symmetric contact arc [N], theta_1 > 0:

    .. math:: F = 2 b r \int_0^{\theta_1} K [r(\cos\theta - \cos\theta_1)]^n \cos\theta\,d\theta

    With :math:`\theta = \theta_1 (1+x)/2` the integrand is :math:`(1-x)^n` times an analytic
    function, integrated by Gauss-Jacobi quadrature (`nodes`, `weights` for the weight
    :math:`(1-x)^n`): :math:`\cos\theta - \cos\theta_1 = 2 \sin(\theta_1 (1+u)/2)
    \sin(\theta_1 (1-u)/2)`, and the second sine is :math:`(1-x)(\theta_1/4)` times a sinc.
    """
    total = 0.0 * theta_1
    for i in range(nodes.size):
        x = nodes[i]
        u = 0.5 * (1.0 + x)
        half_gap = theta_1 * (1.0 - x) / 4.0
        smooth = 2.0 * np.sin(theta_1 * (1.0 + u) / 2.0) * (theta_1 / 4.0) * (
            np.sin(half_gap) / half_gap)
        total += weights[i] * power(radius * smooth, n) * np.cos(theta_1 * u)
    return width * radius * pressure_coefficient * theta_1 * total


def arc_slope(theta_1, radius, width, pressure_coefficient, n, nodes, weights):
    r"""dF/ds of :func:`arc_force` [N/m], theta_1 > 0: its derivative in theta_1 times
    :math:`d\theta_1/ds = 1/(r \sin\theta_1)`. With :math:`F = b r K \theta_1 \sum w_i g_i`,
    :math:`g_i = (r\,\mathrm{smooth}_i)^n \cos(\theta_1 u_i)` and
    :math:`\mathrm{smooth}_i = \sin(a_i\theta_1) \sin(c_i\theta_1) / (2 c_i)`
    (:math:`a_i = (1 + u_i)/2`, :math:`c_i = (1 - x_i)/4`),

    .. math:: \frac{d(\theta_1 g_i)}{d\theta_1} = (r\,\mathrm{smooth}_i)^n \left[\cos(\theta_1
              u_i) (1 + n (a_i\theta_1 \cot a_i\theta_1 + c_i\theta_1 \cot c_i\theta_1))
              - \theta_1 u_i \sin(\theta_1 u_i)\right]

    at the same nodes: the derivative is the same weight :math:`(1-x)^n` times an analytic
    function, which the same Gauss-Jacobi rule integrates as exactly."""
    total = 0.0 * theta_1
    for i in range(nodes.size):
        x = nodes[i]
        u = 0.5 * (1.0 + x)
        angle, half_gap = theta_1 * (1.0 + u) / 2.0, theta_1 * (1.0 - x) / 4.0
        smooth = 2.0 * np.sin(angle) * (theta_1 / 4.0) * (np.sin(half_gap) / half_gap)
        log_slope = angle / np.tan(angle) + half_gap / np.tan(half_gap)
        total += weights[i] * power(radius * smooth, n) * (
            np.cos(theta_1 * u) * (1.0 + n * log_slope) - theta_1 * u * np.sin(theta_1 * u))
    return width * pressure_coefficient * total / np.sin(theta_1)


def line_force(depth_a, force_a, slope, sinkage):
    """Wong's unloading and reloading line on the wheel (Eq. 7 carried to the wheel,
    docs/model.md): ``F = max(0, F_A - slope (z_A - z))`` [N] at sinkage z <= z_A."""
    return np.maximum(0.0, line_extended(depth_a, force_a, slope, sinkage))


def line_extended(depth_a, force_a, slope, sinkage):
    """Wong's line (Eq. 7 carried to the wheel) on past its release, ``F_A - slope (z_A - z)``
    [N], z and z_A [m], slope [N/m]: what the engines integrate on the line. Their stage on it
    ends at the release, so the values below zero never reach a result; a step across the
    release then integrates a smooth line rather than :func:`line_force`'s kink, where DOP853
    loses its order."""
    return force_a - slope * (depth_a - sinkage)


def unloading_slope(force_a, pressure_a, depth_a, k_0, k_ua, tangent):
    """Slope [N/m] of Wong's unloading line on the wheel from ``z_A`` (Eq. 8), and whether it
    was raised: ``F_A (k_0 + k_uA z_A) / p_A``, raised to the larger of the secant ``F_A/z_A``
    and the virgin curve's `tangent` at z_A where below both (docs/model.md)."""
    slope = force_a * (k_0 + k_ua * depth_a) / pressure_a
    floor = max(force_a / depth_a, tangent)
    return max(slope, floor), slope < floor


def _compile(functions):
    """numba versions of `functions`, in a namespace of their own where the names of the others
    are their compiled versions too."""
    namespace = dict(globals())
    for function in functions:
        clone = types.FunctionType(function.__code__, namespace, function.__name__,
                                   function.__defaults__)
        clone.__qualname__, clone.__module__ = function.__qualname__, function.__module__
        clone.__doc__ = function.__doc__
        namespace[function.__name__] = njit(**KERNEL)(clone)
    return types.SimpleNamespace(**{f.__name__: namespace[f.__name__] for f in functions})


#: The equations compiled for scalars, for the fast engine.
compiled = _compile([power, multipass_factor, density_law_units, density_law_moduli,
                     pressure_coefficient, geometry_factor, sinkage_modulus, contact_moduli,
                     fall_soil, contact_half_angle, triangular_force, triangular_slope,
                     triangular_exact_force, triangular_exact_slope, arc_force, arc_slope,
                     line_extended, line_force, unloading_slope])
