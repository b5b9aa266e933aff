r"""Geometric limits of vesicles of area :math:`4\pi` (Secs. 3 and 4).

All lengths are in :math:`R_0` (so the area is :math:`A = 4\pi`) and
:math:`v = V/(4\pi/3)` is the reduced volume, :math:`0 < v \le 1`.

Cylinder with hemispherical caps (Sec. 3, dashed curve of Fig. 2b)
    A cylinder of radius :math:`r` and total length :math:`\ell` (caps included) has
    :math:`A = 4\pi r^2 + 2\pi r(\ell - 2r) = 2\pi r\ell` and
    :math:`V = 4\pi r^3/3 + \pi r^2(\ell - 2r)`; :math:`A = 4\pi` gives :math:`r = 2/\ell`
    and :math:`v = 3/\ell - 4/\ell^3`, for :math:`\ell \ge 2` (:math:`\ell = 2` is the unit
    sphere).  With :math:`1/\ell = \sin\theta` this is :math:`v = \sin 3\theta`, so the
    inverse is :math:`\ell = 1/\sin(\arcsin(v)/3)`.

Rod lengths (Sec. 3)
    The rod only pushes: a rod no longer than the pole distance of the free vesicle is
    released, and the free shape (force 0) is the answer, so no length is too short.  A
    longer rod must be met by a shape of area :math:`4\pi` and reduced volume :math:`v`
    whose poles are :math:`\ell` apart.  For :math:`v < 1` one exists for every
    :math:`\ell`: a bulb of radius :math:`\approx v^{1/3}` carrying a tube along the axis
    (the bulb and tube below) holds the volume with the area to spare, and the longer the
    tube the thinner it is, so no length is too long either.  At :math:`v = 1` the
    isoperimetric inequality leaves the unit sphere alone, whose poles are 2 apart: a rod
    longer than 2 cannot be held, and :func:`rod_feasibility` refuses it (a rod of length
    2 touches both poles and does not push).  That is the one geometric limit of the rod;
    that a thin tube needs a fine enough grid is the solver's concern, not the geometry's.

Bulb and tube (Sec. 3)
    At large force a sphere of radius :math:`v^{1/3}` holds the volume and a thin tube of
    length :math:`\ell'` the remaining area, :math:`2\pi r\ell' = 4\pi(1 - v^{2/3})`, so
    :math:`r \approx 2(1 - v^{2/3})/\ell'`.

Ring limits (Sec. 4, dashed curve of Fig. 3c)
    At the extreme ring radii the vesicle is two equal spherical caps of radius :math:`R`,
    centred at :math:`z = \pm d`, meeting on the ring at :math:`z = 0`.  A cap has height
    :math:`h = R + d`, area :math:`2\pi R h` and volume :math:`\pi h^2(3R - h)/3`, so

    .. math::

        R(R + d) = 1, \qquad (R + d)^2 (2R - d) = 2v, \qquad r^2 = R^2 - d^2 .

    With :math:`x = 1/R`: :math:`R + d = x`, :math:`d = x - 1/x`, :math:`2R - d = 3/x - x`,
    hence :math:`3x - x^3 = 2v` and :math:`r = \sqrt{2 - x^2}`, with
    :math:`0 < x \le \sqrt 2` (:math:`r^2 \ge 0`).  On :math:`[0, \sqrt 2]`,
    :math:`g(x) = 3x - x^3` rises from 0 to 2 at :math:`x = 1` (the unit sphere, :math:`d = 0`)
    and falls to :math:`\sqrt 2` at :math:`x = \sqrt 2` (two touching spheres of radius
    :math:`1/\sqrt 2`, :math:`r = 0`, :math:`v = 1/\sqrt 2`).  Writing
    :math:`x = 2\cos\theta` turns the cubic into :math:`\cos 3\theta = -v`, whose two
    non-negative roots are

    .. math::

        x_< = 2\cos\frac{\pi + \arccos v}{3} \in [0, 1], \qquad
        x_> = 2\cos\frac{\pi - \arccos v}{3} \in [1, \sqrt 3).

    The smaller root (:math:`d \le 0`, a lens, the flat side) gives the upper limit
    :math:`r_{\max} = \sqrt{2 - x_<^2} \in [1, \sqrt 2)`, tending to :math:`\sqrt 2` as
    :math:`v \to 0`; the larger root (:math:`d \ge 0`, two overlapping spheres) gives the
    lower limit :math:`r_{\min} = \sqrt{2 - x_>^2}` for :math:`v \ge 1/\sqrt 2`, and for
    :math:`v < 1/\sqrt 2` (where :math:`x_> > \sqrt 2`) the ring can close,
    :math:`r_{\min} = 0`.  At :math:`v = 1` both roots are 1 and
    :math:`r_{\min} = r_{\max} = 1`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from vesicle.errors import ParameterError, check_choice, check_finite, check_int, check_range

__all__ = [
    "V_TWO_SPHERES",
    "TwoCaps",
    "bulb_and_tube",
    "capped_cylinder",
    "capped_cylinder_ell",
    "check_ring_radius",
    "check_rod_length",
    "ring_limits",
    "rod_feasibility",
    "rod_length_max",
    "two_caps",
    "two_caps_shape",
]

#: reduced volume of two touching equal spheres of total area 4π, 1/√2
V_TWO_SPHERES = 1.0 / math.sqrt(2.0)

_SQRT2 = math.sqrt(2.0)
_WHICH = ("min", "max", "r_min", "r_max")


def _check_v(v: object) -> float:
    """The reduced volume as a float in (0, 1]."""
    return check_range("v", v, 0.0, 1.0, lo_open=True)


# ----------------------------------------------------------------------------- Sec. 3


def rod_length_max(v: float) -> float:
    r"""The longest rod a vesicle of area :math:`4\pi` and reduced volume ``v`` can hold:
    2 at :math:`v = 1` (the unit sphere), unbounded (``inf``) below (module docstring:
    a bulb with a thin tube reaches any pole distance).

    Parameters
    ----------
    v : float
        Reduced volume in (0, 1].
    """
    v = _check_v(v)
    return 2.0 if v == 1.0 else math.inf


def rod_feasibility(v: float, ell: float) -> str:
    r"""Why no vesicle of area :math:`4\pi` and reduced volume ``v`` holds a rod of length
    ``ell``, or ``""`` if one does.

    The one geometric limit is :func:`rod_length_max`: at :math:`v = 1` the only shape is
    the unit sphere, whose poles are 2 apart, so a rod longer than 2 is impossible; a
    shorter rod is released (the free sphere, force 0), and for :math:`v < 1` every length
    is reached by a bulb and a thin tube (module docstring).  A sweep records such a point
    as ``infeasible`` with this reason and does not solve it.

    Raises
    ------
    ParameterError
        For ``v`` outside (0, 1] (named ``"v"``) or ``ell`` not positive and finite
        (``"ell"``).
    """
    ell_max = rod_length_max(v)
    ell = check_rod_length(ell)
    if ell > ell_max:
        return (
            f"the only vesicle of area 4 pi and reduced volume {float(v):g} is the unit "
            f"sphere, whose poles are {ell_max:g} apart: a longer rod cannot be held (a "
            "shorter one is released)"
        )
    return ""


def check_rod_length(ell: object, v: float | None = None) -> float:
    r"""Return the rod length :math:`\ell` as a float, refusing :math:`\ell \le 0` or
    non-finite and, with ``v``, a length no vesicle of reduced volume ``v`` can hold
    (:func:`rod_feasibility`).

    Raises
    ------
    ParameterError
        Named ``"ell"`` (``"v"`` for a bad ``v``); for an impossible length the message
        gives the longest possible one and why.
    """
    ell = check_range("ell", ell, 0.0, None, lo_open=True)
    if v is not None:
        reason = rod_feasibility(v, ell)
        if reason:
            raise ParameterError(
                "ell", ell, f"must be <= {rod_length_max(v):g} at v={float(v):g}: {reason}"
            )
    return ell


def capped_cylinder(ell: float) -> tuple[float, float]:
    r"""Radius and reduced volume of the cylinder with hemispherical caps of area :math:`4\pi`.

    .. math::

        2\pi r \ell = 4\pi \ \Rightarrow\ r = 2/\ell, \qquad
        v = \frac{4\pi r^3/3 + \pi r^2(\ell - 2r)}{4\pi/3} = \frac{3}{\ell} - \frac{4}{\ell^3}.

    Parameters
    ----------
    ell : float
        Total length (pole to pole), :math:`\ell \ge 2`; :math:`\ell = 2` is the unit sphere.

    Returns
    -------
    r, v : float
    """
    ell = check_range("ell", ell, 2.0, None)
    return 2.0 / ell, 3.0 / ell - 4.0 / ell**3


def capped_cylinder_ell(v: float) -> float:
    r"""Length :math:`\ell \ge 2` of the capped cylinder of area :math:`4\pi` and volume ``v``.

    Inverts :math:`v = 3/\ell - 4/\ell^3` on :math:`\ell \ge 2`, where it decreases
    monotonically from 1 to 0.  With :math:`u = 1/\ell = \sin\theta`,
    :math:`3u - 4u^3 = \sin 3\theta`, so

    .. math::

        \ell = \frac{1}{\sin\left(\tfrac13 \arcsin v\right)},

    exact for :math:`0 < v \le 1` (:math:`\ell \to \infty` as :math:`v \to 0`,
    :math:`\ell = 2` at :math:`v = 1`).

    Parameters
    ----------
    v : float
        Reduced volume in (0, 1].
    """
    v = _check_v(v)
    if v == 1.0:  # the unit sphere, exactly
        return 2.0
    return 1.0 / math.sin(math.asin(v) / 3.0)


def bulb_and_tube(v: float, ell_prime: float) -> tuple[float, float]:
    r"""Bulb radius and tube radius of a vesicle pulled into a long tube (Sec. 3).

    .. math::

        R_{\rm bulb} = v^{1/3}, \qquad r_{\rm tube} \approx \frac{2(1 - v^{2/3})}{\ell'} ,

    from :math:`4\pi R_{\rm bulb}^3/3 = 4\pi v/3` and
    :math:`2\pi r_{\rm tube}\ell' = 4\pi - 4\pi R_{\rm bulb}^2`, the tube's volume
    :math:`\pi r^2\ell' \sim 1/\ell'` being neglected.

    Parameters
    ----------
    v : float
        Reduced volume in (0, 1].
    ell_prime : float
        Tube length :math:`\ell' > 0`.

    Returns
    -------
    bulb_radius, tube_radius : float
    """
    v = _check_v(v)
    ell_prime = check_range("ell_prime", ell_prime, 0.0, None, lo_open=True)
    return v ** (1.0 / 3.0), 2.0 * (1.0 - v ** (2.0 / 3.0)) / ell_prime


# ----------------------------------------------------------------------------- Sec. 4


class TwoCaps(NamedTuple):
    r"""A limiting two-cap shape of :func:`two_caps`.

    Attributes
    ----------
    R : cap radius, :math:`1/x`
    d : centre offset, :math:`x - 1/x` (caps centred at :math:`z = \pm d`)
    x : root of :math:`3x - x^3 = 2v`
    r : equator (ring) radius, :math:`\sqrt{2 - x^2}`
    height : cap height :math:`R + d = x`, so the poles are at :math:`z = \pm x`
    """

    R: float
    d: float
    x: float
    r: float
    height: float


def _roots(v: float) -> tuple[float, float]:
    """(x_<, x_>) of 3x - x^3 = 2v, from cos 3θ = -v with x = 2 cos θ."""
    if v == 1.0:  # the double root of the unit sphere, exactly
        return 1.0, 1.0
    t = math.acos(v)
    x_small = 2.0 * math.cos((math.pi + t) / 3.0)
    x_large = 2.0 * math.cos((math.pi - t) / 3.0)
    return max(x_small, 0.0), x_large


def _normalize_which(which: object) -> str:
    w = check_choice("which", which, _WHICH)
    return "min" if w in ("min", "r_min") else "max"


def two_caps(v: float, which: str) -> TwoCaps:
    r"""Geometry of the limiting two-cap shape with area :math:`4\pi` and volume ``v``.

    ``which="max"`` is the lens (:math:`d \le 0`) with the largest ring radius
    :math:`r_{\max}`, from the root :math:`x_< \in (0, 1]` of :math:`3x - x^3 = 2v`;
    ``which="min"`` is the pair of overlapping spheres (:math:`d \ge 0`) with the smallest
    ring radius :math:`r_{\min}`, from :math:`x_> \in [1, \sqrt 2]`, which exists only for
    :math:`v \ge 1/\sqrt 2` (below it the ring closes, :math:`r_{\min} = 0`, and the limit
    is not a two-cap shape).  See the module docstring for the derivation.

    Parameters
    ----------
    v : float
        Reduced volume in (0, 1]; in :math:`[1/\sqrt 2, 1]` for ``which="min"``.
    which : {"min", "max"} (also "r_min", "r_max")

    Raises
    ------
    ParameterError
        For ``v`` outside its range or an unknown ``which``.
    """
    v = _check_v(v)
    w = _normalize_which(which)
    x_small, x_large = _roots(v)
    if w == "max":
        x = x_small
    else:
        if v < V_TWO_SPHERES:
            raise ParameterError(
                "v",
                v,
                f"must lie in [1/sqrt(2) = {V_TWO_SPHERES:.12g}, 1] for the r_min two-cap shape "
                "(below 1/sqrt(2) the ring closes, r_min = 0)",
            )
        x = min(x_large, _SQRT2)
    r = math.sqrt(max(2.0 - x * x, 0.0))
    return TwoCaps(R=1.0 / x, d=x - 1.0 / x, x=x, r=r, height=x)


def ring_limits(v: float) -> tuple[float, float]:
    r"""Geometric limits :math:`(r_{\min}, r_{\max})` of the ring radius at area :math:`4\pi`.

    .. math::

        3x - x^3 = 2v, \qquad r = \sqrt{2 - x^2}, \qquad 0 < x \le \sqrt 2,

    :math:`r_{\max}` from the smaller root :math:`x_< = 2\cos\{(\pi + \arccos v)/3\}`,
    :math:`r_{\min}` from the larger root :math:`x_> = 2\cos\{(\pi - \arccos v)/3\}` when
    :math:`x_> \le \sqrt 2` (:math:`v \ge 1/\sqrt 2`), else :math:`r_{\min} = 0`.
    :math:`r_{\min} = r_{\max} = 1` at :math:`v = 1`; :math:`r_{\max} \to \sqrt 2` as
    :math:`v \to 0`.

    Parameters
    ----------
    v : float
        Reduced volume in (0, 1].

    Returns
    -------
    r_min, r_max : float
    """
    v = _check_v(v)
    r_max = two_caps(v, "max").r
    r_min = two_caps(v, "min").r if v >= V_TWO_SPHERES else 0.0
    return r_min, r_max


def check_ring_radius(v: float, r: float) -> float:
    r"""Return ``r`` if it lies within the geometric limits :func:`ring_limits` at ``v``.

    Raises
    ------
    ParameterError
        Named ``"v"`` for a bad volume, ``"r"`` for a non-finite radius or one outside
        :math:`[r_{\min}(v), r_{\max}(v)]`; the message states the limits.
    """
    v = _check_v(v)
    r = check_finite("r", r)
    r_min, r_max = ring_limits(v)
    if not r_min <= r <= r_max:
        raise ParameterError(
            "r",
            r,
            f"must lie in [r_min, r_max] = [{r_min:.6g}, {r_max:.6g}], the geometric "
            f"limits of the ring radius at v={v:g} (two spherical caps of total area 4 pi)",
        )
    return r


def two_caps_shape(
    v: float, which: str, n: int = 201
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Contour :math:`(\rho, z)` of the limiting two-cap shape, for plotting.

    The upper cap is :math:`\rho = R\sin\alpha`, :math:`z = d + R\cos\alpha` for
    :math:`0 \le \alpha \le \alpha_e`, with :math:`\cos\alpha_e = -d/R = 1 - x^2` (so
    :math:`\rho = r`, :math:`z = 0` at the ring); the lower cap is its mirror image.

    Parameters
    ----------
    v : float
        Reduced volume in (0, 1] (:math:`[1/\sqrt 2, 1]` for ``which="min"``).
    which : {"min", "max"} (also "r_min", "r_max")
        The shape of :math:`r_{\min}` or of :math:`r_{\max}`, as in :func:`two_caps`.
    n : int
        Points per cap, at least 2.

    Returns
    -------
    rho, z : ndarray
        ``2 n - 1`` points from the north pole :math:`(0, x)` through the ring
        :math:`(r, 0)` to the south pole :math:`(0, -x)`.
    """
    caps = two_caps(v, which)
    n = check_int("n", n, 2)
    alpha_e = math.acos(min(max(1.0 - caps.x**2, -1.0), 1.0))
    alpha = np.linspace(0.0, alpha_e, n)
    rho_up = caps.R * np.sin(alpha)
    z_up = caps.d + caps.R * np.cos(alpha)
    rho_up[-1], z_up[-1] = caps.r, 0.0
    rho_up[0] = 0.0
    rho = np.concatenate([rho_up, rho_up[-2::-1]])
    z = np.concatenate([z_up, -z_up[-2::-1]])
    return rho, z
