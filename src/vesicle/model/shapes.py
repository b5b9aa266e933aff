"""Initial shapes: the sphere, prolate and oblate spheroids of a given reduced volume, a
sphere with Legendre-mode perturbations, and mirror-asymmetric (pear-like) starts.

Every shape is a smooth meridian sampled at N+1 nodes equally spaced in arclength and
scaled so that its discrete area is 4π (the unit R0 of :mod:`vesicle.model.units`).  The bottom
pole is node 0; the shape is centred so that (z_0 + z_N)/2 = 0.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

import numpy as np
from scipy.optimize import brentq
from scipy.special import eval_legendre

from vesicle.errors import ParameterError, check_int, check_range
from vesicle.model.geometry import Contour, Geometry
from vesicle.model.units import AREA_SPHERE

#: the initial-shape names accepted by :func:`initial_shape` and ``--init``
INIT_NAMES = ("sphere", "prolate", "oblate", "asymmetric")

#: smallest number of intervals the stencils and the pole treatment allow
N_MIN = 16

_DENSE = 40001

Curve = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def check_n(n: object) -> int:
    """Validate the number of intervals N (even, ≥ N_MIN)."""
    n = check_int("N", n, N_MIN, 20000)
    if n % 2:
        raise ParameterError("N", n, "must be even (a node must sit on the equator)")
    return n


def resample(curve: Curve, n: int) -> Contour:
    """Sample ``curve(t)``, t ∈ [0, 1] from the bottom to the top pole, at n+1 nodes equally
    spaced in arclength, scale it to area 4π and centre it."""
    t = np.linspace(0.0, 1.0, _DENSE)
    rho, z = curve(t)
    s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(rho), np.diff(z)))))
    tn = np.interp(np.linspace(0.0, s[-1], n + 1), s, t)
    rho, z = curve(tn)
    rho = np.array(rho, dtype=float)
    rho[0] = rho[-1] = 0.0
    geo = Geometry(rho, z)
    scale = math.sqrt(AREA_SPHERE / geo.area)
    rho *= scale
    z = np.asarray(z, dtype=float) * scale
    z -= 0.5 * (z[0] + z[-1])
    return Contour(rho, z)


def sphere(n: int) -> Contour:
    """The unit sphere, nodes at polar angles θ_i = π(1 − i/N)."""
    n = check_n(n)
    theta = math.pi * (1.0 - np.arange(n + 1) / n)
    rho = np.sin(theta)
    rho[0] = rho[-1] = 0.0
    return Contour(rho, np.cos(theta))


def _spheroid_curve(q: float) -> Curve:
    """Spheroid with polar/equatorial semi-axis ratio q (q > 1 prolate, q < 1 oblate)."""

    def curve(t):
        theta = math.pi * (1.0 - t)
        return np.sin(theta), q * np.cos(theta)

    return curve


def _legendre_curve(amplitudes: Mapping[int, float], base: Curve | None = None) -> Curve:
    """r(θ) = r_base(θ) (1 + Σ ε_l P_l(cos θ)) in the polar angle θ about the centre."""

    def curve(t):
        theta = math.pi * (1.0 - t)
        if base is None:
            rb, zb = np.sin(theta), np.cos(theta)
        else:
            rb, zb = base(t)
        f = np.ones_like(theta)
        for l, eps in amplitudes.items():
            f = f + eps * eval_legendre(int(l), np.cos(theta))
        return rb * f, zb * f

    return curve


def _with_reduced_volume(family: Callable[[float], Curve], v: float, lo: float, hi: float, n):
    """Solve for the family parameter q in [lo, hi] giving reduced volume v at resolution n."""

    def miss(q):
        return resample(family(q), n).geometry().reduced_volume - v

    q = brentq(miss, lo, hi, xtol=1e-13, rtol=1e-13, maxiter=200)
    return resample(family(q), n)


def spheroid(n: int, v: float, kind: str = "prolate") -> Contour:
    """Prolate (``kind='prolate'``) or oblate spheroid of reduced volume v and area 4π."""
    n = check_n(n)
    v = check_range("v", v, 0.0, 1.0, lo_open=True)
    if v >= 1.0 - 1e-12:
        return sphere(n)
    if kind == "prolate":
        return _with_reduced_volume(_spheroid_curve, v, 1.0 + 1e-9, 200.0, n)
    if kind == "oblate":
        if v < 0.05:
            raise ParameterError("v", v, "an oblate spheroid start needs v >= 0.05")
        return _with_reduced_volume(_spheroid_curve, v, 1e-3, 1.0 - 1e-9, n)
    raise ParameterError("init", kind, "must be 'prolate' or 'oblate' for a spheroid")


def legendre(n: int, amplitudes: Mapping[int, float]) -> Contour:
    """Unit-area sphere with radius 1 + Σ ε_l P_l(cos θ), then scaled to area 4π."""
    n = check_n(n)
    for l, eps in amplitudes.items():
        check_int("l", l, 0, 200)
        check_range(f"amplitude[{l}]", eps, -0.5, 0.5)
    return resample(_legendre_curve(amplitudes), n)


def asymmetric(n: int, v: float, amplitude: float = 0.25) -> Contour:
    """A mirror-asymmetric (pear-like) start of reduced volume v: a prolate spheroid whose
    radius carries an extra ε P_3(cos θ) term (ε = ``amplitude``, fattening the top)."""
    n = check_n(n)
    v = check_range("v", v, 0.0, 1.0, lo_open=True)
    amplitude = check_range("amplitude", amplitude, -0.5, 0.5)

    def family(q):
        return _legendre_curve({3: amplitude}, base=_spheroid_curve(q))

    def miss(q):
        return resample(family(q), n).geometry().reduced_volume - v

    v_lo = miss(1.0) + v
    if v >= v_lo:
        # the pear at q = 1 is already below the target: shrink its asymmetry
        eps = amplitude
        while eps > 1e-3 and resample(_legendre_curve({3: eps}), n).geometry().reduced_volume < v:
            eps *= 0.5
        return resample(_legendre_curve({3: eps}), n)
    return _with_reduced_volume(family, v, 1.0, 200.0, n)


def initial_shape(name: str, n: int, v: float | None = None) -> Contour:
    """The start named ``name`` (one of :data:`INIT_NAMES`) at N = ``n``.

    ``v`` is the reduced volume of the spheroid or pear starts; the sphere ignores it.
    """
    if name not in INIT_NAMES:
        raise ParameterError("init", name, f"must be one of {', '.join(INIT_NAMES)}")
    if name == "sphere":
        return sphere(n)
    if v is None:
        raise ParameterError("v", v, f"a reduced volume in (0, 1] is needed for init={name}")
    if name == "asymmetric":
        return asymmetric(n, v)
    return spheroid(n, v, name)
