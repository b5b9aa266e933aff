"""The dimensionless units used everywhere in the package (Sec. 3 and Eq. 23 of the paper).

Lengths are measured in R0, the radius of the sphere with the vesicle's area (A = 4π);
energies in 8πκ (a sphere has E = 1); time in η R0⁴/κ.  Derived quantities:

=================  =========================  ==============================
quantity           dimensionless form          unit string used in datasets
=================  =========================  ==============================
length, radius     ρ/R0, z/R0, ℓ/R0, r/R0     ``R0``
area               A/R0² (sphere: 4π)         ``R0^2``
volume             V/R0³                       ``R0^3``
reduced volume     v = V/(4π R0³/3)           ``1``
energy             E/(8πκ)                     ``8 pi kappa``
curvature          C R0                        ``1/R0``
tension            σ R0²/κ                     ``kappa/R0^2``
pressure           p = P R0³/κ                 ``kappa/R0^3``
force              f = F R0/(4πκ)              ``4 pi kappa/R0``
time               t κ/(η R0⁴)                 ``eta R0^4/kappa``
growth rate        μ η R0⁴/κ                   ``kappa/(eta R0^4)``
normal velocity    v_n η R0³/κ                 ``R0 kappa/(eta R0^4)``
impurity field     φ = Φ R0²  (Eq. 23)         ``1/R0^2``
=================  =========================  ==============================

Inside the code κ = η = R0 = 1, so a force F in code units (κ/R0) is f = F/(4π).
"""

from __future__ import annotations

import math

#: unit strings, one per kind of quantity, used as the ``units`` attribute of every variable
UNITS = {
    "length": "R0",
    "area": "R0^2",
    "volume": "R0^3",
    "reduced_volume": "1",
    "energy": "8 pi kappa",
    "curvature": "1/R0",
    "tension": "kappa/R0^2",
    "pressure": "kappa/R0^3",
    "force": "4 pi kappa/R0",
    "time": "eta R0^4/kappa",
    "rate": "kappa/(eta R0^4)",
    "velocity": "R0 kappa/(eta R0^4)",
    "concentration": "1/R0^2",
    "dimensionless": "1",
    "seconds": "s",
}

#: area of the reference sphere, A = 4π R0²
AREA_SPHERE = 4.0 * math.pi
#: volume of the reference sphere, 4π R0³/3
VOLUME_SPHERE = 4.0 * math.pi / 3.0
#: energy unit 8πκ expressed in code units (κ = 1)
ENERGY_UNIT = 8.0 * math.pi
#: force unit 4πκ/R0 expressed in code units
FORCE_UNIT = 4.0 * math.pi


def reduced_volume(area: float, volume: float) -> float:
    """v = V / (4π R_A³/3) with R_A = sqrt(A/4π): 1 for a sphere of any size."""
    ra = math.sqrt(area / AREA_SPHERE)
    return volume / (VOLUME_SPHERE * ra**3)


def force_to_dimensionless(force_code: float) -> float:
    """f = F R0/(4πκ) from a force F in code units κ/R0."""
    return force_code / FORCE_UNIT
