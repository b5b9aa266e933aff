r"""Linear stability of the sphere with curvature-coupled impurities (Sec. 5, Eqs. 24-26).

The sphere R0 = 1 at fixed pressure p with a zero-mean impurity field, perturbed by one
spherical harmonic (Eq. 24), r = {1 + δ Y_l^m} e_r and φ = ζ Y_l^m, evolves as
∂_t(δ, ζ) = M (δ, ζ) with the m-independent matrix M of Eq. 25 (:func:`matrix`); its
eigenvalues β± of Eq. 26 (:func:`growth_rates`) are the rates of the coupled modes, with
eigenvectors (δ±, ζ±) = (M_rφ, β± − M_rr) (:func:`eigenvectors`).  Also here: the most
unstable mode l* (:func:`most_unstable_mode`), the critical coupling λ* of Sec. 5
(:func:`critical_coupling`, :func:`critical_coupling_closed_form`), the spontaneous
separation at λ = 0 (:func:`spontaneous_separation`) and the JSON and text tables of the
``vesicle stability`` command (:func:`stability_table`, :func:`format_table`).

The parameters are the dimensionless ones of Eq. 23 (``b``, ``a2``, ``a4``, ``lam``, ``d``,
``c0``) and the pressure ``p``; ``a4`` enters only at third order in φ and drops out of the
linear theory (it is accepted and checked to be finite).  The matrix written out, the
reality of β±, the translation mode l = 1 and the excluded l = 0 are discussed in
docs/impurities.md (Linear theory).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from vesicle.errors import ParameterError, check_finite, check_int, check_range

__all__ = [
    "CriticalCoupling",
    "MostUnstableMode",
    "SpontaneousSeparation",
    "critical_coupling",
    "critical_coupling_closed_form",
    "eigenvectors",
    "format_table",
    "growth_rates",
    "matrix",
    "most_unstable_mode",
    "spontaneous_separation",
    "stability_table",
]


# ----------------------------------------------------------------------------- validation


def _check_params(
    b: float, a2: float, lam: float, d: float, c0: float, p: float, a4: float | None
) -> tuple[float, float, float, float, float, float]:
    """Validate the parameters of Eq. 23 and return them as floats."""
    b = check_range("b", b, 0.0, None, lo_open=True)
    a2 = check_finite("a2", a2)
    lam = check_finite("lam", lam)
    d = check_range("d", d, 0.0, None, lo_open=True)
    c0 = check_finite("c0", c0)
    p = check_finite("p", p)
    if a4 is not None:
        check_finite("a4", a4)
    return b, a2, lam, d, c0, p


def _check_l(l: ArrayLike) -> NDArray[np.float64]:
    """Return the mode number(s) ``l`` as a float array, refusing non-integers and l < 1."""
    valid = "must be an integer (or an array of integers) >= 1"
    if isinstance(l, bool | np.bool_):
        raise ParameterError("l", l, valid)
    try:
        arr = np.asarray(l)
    except (TypeError, ValueError) as exc:
        raise ParameterError("l", l, valid) from exc
    if arr.dtype == bool or not (
        np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)
    ):
        raise ParameterError("l", l, valid)
    if arr.size == 0:
        raise ParameterError("l", l, "must not be empty; " + valid)
    x = arr.astype(np.float64)
    if not np.all(np.isfinite(x)) or np.any(x != np.round(x)) or np.any(x < 1):
        raise ParameterError("l", l, valid)
    return x


def _out(x: NDArray[Any], scalar: bool) -> Any:
    """A Python scalar for a scalar ``l``, the array otherwise."""
    return x.item() if scalar else x


# ----------------------------------------------------------------------------- Eq. 25


def _elements(
    l: NDArray[np.float64], b: float, a2: float, lam: float, d: float, c0: float, p: float
) -> tuple[NDArray[np.float64], ...]:
    """(M_rr, M_rphi, M_phir, M_phiphi) of Eq. 25 for validated inputs."""
    ll = l * (l + 1.0)
    shape = (l + 2.0) * (l - 1.0)  # vanishes for the translation mode l = 1
    m_rr = -shape * (ll - 0.5 * p - c0) + 0.0  # + 0.0 turns -0.0 into 0.0 at l = 1
    m_rphi = (2.0 + ll) * lam
    m_phir = d * ll * shape * lam
    m_phiphi = -d * ll * (b * ll + a2)
    return m_rr, m_rphi, m_phir, m_phiphi


def matrix(
    l: ArrayLike,
    b: float,
    a2: float,
    lam: float,
    d: float,
    c0: float = 0.0,
    p: float = 0.0,
    *,
    a4: float | None = None,
) -> NDArray[np.float64]:
    r"""The time-development matrix :math:`M` of Eq. 25.

    .. math::

        M_{rr} = -(l+2)(l-1)\{l(l+1) - p/2 - c_0\}, \quad
        M_{r\phi} = \{2 + l(l+1)\}\lambda,

        M_{\phi r} = d\,l(l+1)(l+2)(l-1)\lambda, \quad
        M_{\phi\phi} = -d\,l(l+1)\{b\,l(l+1) + a_2\}.

    Parameters
    ----------
    l : int or array of int
        Mode number(s), :math:`l \ge 1`.
    b, a2, lam, d, c0, p : float
        Dimensionless parameters of Eq. 23 and the pressure; ``b > 0``, ``d > 0``.
    a4 : float, optional
        Accepted and checked to be finite; it does not enter the linear theory.

    Returns
    -------
    ndarray
        Shape ``np.shape(l) + (2, 2)``: ``M[..., 0, 0] = M_rr``, ``M[..., 0, 1] = M_rphi``,
        ``M[..., 1, 0] = M_phir``, ``M[..., 1, 1] = M_phiphi`` (rows: :math:`\delta, \zeta`).

    Raises
    ------
    ParameterError
        For non-integer or non-positive ``l``, ``b <= 0``, ``d <= 0`` or non-finite input.
    """
    b, a2, lam, d, c0, p = _check_params(b, a2, lam, d, c0, p, a4)
    x = _check_l(l)
    m_rr, m_rphi, m_phir, m_phiphi = _elements(x, b, a2, lam, d, c0, p)
    out = np.empty((*x.shape, 2, 2))
    out[..., 0, 0] = m_rr
    out[..., 0, 1] = m_rphi
    out[..., 1, 0] = m_phir
    out[..., 1, 1] = m_phiphi
    return out


# ----------------------------------------------------------------------------- Eq. 26


def _shift(
    m_rr: NDArray[np.float64],
    m_rphi: NDArray[np.float64],
    m_phir: NDArray[np.float64],
    m_phiphi: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    r"""(shift, root, real) with :math:`s = q/(|h| + \sqrt{h^2 + q})` (see :func:`_eigenvalues`)."""
    h = 0.5 * (m_rr - m_phiphi)
    q = m_rphi * m_phir
    disc = h * h + q
    real = disc >= 0
    root = np.sqrt(np.abs(disc))
    denom = np.abs(h) + root
    with np.errstate(divide="ignore", invalid="ignore"):
        shift = np.where(real & (denom > 0), q / np.where(denom > 0, denom, 1.0), 0.0)
    return shift, root, real


def _eigenvalues(
    m_rr: NDArray[np.float64],
    m_rphi: NDArray[np.float64],
    m_phir: NDArray[np.float64],
    m_phiphi: NDArray[np.float64],
) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    r"""Eigenvalues of Eq. 26, evaluated without cancellation.

    With :math:`h = (M_{rr} - M_{\phi\phi})/2`, :math:`q = M_{r\phi}M_{\phi r}` and
    :math:`h^2 + q \ge 0`,
    :math:`\beta_\pm = \max/\min(M_{rr}, M_{\phi\phi}) \pm q / (|h| + \sqrt{h^2 + q})`,
    which is algebraically Eq. 26 and reduces exactly to the diagonal entries for
    :math:`q = 0`.  For :math:`h^2 + q < 0` the pair is complex,
    :math:`\beta_\pm = (M_{rr} + M_{\phi\phi})/2 \pm i\sqrt{-(h^2 + q)}`.
    """
    shift, root, real = _shift(m_rr, m_rphi, m_phir, m_phiphi)
    hi = np.maximum(m_rr, m_phiphi) + shift
    lo = np.minimum(m_rr, m_phiphi) - shift
    mean = 0.5 * (m_rr + m_phiphi)
    beta_plus = np.where(real, hi, mean) + 1j * np.where(real, 0.0, root)
    beta_minus = np.where(real, lo, mean) - 1j * np.where(real, 0.0, root)
    return beta_plus, beta_minus


def growth_rates(
    l: ArrayLike,
    b: float,
    a2: float,
    lam: float,
    d: float,
    c0: float = 0.0,
    p: float = 0.0,
    *,
    a4: float | None = None,
    return_complex: bool = False,
) -> tuple[Any, Any]:
    r"""Growth rates :math:`\beta_+ \ge \beta_-` of the coupled mode :math:`l` (Eq. 26).

    .. math::

        \beta_\pm = \tfrac12\left\{M_{rr} + M_{\phi\phi}
            \pm \sqrt{(M_{rr} - M_{\phi\phi})^2 + 4 M_{r\phi} M_{\phi r}}\right\},

    with :math:`M` of Eq. 25 (see :func:`matrix`).  The roots are evaluated in a form free of
    cancellation, so that for :math:`\lambda = 0` (decoupled modes) :math:`\beta_+` and
    :math:`\beta_-` are exactly :math:`\max` and :math:`\min` of :math:`M_{rr}` and
    :math:`M_{\phi\phi}`.

    For :math:`d > 0` the discriminant is
    :math:`(M_{rr} - M_{\phi\phi})^2 + 4\lambda^2 d\,l(l+1)\{l(l+1)+2\}(l+2)(l-1) \ge 0`, so
    the rates are always real.  Should it be negative, the real parts
    :math:`(M_{rr} + M_{\phi\phi})/2` are returned, or the complex pair with
    ``return_complex=True``.

    Parameters
    ----------
    l : int or array of int
        Mode number(s), :math:`l \ge 1`.
    b, a2, lam, d, c0, p : float
        Parameters of Eq. 23 and the pressure, as in :func:`matrix`.
    a4 : float, optional
        Accepted, unused in the linear theory.
    return_complex : bool
        Return complex eigenvalues instead of their real parts.

    Returns
    -------
    beta_plus, beta_minus : float or ndarray
        Same shape as ``l``; Python floats (or complex) for a scalar ``l``.
    """
    b, a2, lam, d, c0, p = _check_params(b, a2, lam, d, c0, p, a4)
    x = _check_l(l)
    bp, bm = _eigenvalues(*_elements(x, b, a2, lam, d, c0, p))
    scalar = np.ndim(l) == 0
    if return_complex:
        return _out(bp, scalar), _out(bm, scalar)
    return _out(bp.real.copy(), scalar), _out(bm.real.copy(), scalar)


def eigenvectors(
    l: ArrayLike,
    b: float,
    a2: float,
    lam: float,
    d: float,
    c0: float = 0.0,
    p: float = 0.0,
    *,
    a4: float | None = None,
    normalize: bool = False,
) -> tuple[NDArray[Any], NDArray[Any]]:
    r"""Eigenvectors :math:`(\delta_\pm, \zeta_\pm)` of :math:`M` (Eq. 26).

    .. math::

        (\delta_\pm, \zeta_\pm) = (M_{r\phi},\ \beta_\pm - M_{rr}).

    The differences :math:`\beta_\pm - M_{rr}` are evaluated without cancellation (as
    :math:`\max/\min(M_{rr}, M_{\phi\phi}) - M_{rr} \pm q/(|h| + \sqrt{h^2 + q})`,
    see :func:`growth_rates`).  This form vanishes only when :math:`M_{r\phi} = 0`
    (:math:`\lambda = 0`) and :math:`\beta_\pm = M_{rr}`; there the equivalent form
    :math:`(\beta_\pm - M_{\phi\phi},\ M_{\phi r})` is used, and if both vanish
    (:math:`M` a multiple of the identity) the unit vectors :math:`(1, 0)` for ``+`` and
    :math:`(0, 1)` for ``-``, so the returned vectors are never zero.

    Parameters
    ----------
    l : int or array of int
        Mode number(s), :math:`l \ge 1`.
    b, a2, lam, d, c0, p : float
        Parameters of Eq. 23 and the pressure, as in :func:`matrix`.
    a4 : float, optional
        Accepted, unused in the linear theory.
    normalize : bool
        Scale each vector to unit Euclidean norm.

    Returns
    -------
    v_plus, v_minus : ndarray
        Shape ``np.shape(l) + (2,)``; component 0 is :math:`\delta`, component 1 is
        :math:`\zeta`.  Real for real :math:`\beta_\pm` (always, for :math:`d > 0`).
    """
    b, a2, lam, d, c0, p = _check_params(b, a2, lam, d, c0, p, a4)
    x = _check_l(l)
    m_rr, m_rphi, m_phir, m_phiphi = _elements(x, b, a2, lam, d, c0, p)
    shift, _, real = _shift(m_rr, m_rphi, m_phir, m_phiphi)
    rr_high = m_rr >= m_phiphi
    gap = m_phiphi - m_rr
    if np.all(real):
        zero = np.zeros_like(gap)
        # beta_+ - M_rr, beta_- - M_rr, beta_+ - M_phiphi, beta_- - M_phiphi
        p_rr = np.where(rr_high, zero, gap) + shift
        m_rr_d = np.where(rr_high, gap, zero) - shift
        p_pp = np.where(rr_high, -gap, zero) + shift
        m_pp_d = np.where(rr_high, zero, -gap) - shift
    else:  # complex pair, never reached for d > 0
        bp, bm = _eigenvalues(m_rr, m_rphi, m_phir, m_phiphi)
        p_rr, m_rr_d = bp - m_rr, bm - m_rr
        p_pp, m_pp_d = bp - m_phiphi, bm - m_phiphi

    def vec(d_rr: NDArray[Any], d_pp: NDArray[Any], fallback: tuple[float, float]) -> NDArray[Any]:
        first = np.stack(np.broadcast_arrays(m_rphi, d_rr), axis=-1)
        second = np.stack(np.broadcast_arrays(d_pp, m_phir), axis=-1)
        n1 = np.linalg.norm(first, axis=-1)
        n2 = np.linalg.norm(second, axis=-1)
        v = np.where((n1 > 0)[..., None], first, second)
        nv = np.where(n1 > 0, n1, n2)
        zero = nv == 0
        if np.any(zero):
            v = np.where(zero[..., None], np.asarray(fallback, dtype=v.dtype), v)
            nv = np.where(zero, 1.0, nv)
        if normalize:
            v = v / nv[..., None]
        return v

    return vec(p_rr, p_pp, (1.0, 0.0)), vec(m_rr_d, m_pp_d, (0.0, 1.0))


# ----------------------------------------------------------------------------- l*


class MostUnstableMode(NamedTuple):
    """Result of :func:`most_unstable_mode`.

    Attributes
    ----------
    l : the integer mode number maximising :math:`\\beta_+`
    beta_plus : :math:`\\beta_+(l^*)`
    unstable : whether :math:`\\beta_+(l^*) > 0`
    """

    l: int
    beta_plus: float
    unstable: bool


def most_unstable_mode(
    b: float,
    a2: float,
    lam: float,
    d: float = 1.0,
    c0: float = 0.0,
    p: float = 0.0,
    l_max: int = 200,
    *,
    l_min: int = 1,
    a4: float | None = None,
) -> MostUnstableMode:
    r"""The integer mode :math:`l^*` maximising :math:`\beta_+(l)` of Eq. 26.

    :math:`l^* = \operatorname{argmax}_{l_{\min} \le l \le l_{\max}} \beta_+(l)`, ties going
    to the smallest :math:`l`.  With the default ``l_min = 1`` the translation mode is
    included; its rate is :math:`\beta_+(1) = \max\{0, M_{\phi\phi}(1)\}`, so when every mode
    decays the result is :math:`l^* = 1` with :math:`\beta_+ = 0` and ``unstable = False``.
    Use ``l_min = 2`` for the most unstable *shape* mode, the :math:`l^*` quoted in the text
    for Figs. 5-9.  Since :math:`\beta_+ \sim -l^4` at large :math:`l`, the default
    ``l_max = 200`` is far beyond any maximum for parameters of order one.

    Parameters
    ----------
    b, a2, lam, d, c0, p : float
        Parameters of Eq. 23 and the pressure, as in :func:`matrix`.
    l_max : int
        Largest mode examined, ``l_max >= l_min``.
    l_min : int
        Smallest mode examined, 1 or more.
    a4 : float, optional
        Accepted, unused in the linear theory.

    Returns
    -------
    MostUnstableMode
        ``(l, beta_plus, unstable)``.
    """
    b, a2, lam, d, c0, p = _check_params(b, a2, lam, d, c0, p, a4)
    l_min = check_int("l_min", l_min, 1)
    l_max = check_int("l_max", l_max, l_min)
    ls = np.arange(l_min, l_max + 1, dtype=np.float64)
    bp = _eigenvalues(*_elements(ls, b, a2, lam, d, c0, p))[0].real
    i = int(np.argmax(bp))
    return MostUnstableMode(l=int(ls[i]), beta_plus=float(bp[i]), unstable=bool(bp[i] > 0))


# ----------------------------------------------------------------------------- lambda*


class CriticalCoupling(NamedTuple):
    r"""Result of :func:`critical_coupling`.

    Attributes
    ----------
    lam : :math:`\lambda^* = \min_{l \ge 2} \lambda_l` from :math:`\det M = 0`
        (0 if some shape mode :math:`l \ge 2` is already unstable or marginal at
        :math:`\lambda = 0`)
    l : the mode :math:`l \ge 2` that first becomes unstable at :math:`|\lambda| = \lambda^*`
    lam_numeric : :math:`\lambda^*` found instead as the root of
        :math:`\max_{2 \le l \le l_{\max}} \beta_+(\lambda) = 0` (Brent's method)
    closed_form : :math:`\sqrt{18b + 3a_2}/2` when :math:`p = c_0 = 0` and
        :math:`a_2 > -6b`, else ``None``
    unstable_at_zero : whether a shape mode :math:`l \ge 2` has :math:`\beta_+ \ge 0` already
        at :math:`\lambda = 0`
    translation_unstable : whether the :math:`\lambda`-independent translation mode
        :math:`l = 1` is unstable, :math:`M_{\phi\phi}(1) = -2d(2b + a_2) > 0`
    """

    lam: float
    l: int
    lam_numeric: float
    closed_form: float | None
    unstable_at_zero: bool
    translation_unstable: bool


def critical_coupling_closed_form(b: float, a2: float) -> float:
    r"""The paper's critical coupling :math:`\lambda^* = \sqrt{18b + 3a_2}/2` (Sec. 5).

    It is the :math:`l = 2` root of :math:`\det M = 0` at :math:`p = c_0 = 0`:
    :math:`M_{rr}(2) = -24`, :math:`M_{\phi\phi}(2) = -6d(6b + a_2)`,
    :math:`M_{r\phi}M_{\phi r} = 192\,d\,\lambda^2`, so
    :math:`\lambda^2 = 144(6b + a_2)/192 = (18b + 3a_2)/4`.  For :math:`p = c_0 = 0`,
    :math:`\lambda_l^2 = L(bL + a_2)/(L + 2)` (:math:`L = l(l+1)`) has
    :math:`d\lambda_l^2/dL = (bL^2 + 4bL + 2a_2)/(L + 2)^2 > 0` for :math:`L \ge 6` whenever
    :math:`a_2 > -30b`, so :math:`l = 2` is the minimiser for every :math:`a_2 > -6b`, not
    only for :math:`a_2 > 0`.  Independent of :math:`d`.

    Parameters
    ----------
    b : float
        ``b > 0``.
    a2 : float
        ``a2 > -6 b`` (otherwise the :math:`l = 2` impurity mode is unstable at
        :math:`\lambda = 0` and :math:`\lambda^* = 0`).
    """
    b = check_range("b", b, 0.0, None, lo_open=True)
    a2 = check_finite("a2", a2)
    if not a2 > -6.0 * b:
        raise ParameterError("a2", a2, f"must exceed -6 b = {-6.0 * b!r} for the closed form")
    return 0.5 * math.sqrt(18.0 * b + 3.0 * a2)


def _lambda_sq_det_zero(
    ls: NDArray[np.float64], b: float, a2: float, c0: float, p: float
) -> NDArray[np.float64]:
    r""":math:`\lambda_l^2 = M_{rr}M_{\phi\phi}/(M_{r\phi}M_{\phi r}/\lambda^2)`, l >= 2.

    .. math::

        \lambda_l^2 = \frac{M_{rr} M_{\phi\phi}}{\{2 + L\}\,d\,L(l+2)(l-1)}
                    = \frac{(L - p/2 - c_0)(bL + a_2)}{L + 2}, \qquad L = l(l+1).
    """
    ll = ls * (ls + 1.0)
    return (ll - 0.5 * p - c0) * (b * ll + a2) / (ll + 2.0)


def critical_coupling(
    b: float,
    a2: float,
    d: float = 1.0,
    c0: float = 0.0,
    p: float = 0.0,
    l_max: int = 200,
    *,
    a4: float | None = None,
) -> CriticalCoupling:
    r"""Smallest coupling :math:`|\lambda|` making a shape mode :math:`l \ge 2` unstable.

    For :math:`l \ge 2` and :math:`d > 0`, :math:`M_{r\phi}M_{\phi r} \ge 0` so
    :math:`\beta_\pm` are real, and :math:`\beta_+ > 0` iff :math:`\operatorname{tr} M > 0`
    or :math:`\det M < 0`.  If :math:`M_{rr}(l) < 0` and :math:`M_{\phi\phi}(l) < 0` the
    mode is stable at :math:`\lambda = 0` and loses stability where :math:`\det M = 0`,

    .. math::

        \lambda_l^2 = \frac{M_{rr} M_{\phi\phi}}{\{2 + l(l+1)\}\,d\,l(l+1)(l+2)(l-1)}
                    = \frac{\{L - p/2 - c_0\}\{bL + a_2\}}{L + 2}, \qquad L = l(l+1),

    (independent of :math:`d`), and :math:`\lambda^* = \min_{2 \le l \le l_{\max}} \lambda_l`.
    If some :math:`l \ge 2` has :math:`M_{rr} \ge 0` or :math:`M_{\phi\phi} \ge 0`, it is
    unstable (or marginal) without coupling and :math:`\lambda^* = 0`.

    The translation mode :math:`l = 1`, whose rates do not depend on :math:`\lambda`, is
    excluded; whether it is unstable is reported as ``translation_unstable``.  As an
    independent check, :math:`\lambda^*` is also the root ``lam_numeric`` of
    :math:`g(\lambda) = \max_{2 \le l \le l_{\max}} \beta_+(l; \lambda)`; for
    :math:`p = c_0 = 0`, :math:`a_2 > -6b` it is :func:`critical_coupling_closed_form`
    (docs/impurities.md, Linear theory).

    Parameters
    ----------
    b, a2, d, c0, p : float
        Parameters of Eq. 23 and the pressure; ``b > 0``, ``d > 0``.
    l_max : int
        Largest mode examined, ``l_max >= 2``.
    a4 : float, optional
        Accepted, unused in the linear theory.

    Returns
    -------
    CriticalCoupling
        ``(lam, l, lam_numeric, closed_form, unstable_at_zero, translation_unstable)``.
    """
    b, a2, _, d, c0, p = _check_params(b, a2, 0.0, d, c0, p, a4)
    l_max = check_int("l_max", l_max, 2)
    ls = np.arange(2, l_max + 1, dtype=np.float64)
    m_rr, _, _, m_phiphi = _elements(ls, b, a2, 0.0, d, c0, p)
    translation_unstable = bool(-2.0 * d * (2.0 * b + a2) > 0)
    closed = (
        critical_coupling_closed_form(b, a2) if (p == 0 and c0 == 0 and a2 > -6.0 * b) else None
    )

    free = (m_rr >= 0) | (m_phiphi >= 0)
    if np.any(free):
        # unstable or marginal without coupling: the first such mode, with the largest rate
        bp0 = np.maximum(m_rr, m_phiphi)
        i = int(np.argmax(np.where(free, bp0, -np.inf)))
        return CriticalCoupling(
            lam=0.0,
            l=int(ls[i]),
            lam_numeric=0.0,
            closed_form=closed,
            unstable_at_zero=True,
            translation_unstable=translation_unstable,
        )

    lam_sq = _lambda_sq_det_zero(ls, b, a2, c0, p)
    i = int(np.argmin(lam_sq))
    lam_star = math.sqrt(float(lam_sq[i]))

    def g(lam: float) -> float:
        return float(np.max(_eigenvalues(*_elements(ls, b, a2, lam, d, c0, p))[0].real))

    hi = max(1.0, 2.0 * lam_star)
    while g(hi) <= 0:  # pragma: no cover - lam_star bounds the root, so one step suffices
        hi *= 2.0
    lam_num = float(brentq(g, 0.0, hi, xtol=1e-14, rtol=4.0 * np.finfo(float).eps))
    return CriticalCoupling(
        lam=lam_star,
        l=int(ls[i]),
        lam_numeric=lam_num,
        closed_form=closed,
        unstable_at_zero=False,
        translation_unstable=translation_unstable,
    )


# ----------------------------------------------------------------------------- lambda = 0


@dataclass(frozen=True)
class SpontaneousSeparation:
    r"""Result of :func:`spontaneous_separation` (criteria of Sec. 5 at :math:`\lambda = 0`).

    Attributes
    ----------
    separates : :math:`2b < -a_2`, i.e. :math:`M_{\phi\phi}(l) > 0` for some :math:`l \ge 1`
    l_continuous : :math:`(-1 + \sqrt{1 - 2a_2/b})/2`, the real :math:`l` maximising
        :math:`M_{\phi\phi}`; ``None`` if there is no separation
    l_star_formula : the integer closest to ``l_continuous`` (at least 1), the text's
        :math:`l^*_{\Lambda=0}`; ``None`` if there is no separation
    l_star_direct : :math:`\operatorname{argmax}_{l \ge 1} M_{\phi\phi}(l)` over integers;
        ``None`` if there is no separation
    l_max_unstable : the largest :math:`l` with :math:`M_{\phi\phi}(l) > 0`, or ``None``
    regime : ``"stable"`` (:math:`-a_2 \le 2b`), ``"l=1"`` (:math:`2b < -a_2 \le 6b`: only
        the translation mode is unstable) or ``"l>=2"`` (:math:`6b < -a_2`)
    """

    separates: bool
    l_continuous: float | None
    l_star_formula: int | None
    l_star_direct: int | None
    l_max_unstable: int | None
    regime: str

    def as_dict(self) -> dict[str, Any]:
        """The fields as a JSON-compatible dict."""
        return asdict(self)


def spontaneous_separation(b: float, a2: float) -> SpontaneousSeparation:
    r"""Spontaneous phase separation of the impurities without coupling (:math:`\lambda = 0`).

    At :math:`\lambda = 0` the impurity modes evolve with
    :math:`M_{\phi\phi}(l) = -d\,L(bL + a_2)`, :math:`L = l(l+1)` (Eq. 25), positive iff
    :math:`L < -a_2/b`.  Hence (text of Sec. 5):

    * separation iff :math:`M_{\phi\phi}(1) > 0`, i.e. :math:`2b < -a_2`;
    * only :math:`l = 1` is unstable for :math:`2b < -a_2 \le 6b` (the impurities form two
      domains and the vesicle, for small :math:`\lambda`, translates without deforming);
    * modes :math:`l \ge 2` are unstable for :math:`6b < -a_2`.

    The most unstable mode maximises :math:`M_{\phi\phi}` in :math:`L`, at
    :math:`L = -a_2/(2b)`, i.e. :math:`l = (-1 + \sqrt{1 - 2a_2/b})/2`; the text takes the
    closest integer.  Because :math:`M_{\phi\phi}` is a parabola in :math:`L` rather than
    :math:`l`, the integer maximiser (``l_star_direct``) can differ: e.g. :math:`l = 1` beats
    :math:`l = 2` iff :math:`-a_2 \le 8b`, while the rounded formula switches at
    :math:`-a_2 = 7.5b`.  Both are returned.  The results do not depend on :math:`d > 0`.

    Parameters
    ----------
    b : float
        ``b > 0``.
    a2 : float
        Finite.
    """
    b = check_range("b", b, 0.0, None, lo_open=True)
    a2 = check_finite("a2", a2)
    separates = 2.0 * b < -a2
    if not separates:
        return SpontaneousSeparation(False, None, None, None, None, "stable")
    l_cont = 0.5 * (-1.0 + math.sqrt(1.0 - 2.0 * a2 / b))
    l_formula = max(1, math.floor(l_cont + 0.5))
    # M_phiphi > 0 iff l(l+1) < -a2/b: l < (-1 + sqrt(1 - 4 a2/b))/2
    l_edge = 0.5 * (-1.0 + math.sqrt(1.0 - 4.0 * a2 / b))
    l_unst = math.ceil(l_edge) - 1
    while (l_unst + 1) * (l_unst + 2) * b < -a2:  # guard against rounding of l_edge
        l_unst += 1
    while l_unst > 1 and l_unst * (l_unst + 1) * b >= -a2:
        l_unst -= 1
    ls = np.arange(1, max(l_unst, 1) + 2, dtype=np.float64)
    ll = ls * (ls + 1.0)
    m = -ll * (b * ll + a2)
    l_direct = int(ls[int(np.argmax(m))])
    regime = "l=1" if -a2 <= 6.0 * b else "l>=2"
    return SpontaneousSeparation(True, l_cont, l_formula, l_direct, l_unst, regime)


# ----------------------------------------------------------------------------- tables


def stability_table(
    b: float,
    a2: float,
    lam: float,
    d: float = 1.0,
    c0: float = 0.0,
    p: float = 0.0,
    a4: float = 1.0,
    l_max: int = 32,
    l_search: int = 200,
) -> dict[str, Any]:
    r"""A JSON-ready summary of the linear stability analysis (Eqs. 25-26).

    Parameters
    ----------
    b, a2, lam, d, c0, p : float
        Parameters of Eq. 23 and the pressure, as in :func:`matrix`.
    a4 : float
        Recorded in ``params``; unused in the linear theory.
    l_max : int
        The table lists the modes :math:`1 \le l \le l_{\max}`.
    l_search : int
        Largest mode used to find :math:`l^*` and :math:`\lambda^*`.

    Returns
    -------
    dict
        ``params`` (the inputs), ``l`` (list of modes), ``M_rr``, ``M_rphi``, ``M_phir``,
        ``M_phiphi``, ``beta_plus``, ``beta_minus`` (lists aligned with ``l``);
        ``l_star`` (:math:`\operatorname{argmax}_{l \ge 2}\beta_+`, the most unstable shape
        mode), ``beta_plus_l_star``, ``l_star_unstable``; ``l_star_all``
        (the maximiser over :math:`l \ge 1`, which may be the translation mode);
        ``lambda_critical`` (:math:`\lambda^*`), ``lambda_critical_l``,
        ``lambda_critical_numeric``, ``lambda_critical_closed_form`` (or ``None``),
        ``unstable_at_zero_coupling``, ``translation_unstable``; ``spontaneous_separation``
        (see :func:`spontaneous_separation`); ``equations``.
    """
    b, a2, lam, d, c0, p = _check_params(b, a2, lam, d, c0, p, a4)
    a4 = check_finite("a4", a4)
    l_max = check_int("l_max", l_max, 1)
    l_search = check_int("l_search", l_search, 2)
    ls = np.arange(1, l_max + 1, dtype=np.float64)
    m_rr, m_rphi, m_phir, m_phiphi = _elements(ls, b, a2, lam, d, c0, p)
    bp, bm = _eigenvalues(m_rr, m_rphi, m_phir, m_phiphi)
    shape_mode = most_unstable_mode(b, a2, lam, d, c0, p, l_search, l_min=2)
    any_mode = most_unstable_mode(b, a2, lam, d, c0, p, l_search, l_min=1)
    crit = critical_coupling(b, a2, d, c0, p, l_search)

    def tolist(x: NDArray[Any]) -> list[float]:
        return [float(v) for v in np.asarray(x).real]

    return {
        "params": {"b": b, "a2": a2, "a4": a4, "lam": lam, "d": d, "c0": c0, "p": p},
        "l": [int(v) for v in ls],
        "M_rr": tolist(m_rr),
        "M_rphi": tolist(m_rphi),
        "M_phir": tolist(m_phir),
        "M_phiphi": tolist(m_phiphi),
        "beta_plus": tolist(bp),
        "beta_minus": tolist(bm),
        "l_star": shape_mode.l,
        "beta_plus_l_star": shape_mode.beta_plus,
        "l_star_unstable": shape_mode.unstable,
        "l_star_all": any_mode.l,
        "lambda_critical": crit.lam,
        "lambda_critical_l": crit.l,
        "lambda_critical_numeric": crit.lam_numeric,
        "lambda_critical_closed_form": crit.closed_form,
        "unstable_at_zero_coupling": crit.unstable_at_zero,
        "translation_unstable": crit.translation_unstable,
        "spontaneous_separation": spontaneous_separation(b, a2).as_dict(),
        "equations": "M: Eq. 25; beta_pm: Eq. 26; parameters: Eq. 23",
    }


def format_table(table: dict[str, Any]) -> str:
    """Human-readable rendering of a :func:`stability_table` dict.

    Parameters
    ----------
    table : dict
        As returned by :func:`stability_table` (at least ``params``, ``l``, ``beta_plus``,
        ``beta_minus``, ``l_star``, ``lambda_critical``).

    Returns
    -------
    str
        A header with the parameters, :math:`l^*` and :math:`\\lambda^*`, then one row per
        mode with :math:`M_{rr}`, :math:`M_{\\phi\\phi}`, :math:`\\beta_\\pm`.
    """
    for key in ("params", "l", "beta_plus", "beta_minus", "l_star", "lambda_critical"):
        if key not in table:
            raise ParameterError("table", f"<dict without {key!r}>", f"must contain {key!r}")
    prm = table["params"]
    head = ", ".join(f"{k}={v:g}" for k, v in prm.items())
    lines = [f"linear stability of the sphere (Eqs. 25-26): {head}"]
    lines.append(
        f"most unstable shape mode l* = {table['l_star']}"
        + (f" (beta_+ = {table['beta_plus_l_star']:.6g})" if "beta_plus_l_star" in table else "")
    )
    crit = f"critical coupling lambda* = {table['lambda_critical']:.6g}"
    if table.get("lambda_critical_l") is not None:
        crit += f" (first at l = {table['lambda_critical_l']})"
    if table.get("lambda_critical_closed_form") is not None:
        crit += f"; sqrt(18b+3a2)/2 = {table['lambda_critical_closed_form']:.6g}"
    lines.append(crit)
    sep = table.get("spontaneous_separation")
    if sep is not None:
        if sep["separates"]:
            lines.append(
                f"spontaneous separation at lambda=0: yes, regime {sep['regime']}, "
                f"l* = {sep['l_star_formula']} (formula), {sep['l_star_direct']} (direct)"
            )
        else:
            lines.append("spontaneous separation at lambda=0: no (2b >= -a2)")
    has_m = "M_rr" in table and "M_phiphi" in table
    cols = (
        ["l", "M_rr", "M_phiphi", "beta_plus", "beta_minus"]
        if has_m
        else ["l", "beta_plus", "beta_minus"]
    )
    lines.append("".join(f"{c:>5}" if c == "l" else f"{c:>16}" for c in cols))
    for i, l in enumerate(table["l"]):
        row = f"{l:>5}"
        for c in cols[1:]:
            row += f"{table[c][i]:>16.6g}"
        lines.append(row)
    return "\n".join(lines)
