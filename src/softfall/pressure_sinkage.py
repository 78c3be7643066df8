"""Pressure-sinkage models of a plate pressed into soft soil (the paper's Eqs. 1-8).

Pure functions of arrays or scalars, SI units throughout: sinkage ``z`` [m], plate width (smaller
dimension) ``b`` [m], pressure [Pa]. Bekker moduli ``k_c`` [N/m^(n+1)], ``k_phi`` [N/m^(n+2)];
cohesion ``c`` [Pa]; unit weight ``gamma`` [N/m^3] (weight, not mass, density: docs/model.md).

Reference: the paper, *Analysis of the effect of soft soil's parameters change on planetary
vehicles' dynamic response* (docs/model.md); Bekker, *Off-the-road locomotion* (1960); Reece,
Proc. Inst. Mech. Eng. 179 (1964); Upadhyaya et al., Trans. ASAE 36 (1993); Meirion-Griffith &
Spenko, J. Terramechanics 48 (2011); Wong, *Theory of Ground Vehicles* (2008).
"""

import numpy as np


def bernstein_pressure(z, k, n):
    r"""Bernstein's pressure, Eq. (1): :math:`p = k z^n`.

    Parameters
    ----------
    z : sinkage [m], >= 0
    k : deformation modulus [N/m^(n+2)]
    n : sinkage exponent [-]
    """
    return k * np.power(z, n)


def bekker_pressure(z, k_c, k_phi, n, b):
    r"""Bekker's pressure, Eq. (2): :math:`p = (k_c / b + k_\phi) z^n`.

    Parameters
    ----------
    z : sinkage [m]
    k_c : cohesive modulus [N/m^(n+1)]
    k_phi : frictional modulus [N/m^(n+2)]
    n : sinkage exponent [-]
    b : smaller plate dimension [m]
    """
    return (k_c / b + k_phi) * np.power(z, n)


def upadhyaya_pressure(z, k_1, k_2, n, b):
    r"""Upadhyaya's pressure, Eq. (3): :math:`p = (k_1 + b k_2) (z/b)^n`.

    ``k_1`` [Pa], ``k_2`` [Pa/m], ``b`` [m].
    """
    return (k_1 + b * k_2) * np.power(z / b, n)


def reece_pressure(z, c, gamma, k_c_prime, k_phi_prime, n, b):
    r"""Reece's pressure, Eq. (4): :math:`p = (c k'_c + \gamma b k'_\phi) (z/b)^n`.

    ``c`` cohesion [Pa], ``gamma`` unit weight [N/m^3], ``k_c_prime`` and ``k_phi_prime``
    dimensionless, ``b`` [m].
    """
    return (c * k_c_prime + gamma * b * k_phi_prime) * np.power(z / b, n)


def meirion_griffith_pressure(z, k, n, d, m):
    r"""Meirion-Griffith & Spenko's pressure for small wheels, Eq. (6): :math:`p = k z^n d^m`.

    ``d`` wheel diameter [m]; ``m`` diameter exponent [-] (0.39 for dry sand, [8]).
    """
    return k * np.power(z, n) * np.power(d, m)


def wong_unloading_modulus(z_a, k_0, k_ua):
    r"""Wong's unloading-reloading stiffness, Eq. (8): :math:`k_A = k_0 + k_{uA} z_A`.

    ``z_a`` sinkage where unloading began [m]; ``k_0`` [N/m^3]; ``k_ua`` [N/m^4] (the paper
    prints kN/m^2, which cannot give a pressure per length when multiplied by ``z_A``).
    Returns ``k_A`` [Pa/m].
    """
    return k_0 + k_ua * z_a


def wong_residual_sinkage(z_a, k_c, k_phi, n, b, k_0, k_ua):
    """Residual sinkage ``z_r`` [m] where Eq. (7)'s unloading line reaches zero pressure.

    ``z_r = z_A - p_A / k_A`` with ``p_A`` the Bekker pressure at ``z_A``; not below 0.
    """
    p_a = bekker_pressure(z_a, k_c, k_phi, n, b)
    return np.maximum(z_a - p_a / wong_unloading_modulus(z_a, k_0, k_ua), 0.0)


def wong_repetitive_pressure(z, z_a, k_c, k_phi, n, b, k_0, k_ua):
    r"""Pressure under repetitive loading, Eqs. (7-8) with the virgin curve beyond ``z_A``.

    .. math:: p = (k_c/b + k_\phi) z_A^n - k_A (z_A - z), \quad k_A = k_0 + k_{uA} z_A

    for ``z_r <= z <= z_A`` (elastic unloading and reloading), zero above ``z_r`` and Bekker's
    Eq. (2) beyond the largest sinkage so far ``z_A``. ``z`` and ``z_A`` from the untouched
    surface [m].
    """
    z = np.asarray(z, dtype=float)
    p_a = bekker_pressure(z_a, k_c, k_phi, n, b)
    k_a = wong_unloading_modulus(z_a, k_0, k_ua)
    elastic = np.maximum(p_a - k_a * (z_a - z), 0.0)
    virgin = bekker_pressure(np.maximum(z, 0.0), k_c, k_phi, n, b)
    return np.where(z > z_a, virgin, elastic)


# --- Eq. (5): conversions between the Bekker, Reece and Upadhyaya forms -----------------------


def reece_from_bekker(k_c, k_phi, n, b, c, gamma):
    r"""Reece's dimensionless moduli from Bekker's, Eq. (5).

    :math:`k'_c = b^{n-1} k_c / c`, :math:`k'_\phi = b^{n-1} k_\phi / \gamma`.
    Returns ``(k_c_prime, k_phi_prime)``. Cohesion ``c`` [Pa] and unit weight ``gamma``
    [N/m^3] must be > 0; ``b`` is the plate width the Bekker moduli are used at [m].

    This is also Eq. (30), which gives the constants of fall ``n`` from the moduli of the density
    law: then ``c_n k'_cn = b^(n-1) k_cn``, so cohesion cancels from ``k_z`` (Eq. 23) and only the
    density changes the soil's stiffness.
    """
    scale = np.power(b, n - 1.0)
    return scale * k_c / c, scale * k_phi / gamma


def bekker_from_reece(k_c_prime, k_phi_prime, n, b, c, gamma):
    """Bekker's moduli from Reece's, the inverse of Eq. (5). Returns ``(k_c, k_phi)``."""
    scale = np.power(b, 1.0 - n)
    return scale * c * k_c_prime, scale * gamma * k_phi_prime


def upadhyaya_from_bekker(k_c, k_phi, n, b):
    r"""Upadhyaya's constants from Bekker's, Eq. (5): ``k_1 = c k'_c``, ``k_2 = gamma k'_phi``.

    That is ``k_1 = b^(n-1) k_c`` [Pa] and ``k_2 = b^(n-1) k_phi`` [Pa/m]. Returns ``(k_1, k_2)``.
    """
    scale = np.power(b, n - 1.0)
    return scale * k_c, scale * k_phi


def bekker_from_upadhyaya(k_1, k_2, n, b):
    """Bekker's moduli from Upadhyaya's constants, inverse of Eq. (5). Returns ``(k_c, k_phi)``."""
    scale = np.power(b, 1.0 - n)
    return scale * k_1, scale * k_2
