"""How the soil changes with repeated falls on one spot (the paper's Eqs. 9-14, 30-31).

Pure functions, SI units, except the density law (13-14), which is stated in the units it was
fitted in (mass density in g/cm^3, moduli in kgf/cm^(n+1), kgf/cm^(n+2)) and converted by Eq. (31).

References: Senatore & Sandu, J. Terramechanics 48 (2011) (Eqs. 9-10, Table 2); the paper's own
cubic fits (13-14) of Bekker moduli against sand density.
"""

import warnings
from dataclasses import dataclass

import numpy as np

from . import equations as eq
from .equations import DENSITY_LAW_RANGE, STANDARD_GRAVITY  # noqa: F401 (part of this API)
from .errors import ExtrapolationWarning
from .wheel_force import Contact


def multipass_factor(previous_passes, slip=0.0, k_1=0.1178, k_2=0.1672, k_3=0.0348):
    r"""Relative value ``X_n / X_o`` of unit weight or cohesion after passes, Eqs. (9-10).

    .. math:: X_n = X_o \left[1 + \left(1 - e^{-i_p/k_1}\right) k_2 + k_3 n_p\right]

    ``previous_passes`` is ``n_p`` (falls before this one on the spot), ``slip`` is ``i_p``, the
    slip at the previous pass [-]. The untouched soil (``n_p = 0``) is ``X_o`` whatever the slip
    (docs/model.md): the slip term acts only once there was a previous pass. With ``slip = 0`` this
    is Eqs. (11-12), ``1 + k_3 n_p`` (Table 3). Defaults are Table 2's ``k_1, k_2, k_3``.
    """
    return eq.multipass_factor(np.asarray(previous_passes, dtype=float), slip, k_1, k_2,
                                       k_3)


def density_law_units(n):
    r"""Unit factors of Eq. (31): kgf/cm^(n+1) and kgf/cm^(n+2) to N/m^(n+1) and N/m^(n+2).

    :math:`u_c = g_0 \, 10^{2(1+n)}`, :math:`u_\phi = g_0 \, 10^{2(2+n)}`, with ``g_0`` the
    standard gravity. Returns ``(u_c, u_phi)``.
    """
    return eq.density_law_units(n)


def density_law_moduli(density, n, *, warn=True):
    r"""Bekker moduli of sand from its mass density, Eqs. (13-14) converted by Eq. (31).

    .. math::
        k_c &= 54.1103\rho^3 - 297.7516\rho^2 + 533.0698\rho - 312.9684 \quad (13) \\
        k_\phi &= 6.7547\rho^3 - 20.5060\rho^2 + 16.4391\rho - 1.0548 \quad (14)

    with :math:`\rho` in g/cm^3 and the results in kgf/cm^(n+1), kgf/cm^(n+2), multiplied by
    ``u_c``, ``u_phi`` of Eq. (31). ``density`` [kg/m^3]; returns ``(k_c, k_phi)`` in
    N/m^(n+1) and N/m^(n+2). ``k_c`` comes out negative near 1.6 g/cm^3, as is usual for dry
    granular soils. Outside :data:`DENSITY_LAW_RANGE` the fits are extrapolations: warns.
    """
    density = np.asarray(density, dtype=float)
    low, high = DENSITY_LAW_RANGE
    if warn and np.any((density < low) | (density > high)):
        warnings.warn(
            f"density {density} kg/m^3 is outside {low:g}-{high:g} kg/m^3, the range taken for "
            "the density law (Eqs. 13-14): its moduli are an extrapolation",
            ExtrapolationWarning,
            stacklevel=2,
        )
    return eq.density_law_moduli(density, n)


#: Ways for the soil of a fall to get its stiffness (docs/model.md): name -> meaning.
STIFFNESS_UPDATES = {
    "none": "constant soil: every fall meets the parameters of the untouched soil",
    "density-law": "density and cohesion by Eqs. (9-12), k_c and k_phi by Eqs. (13-14, 31), "
    "then Reece's constants by Eq. (30) (the paper, Section 4)",
    "reece": "density and cohesion by Eqs. (9-12) entering Eq. (4) with the untouched soil's "
    "k'_c, k'_phi of Eq. (5) held fixed, so k_z grows as Table 3",
}


@dataclass(frozen=True)
class FallSoil:
    """The soil that one fall meets, in SI units, and the wheel contact it gives.

    ``fall`` counts from 1; ``density`` [kg/m^3] (NaN where unknown); ``unit_weight``
    [N/m^3] is ``density * g``; ``cohesion`` [Pa]; ``k_c`` [N/m^(n+1)], ``k_phi``
    [N/m^(n+2)] are the Bekker moduli in force, for the wheel width; ``contact`` feeds the laws.
    """

    fall: int
    density: float
    unit_weight: float
    cohesion: float
    k_c: float
    k_phi: float
    contact: Contact


def soil_of_fall(
    soil,
    fall: int,
    radius: float,
    width: float,
    gravity: float,
    stiffness_update: str = "none",
    slip: float = 0.0,
    reece_gravity_scaling: bool = False,
) -> FallSoil:
    """The soil met by fall number `fall` (1 = untouched) on one spot.

    The soil has had ``n_p = fall - 1`` previous falls. Under ``stiffness_update``
    (see :data:`STIFFNESS_UPDATES`): ``none`` keeps the untouched soil; ``reece`` and
    ``density-law`` scale density and cohesion by Eqs. (9-12) (:func:`multipass_factor`), then
    ``reece`` keeps ``k'_c``, ``k'_phi`` of Eq. (5) fixed in Eq. (4), which multiplies ``k_c``
    by ``c_n/c_o`` and ``k_phi`` by ``gamma_n/gamma_o``, while ``density-law`` takes the moduli
    from Eqs. (13-14) at the new density, through Eqs. (30-31).

    ``reece_gravity_scaling`` makes Reece's frictional term ``gamma b k'_phi`` proportional to
    the unit weight under `gravity` rather than under standard gravity, where the moduli are
    taken to have been measured: ``k_phi`` is multiplied by ``gravity / 9.80665``.
    """
    density, unit_weight, cohesion, k_c, k_phi, modulus, k_z = eq.fall_soil(
        float(fall), stiffness_update != "none", stiffness_update == "density-law",
        reece_gravity_scaling, slip, soil.multipass_k1, soil.multipass_k2, soil.multipass_k3,
        soil.density if soil.density is not None else float("nan"), soil.cohesion, soil.k_c,
        soil.k_phi, soil.n, radius, width, gravity, soil.diameter_exponent)
    return FallSoil(fall=fall, density=float(density), unit_weight=float(unit_weight),
                    cohesion=float(cohesion), k_c=float(k_c), k_phi=float(k_phi),
                    contact=Contact(radius, width, soil.n, float(modulus), float(k_z)))
