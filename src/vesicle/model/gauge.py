r"""Where the nodes sit along the meridian: the gauge of the steady and implicit systems.

The shape is a curve; how its N + 1 nodes are spread along it is a choice (a gauge), fixed
by algebraic rows that replace the tangential velocity of Eq. 10 in the Newton and linearly
implicit solvers (the explicit scheme keeps Eq. 10, the paper's).  Every derivative is taken
in the node index u by the chain rule (:mod:`vesicle.model.geometry`: f_s = f_u/g, g = |r_u|), so
the fourth-order stencils keep their order on any node distribution s(u) that is smooth in
u and, continued through the axis, odd about each pole (ρ odd, z even).  Two gauges:

``equal``
    All chords equal, c_{i+1/2} = c_{i−1/2} (N − 1 rows): the fixed point of Eq. 10.

``adaptive``
    Equidistribution of a monitor m (de Boor; the moving-mesh equations of Huang and
    Russell, *Adaptive Moving Mesh Methods*, 2011, Ch. 2):

    .. math::  m_{i+1/2}\,c_{i+1/2} = m_{i-1/2}\,c_{i-1/2},  \qquad i = 1..N-1,

    so the chords are c ∝ 1/m, with

    .. math::  m = \sqrt{e^{2W} + b^2 \cos^2\theta/(\bar\rho^2 + \varepsilon^2)},

    W the smoothed log of the curvature weight μ = √(1 + (a R0 κ)²), κ the curvature of
    the meridian (C2 of Eq. 8) from the polygon (turning angle over the mean of the two
    chords at a node, averaged onto the chord); ρ̄ is the chord's mean distance from the
    axis, so b ≥ 0 grades the nodes toward the poles, where a point force makes H diverge
    as log ρ (Eq. 14): below ρ ~ b e^{−W} the spacing shrinks in proportion to ρ (a
    geometric grading, smooth in u, N b/M nodes on each e-fold of ρ, M the monitor
    length) down to ρ ~ ε = (π/N)^{3/2} (:func:`axis_floor`), so the chord at a loaded
    pole, over which the discrete point load is spread, shrinks as N^{−5/2}.  From
    N = N_b (``axis_n``) on, b is the same at every N, so the graded region keeps its
    size and its spacing in log ρ falls as 1/N: the stencils keep their order there (with
    b ∝ 1/N the region would shrink as 1/N at a fixed spacing in log ρ, an O(1) relative
    error on an area ∝ N^{−2}, and the energies converge at order 2.5-3 instead of 4;
    docs/rod.md, convergence in N).  Below N_b the grading grows as b N_b/N, so that a
    coarse grid still puts a few nodes on each e-fold of ρ at a loaded pole (the thin
    tubes of v = 0.95 are resolved from N = 96 on, and a rod state at N = 24 passes the
    resolution check; with b fixed there they do not).
    θ is the angle of the chord to the radial direction (cos θ = Δρ/c): the grading acts
    where the meridian runs toward the axis, at the poles, and not along a thin tube of
    radius R_t, whose straight wall (cos θ ≈ 0) would otherwise take a share b L/R_t of the
    monitor length, most of the nodes for v ≥ 0.9.
    A thin tube of radius R_t gets a share a π/2 of the monitor length at its tip and at
    its neck whatever R_t (κ ~ 1/R_t over an arc of length ~R_t).

    A curvature weight that jumps by a factor of hundreds within a few nodes (the tip of a
    thin tube) gives a grid whose spacing jumps as well, and the stencils lose their
    accuracy there.  So log μ is smoothed by one more unknown per chord, W, solving the
    screened Poisson rows

    .. math::  W_j - w^2\,(W_{j+1} - 2W_j + W_{j-1}) = \log\mu_j, \qquad j = 0..N-1,

    with W continued evenly past the poles (W_{−1} = W_0, W_N = W_{N−1}).  A step of height
    H in log μ becomes an exponential ramp whose slope is at most about H/(2w) per chord,
    so neighbouring chords differ by a factor of at most about exp(H/2w) (the implicit
    smoothing of Huang and Russell, kept local, and the Jacobian banded, by carrying W as
    unknowns).  The rows of node i reach nodes i − 1 … i + 1 and W_{i−1}, W_i; the smoothing
    row of chord j reaches nodes j − 1 … j + 2 and W_{j−1} … W_{j+1}.

The monitor and the rows are symmetric under the mirror z → −z (chord j ↔ N − 1 − j), so
a mirror-symmetric shape keeps mirror-symmetric nodes (node N/2 on the mid-plane) and the
pole parity of every field holds in u.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.interpolate import make_interp_spline

from vesicle.errors import check_choice, check_range

#: gauge names
KINDS = ("equal", "adaptive")

#: default curvature weight a of the adaptive monitor
DEFAULT_STRENGTH = 1.0

#: default grading b toward the axis
DEFAULT_AXIS = 0.0

#: the grading b toward the axis of the gauge for poles under a point force, the same at
#: every N ≥ 120 (docs/rod.md, convergence in N): b = π/12 puts about N b/M ≈ N/60 nodes
#: on each e-fold of ρ below ρ ~ b/μ (M the monitor length, ≈ 15 for the rod states);
#: energies at N = 120 within 1e-4 of their limit from v = 0.6 to 0.95, orders 3.1-4.3
POINT_LOAD_AXIS = np.pi / 12.0

#: curvature weight a and smoothing width w of the point-load gauge.  The tip of a thin
#: tube (radius R_t ~ 0.012 at v = 0.95, ℓ = 7) spans a few chords, and smoothing log μ
#: over w = 6 chords spreads its peak so far that the tip keeps too few nodes: at N = 120
#: the held states at v = 0.95 beyond ℓ ≈ 5 were not resolved (status ``unresolved``).
#: With a = 2 and w = 3 every state of the paper grid up to v = 0.95, ℓ = 7 is resolved
#: at N = 120 on both branches, and the energies stay within 1e-4 of their limit
#: (docs/rod.md); w = 4 leaves v = 0.95 unresolved again, w = 2 lowers the order.
POINT_LOAD_STRENGTH = 2.0
POINT_LOAD_WIDTH = 3.0

#: default N_b: below it the axis grading grows as b N_b/N
DEFAULT_AXIS_N = 120

#: default exponent p of the axis floor ε = (π/N)^p
DEFAULT_FLOOR = 1.5

#: default smoothing width w, in chords, of log m
DEFAULT_WIDTH = 6.0

#: a start whose m c departs from its mean by more than this fraction is placed anew
MISPLACED_FRACTION = 0.05

#: a chord shorter than this fraction of its equidistributed length means a folded grid
COLLAPSE_FRACTION = 0.2

#: W is capped here in the monitor (e^W = 5e21, curvature far beyond any grid), so that a
#: wild trial step of a Newton solve gives a large finite residual, not an overflow
W_MAX = 50.0

#: margin of :meth:`Gauge.roundoff` over the measured round-off of the gauge rows (0.3
#: to 0.5 of ε R/c² at v = 0.7, N = 360)
ROUNDOFF_MARGIN = 4.0

#: half-width, in nodes, of the dependence of a gauge or smoothing row on the nodes
BAND = 2


@dataclass(frozen=True)
class Gauge:
    """The node placement of the fast, ring and impurity solvers (module docstring).

    Parameters
    ----------
    kind : ``"adaptive"`` (monitor equidistribution) or ``"equal"`` (all chords equal).
    strength : the curvature weight a ≥ 0 of the monitor (adaptive only).
    axis : the grading b ≥ 0 toward the axis (adaptive only).
    width : the smoothing width w ≥ 0 of log m, in chords (adaptive only).
    floor : the exponent p of the axis floor ε = (π/N)^p, 1 ≤ p ≤ 3 (with ``axis``).
    axis_n : N_b ≥ 0: at N < N_b the grading is b N_b/N (0: b at every N).
    """

    kind: str = "adaptive"
    strength: float = DEFAULT_STRENGTH
    axis: float = DEFAULT_AXIS
    width: float = DEFAULT_WIDTH
    floor: float = DEFAULT_FLOOR
    axis_n: int = DEFAULT_AXIS_N

    def __post_init__(self):
        check_choice("gauge", self.kind, KINDS)
        check_range("gauge strength", self.strength, 0.0, 100.0)
        check_range("gauge axis", self.axis, 0.0, 10.0)
        check_range("gauge width", self.width, 0.0, 100.0)
        check_range("gauge floor", self.floor, 1.0, 3.0)
        check_range("gauge axis_n", self.axis_n, 0, 100000)

    @property
    def adaptive(self) -> bool:
        return self.kind == "adaptive" and (self.strength > 0.0 or self.axis > 0.0)

    @property
    def band(self) -> int:
        """Half-width, in nodes, of the dependence of a gauge row on the unknowns."""
        return BAND if self.adaptive else 1

    def extra(self, n: int) -> int:
        """Unknowns the gauge adds to a state of N intervals: W on the N chords, or none."""
        return n if self.adaptive else 0

    def label(self) -> str:
        """A short description, for provenance attributes."""
        if not self.adaptive:
            return "equal chords"
        b = f"{self.axis:g}"
        if self.axis and self.axis_n:
            b += f" (x {self.axis_n}/N below N = {self.axis_n})"
        text = f"adaptive (a = {self.strength:g}, b = {b}, w = {self.width:g}"
        if self.axis:
            text += f", floor (pi/N)^{self.floor:g}"
        return text + ")"

    # --- the monitor ----------------------------------------------------------------------
    def log_raw(self, rho: np.ndarray, z: np.ndarray) -> np.ndarray:
        """log μ_κ = ½ log(1 + (a κ)²) on each of the N chords, the curvature part of the
        monitor that is smoothed (rows of a batch are contours)."""
        kappa, _ = _chord_curvature(rho, z)
        return 0.5 * np.log1p((self.strength * kappa) ** 2)

    def grading(self, n: int) -> float:
        """The axis grading b at N intervals: ``axis`` from N = ``axis_n`` on, ``axis``
        N_b/N below."""
        return self.axis * max(1.0, self.axis_n / n)

    def axis_weight(self, rho: np.ndarray, z: np.ndarray) -> np.ndarray:
        """b² cos²θ/(ρ̄² + ε²) on each chord, b = :meth:`grading`, ρ̄ the mean of the
        chord's two ρ, cos θ = Δρ/c its radial direction cosine and ε = :func:`axis_floor`."""
        n = rho.shape[-1] - 1
        rho_bar = 0.5 * (rho[..., 1:] + rho[..., :-1])
        dr = np.diff(rho, axis=-1)
        cos2 = dr**2 / (dr**2 + np.diff(z, axis=-1) ** 2)
        return self.grading(n) ** 2 * cos2 / (rho_bar**2 + axis_floor(n, self.floor) ** 2)

    def combine(self, rho: np.ndarray, z: np.ndarray, w: np.ndarray) -> np.ndarray:
        """m = √(exp(2W) + b² cos²θ/(ρ̄² + ε²)) on each chord from the smoothed W."""
        w = np.minimum(w, W_MAX)
        if not self.axis:
            return np.exp(w)
        return np.sqrt(np.exp(2.0 * w) + self.axis_weight(rho, z))

    def smoothed(self, rho: np.ndarray, z: np.ndarray) -> np.ndarray:
        """W of one contour, the solution of the smoothing rows (empty for ``equal``): the
        value of the gauge's unknowns that goes with (ρ, z)."""
        n = len(rho) - 1
        if not self.adaptive:
            return np.zeros(0)
        return _smoother(n, self.width).solve(self.log_raw(np.asarray(rho), np.asarray(z)))

    def monitor(
        self, rho: np.ndarray, z: np.ndarray, grading: np.ndarray | None = None
    ) -> np.ndarray:
        """m on each chord (ones for ``equal``), times ``grading`` if given."""
        if not self.adaptive:
            m = np.ones(len(rho) - 1)
        else:
            m = self.combine(
                np.asarray(rho, dtype=float), np.asarray(z, dtype=float), self.smoothed(rho, z)
            )
        return m if grading is None else m * grading

    # --- the rows -------------------------------------------------------------------------
    def rows(
        self,
        rho: np.ndarray,
        z: np.ndarray,
        w: np.ndarray | None = None,
        grading: np.ndarray | None = None,
    ) -> np.ndarray:
        """The gauge rows of nodes (ρ, z) and gauge unknowns W (rows of a batch are states):
        N (m c)_{i+1/2} − N (m c)_{i−1/2} for i = 1..N−1, then, for ``adaptive``, the N
        smoothing rows of W.  ``grading``, if given, multiplies the monitor on each chord
        (the ring's, :func:`vesicle.model.ring_models.grading`)."""
        rho = np.asarray(rho, dtype=float)
        z = np.asarray(z, dtype=float)
        n = rho.shape[-1] - 1
        c = np.hypot(np.diff(rho, axis=-1), np.diff(z, axis=-1))
        if grading is not None:
            c = c * grading
        if not self.adaptive:
            return n * (c[..., 1:] - c[..., :-1])
        mc = self.combine(rho, z, w) * c
        w_ext = np.concatenate((w[..., :1], w, w[..., -1:]), axis=-1)
        lap = w_ext[..., 2:] - 2.0 * w + w_ext[..., :-2]
        smooth = w - self.width**2 * lap - self.log_raw(rho, z)
        return np.concatenate((n * (mc[..., 1:] - mc[..., :-1]), smooth), axis=-1)

    def row_nodes(self, n: int) -> np.ndarray:
        """The node each gauge row is attached to (for the colouring of the Jacobian)."""
        inner = np.arange(1, n)
        return inner if not self.adaptive else np.concatenate((inner, np.arange(n)))

    def roundoff(self, chord_min: float, size: float) -> float:
        """The round-off level of the gauge rows of a contour whose shortest chord is
        ``chord_min`` and largest |coordinate| ``size`` (0 for ``equal``): the polygon
        curvature in log μ is a turning angle over a chord, whose round-off is about
        ε R/c² (ε the machine epsilon, R = max(size, 1), c = chord_min), and
        d log μ/dκ ≤ a/2; taken with a margin of :data:`ROUNDOFF_MARGIN`.  A pole chord of
        1e-4 (the point-load gauge at N = 360) puts it at about 1e-8."""
        if not self.adaptive:
            return 0.0
        slope = max(0.5 * self.strength, 1.0)
        return ROUNDOFF_MARGIN * slope * np.finfo(float).eps * max(size, 1.0) / chord_min**2

    # --- placing nodes --------------------------------------------------------------------
    def place(
        self,
        rho: np.ndarray,
        z: np.ndarray,
        n: int | None = None,
        iterations: int = 100,
        fields: tuple[np.ndarray, ...] = (),
        grading: np.ndarray | None = None,
    ) -> tuple[np.ndarray, ...]:
        """n + 1 nodes (default: as many as given) on the curve through the nodes
        (ρ, z), placed by this gauge; returns (ρ, z, *fields), each of ``fields`` (node
        values of a field even about the poles, like φ) interpolated to the new nodes by
        the same spline in arclength.

        The curve is the quintic spline in arclength through the nodes and their mirror
        images through the axis at both poles (ρ odd, z even): continuous up to its fourth
        derivative, so that v_n of the new nodes carries no kinks of the interpolant.  The
        nodes start equally spaced in arclength and are moved by de Boor's fixed-point
        iteration: the monitor of the current nodes, constant on each chord, is
        equidistributed by inverse interpolation of its cumulative integral
        (under-relaxed).  The rows of :meth:`rows` are then met to the difference between
        a chord and its arc, which the first Newton step of a solve removes.
        """
        rho = np.asarray(rho, dtype=float)
        z = np.asarray(z, dtype=float)
        n = len(rho) - 1 if n is None else int(n)
        s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(rho), np.diff(z)))))
        total = s[-1]
        k = min(6, len(rho) - 1)
        s_ext = np.concatenate((-s[k:0:-1], s, 2.0 * total - s[-2 : -k - 2 : -1]))
        rho_ext = np.concatenate((-rho[k:0:-1], rho, -rho[-2 : -k - 2 : -1]))
        z_ext = np.concatenate((z[k:0:-1], z, z[-2 : -k - 2 : -1]))
        rho_of = make_interp_spline(s_ext, rho_ext, k=5)
        z_of = make_interp_spline(s_ext, z_ext, k=5)
        t = np.linspace(0.0, total, n + 1)
        if self.adaptive or grading is not None:
            for _ in range(iterations):
                rr = rho_of(t)
                rr[0] = rr[-1] = 0.0
                weight = self.monitor(rr, z_of(t), grading) * np.diff(t)
                cum = np.concatenate(([0.0], np.cumsum(weight)))
                t_new = np.interp(np.linspace(0.0, cum[-1], n + 1), cum, t)
                t_new[0], t_new[-1] = 0.0, total
                moved = float(np.max(np.abs(t_new - t)))
                t = 0.5 * (t + t_new)  # under-relaxed: the monitor moves with the nodes
                if moved < 1e-12 * total:
                    break
        out_rho = rho_of(t)
        out_rho[0] = out_rho[-1] = 0.0
        out = [out_rho, z_of(t)]
        for f in fields:
            f = np.asarray(f, dtype=float)
            f_ext = np.concatenate((f[k:0:-1], f, f[-2 : -k - 2 : -1]))
            out.append(make_interp_spline(s_ext, f_ext, k=5)(t))
        return tuple(out)

    # --- checks ---------------------------------------------------------------------------
    def _spread(self, rho: np.ndarray, z: np.ndarray, grading=None) -> np.ndarray:
        """m c over its mean on each chord."""
        mc = np.hypot(np.diff(rho), np.diff(z)) * self.monitor(rho, z, grading)
        return mc / float(np.mean(mc))

    def misplaced(self, rho: np.ndarray, z: np.ndarray, grading=None) -> bool:
        """True if the nodes are far from this gauge's placement: some m c differs from the
        mean by more than :data:`MISPLACED_FRACTION` of it (a start from another gauge or
        from a shape function, for :meth:`place`)."""
        return bool(np.max(np.abs(self._spread(rho, z, grading) - 1.0)) > MISPLACED_FRACTION)

    def collapsed(self, rho: np.ndarray, z: np.ndarray, grading=None) -> bool:
        """True if a chord is shorter than :data:`COLLAPSE_FRACTION` of the length the gauge
        gives it: nodes colliding, a folding grid."""
        return bool(np.min(self._spread(rho, z, grading)) < COLLAPSE_FRACTION)


#: the gauge used unless another is asked for
DEFAULT = Gauge()

#: the adaptive gauge graded toward the poles, for point loads there (the rod)
POINT_LOAD = Gauge(strength=POINT_LOAD_STRENGTH, axis=POINT_LOAD_AXIS, width=POINT_LOAD_WIDTH)

#: all chords equal (the fixed point of Eq. 10), for comparisons
EQUAL = Gauge("equal")

#: the ring's default: equal chords (the ring's node N/2 is carried to the ring model's
#: parallel by the grading of vesicle.model.ring_models on any gauge; on equal chords the
#: pinned ring's node is at mid-length without grading); its shapes converge at fourth
#: order with equal chords
RING = EQUAL


def axis_floor(n: int, exponent: float = DEFAULT_FLOOR) -> float:
    """ε = (π/N)^p (p = ``exponent``, 3/2 by default) of the axis grading
    b/√(ρ̄² + ε²): the grading stops at ρ ~ ε, and the chord at a pole, about ε M/(N b),
    shrinks as N^{−1−p} (measured with p = 3/2: 1.3e-3, 2.6e-4, 4.9e-5 at N = 120, 240,
    480, v = 0.7, ℓ = 4.6).  p = 1 and 5/4 leave the core of the log singularity too
    coarse (rod energies at N = 120 up to 1.7e-4 from their limit, orders 2.65-3.46),
    p = 2 makes the Jacobian too ill-conditioned for the branch tangent (docs/rod.md, the
    rod's convergence)."""
    return (np.pi / n) ** exponent


@lru_cache(maxsize=32)
def _smoother(n: int, width: float):
    """LU of the smoothing rows' matrix I − w²Δ on N chords (even ends)."""
    main = np.full(n, 1.0 + 2.0 * width**2)
    main[0] -= width**2
    main[-1] -= width**2
    off = np.full(n - 1, -(width**2))
    return spla.splu(sp.diags([off, main, off], [-1, 0, 1], format="csc"))


def _chord_curvature(rho: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(κ on each chord, chord lengths): the turning angle at each node over the mean of
    its two chords, averaged onto the chords.  At a pole the ghost node is the mirror of
    the first interior node through the axis (ρ odd, z even)."""
    rho_g = np.concatenate((-rho[..., 1:2], rho, -rho[..., -2:-1]), axis=-1)
    z_g = np.concatenate((z[..., 1:2], z, z[..., -2:-1]), axis=-1)
    dr = np.diff(rho_g, axis=-1)
    dz = np.diff(z_g, axis=-1)
    c = np.hypot(dr, dz)  # N + 2 chords, the two outer ones ghosts
    cross = dr[..., :-1] * dz[..., 1:] - dz[..., :-1] * dr[..., 1:]
    dot = dr[..., :-1] * dr[..., 1:] + dz[..., :-1] * dz[..., 1:]
    kappa_node = np.arctan2(cross, dot) / (0.5 * (c[..., :-1] + c[..., 1:]))
    return 0.5 * (kappa_node[..., :-1] + kappa_node[..., 1:]), c[..., 1:-1]
