"""Legendre spectra of a contour's shape and of a field on it, and the dominant mode.

A shape near the sphere is r(θ) = R (1 + Σ_l δ_l P_l(cos θ)) about the origin, with θ the
polar angle of a node seen from the origin; a field on it is φ(θ) = Σ_l ζ_l P_l(cos θ).
The coefficients come from the projection

    c_l = (2l + 1)/2 ∫_0^π f(θ) P_l(cos θ) sin θ dθ,

evaluated on the contour through the exact identity sin θ dθ dφ = (n·r̂/r²) dA for a
star-shaped surface, with the fourth-order surface quadrature of
:meth:`vesicle.model.geometry.Geometry.integrate` (the l = 0 and l = 1 terms are the size and a
translation).
"""

from __future__ import annotations

import numpy as np
from scipy.special import eval_legendre

from vesicle.model.geometry import Geometry


def polar_angles(rho: np.ndarray, z: np.ndarray, zc: float = 0.0):
    """Distance from (0, zc) and polar angle θ ∈ [0, π] of every node."""
    r = np.hypot(rho, z - zc)
    theta = np.arctan2(rho, z - zc)
    return r, theta


def legendre_coefficients(geo: Geometry, f: np.ndarray, l_max: int, zc: float = 0.0):
    """c_l, l = 0..l_max, of an even field f on the contour of ``geo``, about (0, zc)."""
    r, theta = polar_angles(geo.rho, geo.z, zc)
    n_r, n_z = geo.normal
    cos_nr = (n_r * geo.rho + n_z * (geo.z - zc)) / r
    weight = cos_nr / r**2
    ls = np.arange(l_max + 1)
    p = eval_legendre(ls[:, None], np.cos(theta)[None, :])
    ints = np.array([geo.integrate(pl * f * weight) for pl in p]) / (2.0 * np.pi)
    return (2 * ls + 1) / 2.0 * ints


def shape_spectrum(rho: np.ndarray, z: np.ndarray, l_max: int, zc: float = 0.0) -> np.ndarray:
    """δ_l of r(θ)/R − 1, R the l = 0 coefficient of r."""
    geo = Geometry(rho, z)
    r, _ = polar_angles(geo.rho, geo.z, zc)
    c = legendre_coefficients(geo, r, l_max, zc)
    out = c / c[0]
    out[0] = 0.0
    return out


def field_spectrum(
    rho: np.ndarray, z: np.ndarray, f: np.ndarray, l_max: int, zc: float = 0.0
) -> np.ndarray:
    """ζ_l of a field f on the contour, against the nodes' polar angles."""
    return legendre_coefficients(Geometry(rho, z), f, l_max, zc)


def dominant_mode(coefficients: np.ndarray, l_min: int = 2) -> int:
    """The l ≥ l_min with the largest power |c_l|²/(2l + 1) (the mean square of that mode)."""
    c = np.asarray(coefficients)
    ls = np.arange(len(c))
    power = c**2 * 2.0 / (2 * ls + 1)
    power[:l_min] = -1.0
    return int(np.argmax(power))
