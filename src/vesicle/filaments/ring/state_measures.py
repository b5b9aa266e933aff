r"""Measures of one ring state (Sec. 4): its shape label, the pole curvature, and the
curvature estimates of the ring force, Eq. (ring2) as printed and the kink of Eq. (ring1)
(docs/ring.md, "What is computed", "Three forces").

A shape is ``prolate`` if the principal curvature at its poles exceeds that of the unit
sphere of the same area, :math:`C_{\rm pole} = (H_0 + H_N)/4 > 1`, ``oblate`` otherwise.
:func:`ring2_force` gives :math:`f_{\rm ring2}` (Eq. (ring2), an estimate of f/2 = dE/dr)
and :math:`f_{\rm kink} = -2\pi r\,[\partial_s H]^{0^+}_{0^-}` (the total force f), in units
of 4πκ/R0; :func:`analyse` collects them with the multiplier f = F/(4π) and the linear
stability (:func:`vesicle.solvers.sectors.linear_stability`).
"""

from __future__ import annotations

import math

import numpy as np

from vesicle.errors import ParameterError, check_choice
from vesicle.model.geometry import Geometry
from vesicle.model.units import FORCE_UNIT
from vesicle.solvers.integrators import Result
from vesicle.solvers.sectors import linear_stability

__all__ = [
    "BRANCHES",
    "RING2_OFFSET",
    "analyse",
    "branch_code",
    "pole_curvature",
    "ring2_force",
    "shape_class",
]

#: shape branches and their integer codes in datasets
BRANCHES = ("prolate", "oblate")

#: nodes between the ring and the point z1 of Eq. (ring2)
RING2_OFFSET = 3


def pole_curvature(geo: Geometry) -> float:
    """Mean principal curvature at the two poles, (H_0 + H_N)/4 (1 for the unit sphere)."""
    return 0.25 * float(geo.h[0] + geo.h[-1])


def shape_class(geo: Geometry) -> str:
    """``"prolate"`` if the poles are more curved than the unit sphere's (C_pole > 1),
    ``"oblate"`` otherwise (flattened or dimpled poles)."""
    return "prolate" if pole_curvature(geo) > 1.0 else "oblate"


def branch_code(name: str) -> int:
    """Integer code of a branch label (0 prolate, 1 oblate)."""
    return BRANCHES.index(check_choice("branch", name, BRANCHES))


def ring2_force(geo: Geometry, r: float, k: int = RING2_OFFSET) -> tuple[float, float, float]:
    r"""Ring forces from the curvature next to the ring (module docstring; docs/ring.md,
    "Three forces").

    Parameters
    ----------
    geo : geometry of a ring state (the ring at node N/2), N ≥ 24.
    r : ring radius.
    k : nodes between the ring and the point :math:`z_1` of Eq. (ring2), 1..3.

    Returns
    -------
    f_ring2 : Eq. (ring2) as printed, :math:`2\pi r (H_0 - H(z_1))/z_1` in units of
        4πκ/R0, averaged over the two sides; it estimates f/2 = dE/dr.
    f_kink : :math:`-2\pi r\,[\partial_s H]^{0^+}_{0^-}` in units of 4πκ/R0, the
        estimate of the total ring force f.
    z1 : the mean of :math:`|z_{N/2\pm k} - z_{N/2}|` used.

    Neither estimate has a c0 term, at any c0 (docs/ring.md, "Where c0 enters the
    force estimates"): H at the ring is extrapolated from the nodes 3..8 of each side by
    a quartic in s, whose slopes give the kink.
    """
    n = geo.n
    m = n // 2
    if n < 24:
        raise ParameterError("N", n, "the curvature estimates of the ring force need N >= 24")
    k = int(k)
    if not 1 <= k <= 3:
        raise ParameterError("k", k, "must be 1, 2 or 3 (nodes from the ring)")
    h, z = geo.h, geo.z
    s = geo.arclength - geo.arclength[m]
    ring2 = []
    slopes = []
    z1s = []
    for sgn in (+1, -1):
        idx = m + sgn * np.arange(3, 9)
        c = np.polyfit(np.abs(s[idx]), h[idx], 4)
        h0, slope = float(c[-1]), float(c[-2])  # H and dH/d|s| at the ring, this side
        z1 = float(abs(z[m + sgn * k] - z[m]))
        ring2.append(2.0 * math.pi * r * (h0 - h[m + sgn * k]) / z1 / FORCE_UNIT)
        slopes.append(slope)
        z1s.append(z1)
    # [H_s] across the ring = slope above + slope below (|s| grows downward there)
    f_kink = -2.0 * math.pi * r * (slopes[0] + slopes[1]) / FORCE_UNIT
    return 0.5 * (ring2[0] + ring2[1]), f_kink, 0.5 * (z1s[0] + z1s[1])


def analyse(result: Result, k: int = RING2_OFFSET, stability: bool = True) -> dict:
    """Ring quantities of a state: the three force measures but dE/dr, the branch label
    and, for a converged state, the linear stability.

    Returns
    -------
    dict with ``force`` (multiplier f), ``force_ring2`` (Eq. (ring2) as printed, ≈ f/2),
    ``force_kink`` (jump of ∂_sH across the ring, ≈ f), ``z1``, ``branch``, ``equator_radius``,
    ``pole_curvature``, ``c2_equator`` and, if ``stability``, ``stable``,
    ``stable_symmetric``, ``growth_rate``, ``growth_rate_symmetric`` (NaN/−1 for a state
    that did not converge).
    """
    geo = result.geometry
    n = geo.n
    r = result.problem.ring if result.problem.ring is not None else geo.rho[n // 2]
    if n >= 24:
        f2, f_kink, z1 = ring2_force(geo, float(r), k)
    else:  # too few nodes beside the ring for the curvature estimates
        f2 = f_kink = z1 = math.nan
    out = {
        "ring": float(r),
        "ring_model": result.problem.ring_model,
        "force": result.multipliers.get("ring_force", 0.0) / (4.0 * math.pi),
        "force_ring2": float(f2),
        "force_kink": float(f_kink),
        "z1": float(z1),
        "ring2_offset": int(k),
        "branch": shape_class(geo),
        "equator_radius": geo.equator_radius,
        "pole_curvature": pole_curvature(geo),
        "c2_equator": float(geo.c2[n // 2]),
    }
    if stability:
        if result.status == "converged":
            st = linear_stability(result)
            out.update(
                stable=st.stable,
                stable_symmetric=st.stable_symmetric,
                growth_rate=st.growth_rate,
                growth_rate_symmetric=st.growth_rate_symmetric,
            )
        else:
            out.update(stable=-1, stable_symmetric=-1, growth_rate=math.nan)
            out["growth_rate_symmetric"] = math.nan
    return out
