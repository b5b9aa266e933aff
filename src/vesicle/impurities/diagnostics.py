r"""The diagnostics of an impurity run: domain count, dominant mode, arclength spectrum.

The Legendre spectrum of φ against the arclength angle θ_s = π(1 − s/L)
(:func:`arclength_spectrum`, defined for any shape; near the sphere it agrees with the
polar-angle spectra of :mod:`vesicle.impurities.spectra` to first order), the dominant
mode of a spectrum (:func:`dominant_mode`), the number of impurity-rich arcs of the
meridional cross-section (:func:`domain_count`, the "l* = 6 ↔ 6 domains" of Sec. 5), and
the shape's distance from a sphere (:func:`shape_amplitude`).  Their definitions are in
docs/impurities.md (Numerics, Diagnostics).
"""

from __future__ import annotations

import numpy as np
from scipy.special import eval_legendre

from vesicle.impurities.spectra import dominant_mode as _dominant_mode
from vesicle.model.geometry import Contour
from vesicle.model.operators import odd_quadrature_weights

__all__ = [
    "DOMAIN_THRESHOLD",
    "L_MAX_SPECTRUM",
    "arclength_spectrum",
    "domain_count",
    "dominant_mode",
    "shape_amplitude",
]

#: default threshold of :func:`domain_count`, as a fraction of max |φ|
DOMAIN_THRESHOLD = 0.1

#: largest Legendre degree stored in the spectra (and at most N/2)
L_MAX_SPECTRUM = 40


def domain_count(phi: np.ndarray, threshold: float = DOMAIN_THRESHOLD) -> int:
    """Number of impurity-rich arcs in the meridional cross-section (docs/impurities.md):
    sign changes of φ from pole to pole among the nodes with |φ| ≥ threshold·max|φ|."""
    phi = np.asarray(phi, dtype=float)
    amp = float(np.max(np.abs(phi))) if phi.size else 0.0
    if amp == 0.0:
        return 0
    signs = np.sign(phi[np.abs(phi) >= threshold * amp])
    return int(np.count_nonzero(signs[1:] != signs[:-1]))


def dominant_mode(spectrum: np.ndarray, l_min: int = 1) -> int:
    """The l ≥ ``l_min`` of largest power |c_l|²·2/(2l + 1)
    (:func:`vesicle.impurities.spectra.dominant_mode`)."""
    return _dominant_mode(spectrum, l_min=l_min)


def arclength_spectrum(phi: np.ndarray, l_max: int, contour: Contour | None = None) -> np.ndarray:
    r"""ζ_l, l = 0..l_max, of φ against the arclength angle θ_s = π(1 − s/L).

    c_l = (2l + 1)/2 ∫_0^π φ P_l(cos θ_s) sin θ_s dθ_s, with dθ_s = (π/L) g du on the nodes
    of ``contour`` (s_i the cumulative arclength, g = ds/du; equal chords if no contour is
    given) and the fourth-order weights of :func:`vesicle.model.operators.odd_quadrature_weights`
    in u (the integrand is odd about both poles).  On the sphere θ_s is the polar angle;
    near it the two spectra agree to first order, and unlike the polar-angle spectrum this
    one stays defined when the contour is no longer star-shaped about the origin (tubes,
    necks of the late stage).
    """
    phi = np.asarray(phi, dtype=float)
    n = len(phi) - 1
    if contour is None:
        theta = np.pi * (1.0 - np.arange(n + 1) / n)
        dtheta = np.full(n + 1, np.pi / n)
    else:
        geo = contour.geometry()
        s = geo.arclength
        theta = np.pi * (1.0 - s / s[-1])
        dtheta = np.pi * geo.g / s[-1]
    w = odd_quadrature_weights(n) * dtheta * np.sin(theta)
    ls = np.arange(l_max + 1)
    p = eval_legendre(ls[:, None], np.cos(theta)[None, :])
    return (2 * ls + 1) / 2.0 * (p @ (w * phi))


def shape_amplitude(rho: np.ndarray, z: np.ndarray) -> float:
    """max |r − mean r| of the distance r of the nodes from the origin."""
    r = np.hypot(rho, z)
    return float(np.max(np.abs(r - np.mean(r))))
