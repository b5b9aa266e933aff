r"""Linear stability of the constrained dynamics at an equilibrium, in its mirror sectors.

Linearisation: :func:`linear_stability` linearises the constrained dynamics at a converged
point.  The unknowns are those of the steady problem, :math:`y = (\rho_1..\rho_{N-1}, z_0..z_N,
\lambda)`, and the equations are :math:`n\cdot\dot{\vec r}_i = v_{n,i}` at every node,
the gauge (equal chords) and the constraints, all algebraic but the first.  Linearising,
:math:`B\,\dot y = -J\,y` with :math:`J` the Jacobian of the steady residual
:math:`(-v_n, {\rm gauge}, {\rm constraints})` (central coloured differences) and
:math:`B` the rows :math:`(n_\rho, n_z)` of the normal displacement; the finite
eigenvalues μ of the pencil :math:`-J x = \mu B x` are the growth rates (the infinite ones
are the algebraic rows).  On the sphere at fixed area and pressure this gives Eq. 25,
:math:`\mu_l = -(l+2)(l-1)(l(l+1) - p/2)`, to the discretisation error.  At a
mirror-symmetric state the pencil commutes with the mirror z → −z and is solved in its
symmetric and antisymmetric halves, which gives each mode its parity.  ``stable`` uses
every mode, ``stable_symmetric`` only the mirror-symmetric ones (what a mirror-symmetric
simulation, like the paper's, can see).  A fold of a branch of symmetric states is where a
symmetric eigenvalue reaches zero, a symmetry-breaking branch point where an
antisymmetric one does.

The rod (Sec. 3) and the ring (Sec. 4) both use it: the mirror z → −z maps the unknowns
and the equations of :class:`vesicle.solvers.FastSystem` onto themselves
(:func:`mirror_maps`), and :func:`sector_basis` spans a sector, for the continuation
systems restricted to symmetric states and for branch switching along an
antisymmetric null vector.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from . import ring_models
from .continuation import (
    CALLBACK_ERRORS,
    Point,
    Settings,
    System,
    continue_branch,
    factorised,
)
from .dynamics import ODD_MULTIPLIERS, Problem
from .geometry import Contour, Geometry
from .solvers import (
    FastSystem,
    Layout,
    Result,
    bad_shape,
    constraint_scale,
    effective_tol,
    roundoff_noise,
)
from .units import VOLUME_SPHERE

__all__ = [
    "FilamentSystem",
    "Mode",
    "OutOfTime",
    "Stability",
    "jacobian_step",
    "least_stable_mode",
    "linear_stability",
    "mirror_maps",
    "sector_basis",
    "stability_attrs",
]


@dataclass(frozen=True)
class Stability:
    """Growth rates of the linearised constrained dynamics at an equilibrium.

    Attributes
    ----------
    rates : finite eigenvalues μ (1/time, real parts), in decreasing order.
    parity : +1 mirror-symmetric, −1 antisymmetric, 0 unknown (asymmetric base shape).
    margin : |μ| below this is undecided.
    """

    rates: np.ndarray
    parity: np.ndarray
    margin: float

    def _largest(self, sel) -> float:
        r = self.rates[sel]
        return float(r[0]) if r.size else math.nan

    @property
    def growth_rate(self) -> float:
        """Largest growth rate of all modes."""
        return self._largest(np.ones(self.rates.shape, bool))

    @property
    def growth_rate_symmetric(self) -> float:
        """Largest growth rate of the mirror-symmetric modes."""
        return self._largest(self.parity > 0)

    @property
    def growth_rate_antisymmetric(self) -> float:
        """Largest growth rate of the mirror-antisymmetric modes."""
        return self._largest(self.parity < 0)

    def _flag(self, mu: float) -> int:
        if not math.isfinite(mu):
            return -1
        if mu < -self.margin:
            return 1
        if mu > self.margin:
            return 0
        return -1

    @property
    def stable(self) -> int:
        """1 stable, 0 unstable, −1 undecided (every mode)."""
        return self._flag(self.growth_rate)

    @property
    def stable_symmetric(self) -> int:
        """1 stable, 0 unstable, −1 undecided (mirror-symmetric modes only)."""
        return self._flag(self.growth_rate_symmetric)


def stability_attrs(long_name: str) -> dict:
    """Attributes of a stability flag variable (1 stable, 0 unstable, -1 unknown)."""
    return {
        "units": "1",
        "long_name": long_name,
        "flag_values": np.array([-1, 0, 1], np.int8),
        "flag_meanings": "unknown unstable stable",
    }


def _pencil(problem: Problem, contour: Contour, lam: dict, eps: float | None, jac=None):
    """(J, B) of the linearised constrained dynamics B ẏ = −J y (module docstring), with
    the unknowns and rows of :class:`vesicle.solvers.FastSystem` (the gauge's included);
    ``jac``, if given, is J at this state, already computed (a continuation point's,
    :meth:`FilamentSystem.full_jacobian`; a tied ring's at a mirror-symmetric state);
    else J by central differences of step ``eps`` (default :func:`jacobian_step`) and,
    for a tied ring off the mirror-symmetric states, the tie's own derivative
    (:meth:`vesicle.ring_models.RingRows.tie_derivative`)."""
    n = contour.n
    if jac is None:
        sysm = FastSystem(problem, n)
        lay = sysm.lay
        y = lay.pack(contour.rho, contour.z, lam)
        r, geo, _ = sysm.residual(y, y, 0.0)
        if eps is None:
            eps = jacobian_step(n, float(np.min(geo.chords)))
        jac = sysm.jacobian(y, y, 0.0, r[: lay.n_local], geo, eps=eps, exact_tie=True)
    else:
        lay = Layout(n, problem.multipliers(), problem.gauge)
        geo = Geometry(contour.rho, contour.z)
    jac = jac.toarray() if sp.issparse(jac) else np.asarray(jac, dtype=float)
    b = np.zeros_like(jac)
    n_r, n_z = geo.normal
    i = np.arange(1, n)
    b[i, i - 1] = n_r[1:-1]
    b[np.arange(n + 1), lay.n_rho + np.arange(n + 1)] = n_z
    if problem.ring is not None and problem.ring_model == "sliding":
        _sliding_rows(problem, lay, geo, lam, jac, b)
    return jac, b, geo


def _sliding_rows(problem: Problem, lay: Layout, geo: Geometry, lam: dict, jac, b) -> None:
    """The sliding ring's row of the pencil: ζ (τ̇_m − λ_d t_z) = F t_ρ(m)
    (:mod:`vesicle.ring_models`): the steady row t_ρ(m) times −F (the linearisation of
    −F t_ρ where t_ρ = 0), the drag ζ on the displacement of the ring's node along its
    tangent, less the part the rigid drift λ_d carries."""
    row = lay.n_local + lay.names.index(ring_models.SHIFT)
    m = ring_models.ring_node(lay.n)
    jac[row] *= -float(lam.get("ring_force", 0.0))
    t_r, t_z = geo.tangent
    drag = ring_models.sliding_drag(problem.ring)
    b[row, m - 1] = drag * t_r[m]
    b[row, lay.n_rho + m] = drag * t_z[m]
    # the rigid drift carries the ring: ζ(τ̇ − λ_d t_z) = F t_ρ
    jac[row, lay.off_lam + lay.names.index("drift")] = -drag * t_z[m]


def mirror_maps(problem: Problem, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The mirror z → −z as signed permutations of the unknowns and of the equations.

    Unknowns: ρ_i ↔ ρ_{N−i} (+), z_i ↔ z_{N−i} (−), the gauge's W_j ↔ W_{N−1−j} (+), the
    multipliers (+) but the odd ones (−, :data:`vesicle.dynamics.ODD_MULTIPLIERS`: the one
    that pins the centre and the ring model's grading and slip).  Equations: the normal
    rows i ↔ N−i (+), the gauge rows i ↔ N−i (−; a difference of chord terms changes
    sign), the smoothing rows j ↔ N−1−j (+), the constraints (+) but those of the odd
    multipliers (−: the centring, the ring's position and slip rows).
    Returns (target, sign) of each unknown and of each equation.
    """
    return _maps(problem.multipliers(), problem.gauge.extra(n), n)


def _maps(names: tuple[str, ...], n_w: int, n: int):
    """:func:`mirror_maps` for the multipliers ``names`` and ``n_w`` gauge unknowns."""
    m = len(names)
    lam_sign = np.array([-1.0 if k in ODD_MULTIPLIERS else 1.0 for k in names])
    i = np.arange(1, n)
    k = np.arange(n + 1)
    j = np.arange(n_w)
    off_w = 2 * n
    off_lam = off_w + n_w
    y_to = np.concatenate(
        (n - i - 1, n - 1 + (n - k), off_w + (n_w - 1 - j), off_lam + np.arange(m))
    )
    y_sign = np.concatenate((np.ones(n - 1), -np.ones(n + 1), np.ones(n_w), lam_sign))
    e_to = np.concatenate(
        (n - k, n + 1 + (n - i - 1), off_w + (n_w - 1 - j), off_lam + np.arange(m))
    )
    e_sign = np.concatenate((np.ones(n + 1), -np.ones(n - 1), np.ones(n_w), lam_sign))
    return y_to, y_sign, e_to, e_sign


def sector_basis(to: np.ndarray, sign: np.ndarray, parity: int) -> np.ndarray:
    """Orthonormal basis (columns) of the vectors x with x[to] * sign = parity * x."""
    size = to.size
    cols = []
    for a in range(size):
        b = int(to[a])
        if b < a:
            continue
        col = np.zeros(size)
        if b == a:
            if sign[a] == parity:
                col[a] = 1.0
                cols.append(col)
            continue
        col[a] = 1.0 / math.sqrt(2.0)
        col[b] = parity * sign[a] / math.sqrt(2.0)
        cols.append(col)
    return np.array(cols).T


@lru_cache(maxsize=16)
def _sector_projectors(names: tuple[str, ...], n_w: int, n: int, parity: int):
    """(Q_y, Q_eᵀ) of one mirror sector, sparse: the bases of :func:`sector_basis` of the
    unknowns and of the equations, which depend only on the multipliers, the gauge's
    unknowns and N (built once, not at every stability analysis of a branch)."""
    y_to, y_sign, e_to, e_sign = _maps(names, n_w, n)
    return (
        sp.csc_matrix(sector_basis(y_to, y_sign, parity)),
        sp.csr_matrix(sector_basis(e_to, e_sign, parity).T),
    )


def _finite_eigenvalues(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The finite eigenvalues μ of the pencil μ B y = A y (real parts).

    The rows where B vanishes (the gauge, smoothing and constraint rows: algebraic
    equations A₂ y = 0) hold for every finite eigenvector, so y = Z q with Z an
    orthonormal basis of the null space of A₂ (a QR factorisation of A₂ᵀ), and the finite
    eigenvalues are those of the square pencil (A₁ Z, B₁ Z) of the other rows, a third of
    the size here (the multipliers' infinite eigenvalues remain and are filtered out).
    Falls back to the whole pencil if A₂ does not have full row rank."""
    alg = ~np.any(b != 0.0, axis=1)
    n_alg = int(alg.sum())
    if 0 < n_alg < a.shape[1]:
        q, r = sla.qr(a[alg].T, mode="full")
        diag = np.abs(np.diag(r))
        if diag.size and float(diag.min()) > 1e-12 * float(diag.max()):
            z = q[:, n_alg:]
            a, b = a[~alg] @ z, b[~alg] @ z
    alpha, beta = sla.eig(a, b, right=False, homogeneous_eigvals=True)
    finite = np.abs(beta) > 1e-9 * np.abs(alpha)
    return (alpha[finite] / beta[finite]).real


#: the step of the central differences is at most this times the shortest chord squared
STEP_CHORD = 0.2
#: the step of the central difference in c0 (:meth:`FilamentSystem.c0_residual_derivative`;
#: exact at any step, the residual being quadratic in c0)
C0_STEP = 0.5


def jacobian_step(n: int, chord_min: float | None = None) -> float:
    """Step of the central differences.  v_n is a fourth difference, so the relative
    truncation error of a quotient grows like (ε/Δs²)² and its round-off like
    ε_mach/(ε Δs⁴); 1e-8 (240/N)² keeps both small on near-equal chords (tested against
    other steps for 40 ≤ N ≤ 240).  On a grid graded toward a pole the shortest chord
    ``chord_min`` can be far below π/N (1.1e-4 at N = 360 for the point-load gauge), and
    the step is capped at :data:`STEP_CHORD` chord_min² (a relative truncation error of
    a few per cent at that chord; without the cap the step is 0.4 chord_min² at N = 360,
    the corrector of a continuation converged linearly and 600 steps covered 0.03 in ℓ).
    The cap acts below chord_min = 4.5e-4 at N = 120, shorter than any chord of the rod
    states of config/paper.yaml (at least 5.8e-4, v = 0.95)."""
    eps = min(max(1e-8 * (240.0 / n) ** 2, 1e-9), 1e-6)
    if chord_min is not None:
        eps = min(eps, STEP_CHORD * chord_min**2)
    return eps


def linear_stability(
    result: Result,
    eps: float | None = None,
    jac=None,
    *,
    mirror: bool | None = None,
    parities: tuple[int, ...] = (1, -1),
) -> Stability:
    """Eigenvalues of the linearised constrained dynamics at ``result`` (module docstring).

    At a mirror-symmetric state the pencil commutes with the mirror, so it is split into
    its symmetric and antisymmetric halves (the parity of each eigenvalue is that of its
    half, and the cost is a quarter); otherwise the whole pencil is solved and the parity
    left unknown (0).

    Parameters
    ----------
    result : a converged state (any problem: free, rod or ring).
    eps : step of the central differences of the Jacobian (default
        :func:`jacobian_step`).
    jac : the Jacobian of the :class:`vesicle.solvers.FastSystem` rows at this state
        with step ``eps``, if already computed (sparse or dense); else computed here.
    mirror : whether the state is mirror-symmetric, if the caller knows (a state of a
        continuation on the symmetric sector is, to round-off); None: checked on the
        computed matrices (the commutator with the mirror).
    parities : the sectors solved at a mirror-symmetric state (+1, −1 or both): the
        rates of the others are left out (a test function needs one sector).
    """
    problem = result.problem
    jac, b, geo = _pencil(problem, result.contour, result.multipliers, eps, jac)
    n = geo.n
    symmetric = mirror
    if symmetric is None:
        y_to, y_sign, e_to, e_sign = mirror_maps(problem, n)

        # equivariance: J P_y = P_e J (and B), checked on the computed matrices; the
        # signed permutations are applied by indexing (no dense products: they would go
        # through a multithreaded BLAS for nothing)
        def commutator(a):
            right = a[:, y_to] * y_sign  # A P_y
            left = np.empty_like(a)
            left[e_to] = e_sign[:, None] * a  # P_e A
            return float(np.max(np.abs(right - left)))

        scale = float(np.max(np.abs(jac)))
        symmetric = commutator(jac) <= 1e-6 * scale and commutator(b) <= 1e-9
    rates, parity = [], []
    if symmetric:
        for par in parities:
            qy, qe_t = _sector_projectors(problem.multipliers(), problem.gauge.extra(n), n, par)
            if qy.shape[1] != qe_t.shape[0]:
                symmetric = False
                rates, parity = [], []
                break

            def restrict(a, qy=qy, qe_t=qe_t):
                return np.asarray((qy.T @ (qe_t @ a).T).T)

            mu = _finite_eigenvalues(restrict(-jac), restrict(b))
            rates.append(mu)
            parity.append(np.full(mu.size, par))
    if not symmetric:
        rates = [_finite_eigenvalues(-jac, b)]
        parity = [np.zeros(rates[0].size, dtype=int)]
    mu = np.concatenate(rates)
    par = np.concatenate(parity).astype(int)
    order = np.argsort(-mu)
    mu, par = mu[order], par[order]
    margin = 1e-8 * float(np.max(np.abs(mu))) if mu.size else 0.0
    return Stability(rates=mu, parity=par, margin=max(margin, 1e-6))


@dataclass(frozen=True)
class Mode:
    """One eigenvector of the linearised constrained dynamics (:func:`least_stable_mode`):
    its growth rate, the node displacements (δρ, δz) normalised to a largest node
    displacement of 1, and the multipliers' changes that go with them."""

    rate: float
    rho: np.ndarray
    z: np.ndarray
    multipliers: dict[str, float]


def least_stable_mode(result: Result, parity: int = -1, eps: float | None = None) -> Mode:
    """The mode of largest growth rate of one mirror sector (``parity`` +1 symmetric, −1
    antisymmetric) at the mirror-symmetric state ``result``, or of the whole pencil
    (``parity`` 0, any state): the eigenvector of the pencil (:func:`linear_stability`)
    in the unknowns of :class:`vesicle.solvers.FastSystem`."""
    problem = result.problem
    jac, b, geo = _pencil(problem, result.contour, result.multipliers, eps)
    n = geo.n
    if parity:
        y_to, y_sign, e_to, e_sign = mirror_maps(problem, n)
        qy = sector_basis(y_to, y_sign, int(parity))
        qe = sector_basis(e_to, e_sign, int(parity))
    else:
        qy = qe = np.eye(jac.shape[0])
    (alpha, beta), vecs = sla.eig(qe.T @ (-jac) @ qy, qe.T @ b @ qy, homogeneous_eigvals=True)
    finite = np.abs(beta) > 1e-9 * np.abs(alpha)
    if not np.any(finite):
        raise ValueError("no finite eigenvalue in this sector")
    mu = np.where(finite, (alpha / np.where(finite, beta, 1.0)).real, -np.inf)
    k = int(np.argmax(mu))
    y = qy @ vecs[:, k].real
    lay = Layout(n, problem.multipliers(), problem.gauge)
    d_rho, d_z, _, d_lam = lay.unpack(y)
    scale = float(np.max(np.hypot(d_rho, d_z)))
    return Mode(
        rate=float(mu[k]),
        rho=d_rho / scale,
        z=d_z / scale,
        multipliers={key: float(val) / scale for key, val in d_lam.items()},
    )


# ----------------------------------------------------------------------------------------
# a filament problem as a continuation system, in one mirror sector or in the whole space
# ----------------------------------------------------------------------------------------
#: tolerance of the (scaled) gauge and constraint rows of a continuation point
ROW_TOL = 1e-10

#: the stability results kept per system (test functions, reductions and locations reuse
#: them)
STABILITY_CACHE = 32


def _basis_map(q: sp.spmatrix) -> tuple[np.ndarray, np.ndarray]:
    """(the basis vector each row of the sector basis ``q`` belongs to, −1 if none; its
    weight there): a sector basis has at most one entry per row."""
    csr = sp.csr_matrix(q)
    counts = np.diff(csr.indptr)
    if np.any(counts > 1):
        raise ValueError("a sector basis has at most one entry per row")
    target = np.full(csr.shape[0], -1)
    weight = np.zeros(csr.shape[0])
    rows = np.flatnonzero(counts)
    target[rows] = csr.indices[csr.indptr[rows]]
    weight[rows] = csr.data[csr.indptr[rows]]
    return target, weight


class OutOfTime(RuntimeError):
    """The wall-time budget of a continuation run is spent (makes every solve fail)."""


class FilamentSystem:
    r"""The steady problem of a vesicle held by a filament (the rod's pole separation or
    the ring's equator radius, λ) as a :class:`vesicle.continuation.System` in λ.

    The unknowns are those of :class:`vesicle.solvers.FastSystem` at inv_dt = 0 (nodes,
    gauge unknowns, σ, p, the filament force, the centring multiplier).  With
    ``sector="symmetric"`` they are restricted to their mirror-symmetric combinations,
    x = Q_yᵀ y, and the equations to the symmetric combinations of the rows,
    F_s(x, λ) = Q_eᵀ F(Q_y x, λ), Q_y, Q_e the orthonormal bases of the symmetric sectors
    of :func:`mirror_maps`.  At a symmetric state F is symmetric, so F_s = 0 is the whole
    steady problem there; the restriction removes the centring multiplier and the
    antisymmetric directions, so a symmetry-breaking bifurcation is not a singularity of
    the continuation (it is a zero of the antisymmetric growth rate, a test function) and
    the branch followed stays symmetric to round-off.  With ``sector="full"`` x = y
    (asymmetric states; the centring multiplier, :data:`vesicle.dynamics.CENTRE`, fixes
    the translation).  Only the filament's constraint row depends on λ (``geometry − λ``),
    so F_λ is exact and one system serves every λ.

    Parameters
    ----------
    problem : the problem at a reference λ (``problem.<param>`` set).
    n : grid intervals N.
    tol : steady-state tolerance on max |v_n|.
    param : the Problem field λ sets (``rod`` or ``ring``).
    load : the multiplier of its constraint (``rod_force`` or ``ring_force``).
    sector : ``symmetric`` or ``full``.
    jump_tol : largest distance (R0) a node may land from its predicted position.
    gauge_tol : tolerance of the gauge rows (the constraint rows keep :data:`ROW_TOL`).
    """

    def __init__(
        self,
        problem: Problem,
        n: int,
        tol: float,
        *,
        param: str,
        load: str,
        sector: str = "symmetric",
        jump_tol: float = 0.05,
        gauge_tol: float = ROW_TOL,
    ):
        self.n = int(n)
        self.tol = float(tol)
        self.param = param
        self.load = load
        self.sector = sector
        self.jump_tol = float(jump_tol)
        self.gauge_tol = float(gauge_tol)
        self.problem = problem
        self.gauge = problem.gauge
        self.lam_ref = float(getattr(problem, param))
        self.sysm = FastSystem(self.problem, self.n)
        lay = self.lay = self.sysm.lay
        y_to, y_sign, e_to, e_sign = mirror_maps(self.problem, self.n)
        if sector == "symmetric":
            self.qy = sp.csc_matrix(sector_basis(y_to, y_sign, 1))
            self.qe = sp.csc_matrix(sector_basis(e_to, e_sign, 1))
        else:
            self.qy = sp.identity(lay.size, format="csc")
            self.qe = sp.identity(lay.size, format="csc")
        self.qe_t = sp.csr_matrix(self.qe.T)
        self._e_map = _basis_map(self.qe)
        self._y_map = _basis_map(self.qy)
        # the antisymmetric sectors (null vectors of symmetry-breaking branch points)
        self.qy_anti = sp.csc_matrix(sector_basis(y_to, y_sign, -1))
        self.qe_anti = sp.csc_matrix(sector_basis(e_to, e_sign, -1))
        self.i_load = lay.n_local + lay.names.index(load)
        self.load_scale = constraint_scale(self.problem, load)
        f_lam = np.zeros(lay.size)
        f_lam[self.i_load] = -1.0 / self.load_scale
        self.f_lam = self.qe_t @ f_lam
        # the reduced unknowns made of node coordinates: weight 1/√N (an rms displacement)
        coords = np.asarray(self.qy[: lay.off_w].getnnz(axis=0)).ravel() > 0
        self.x_weight = np.where(coords, 1.0 / math.sqrt(self.n), 0.0)
        self.deadline = math.inf
        self.expired = False
        self.last_reason = ""
        self.stability_on = False
        self._state_cache: tuple | None = None
        self._jac_cache: tuple | None = None
        self._stab: dict[bytes, dict[int, tuple]] = {}
        self.system = System(self.residual, self.jacobian, self.norm)

    # --- states -------------------------------------------------------------------------
    def pack(self, rho, z, lam: dict) -> np.ndarray:
        """x of a contour and its multipliers (the filament force defaults to 0)."""
        lam = {self.load: 0.0, **dict.fromkeys(ODD_MULTIPLIERS, 0.0), **dict(lam)}
        lam = {k: lam[k] for k in self.lay.names}
        return self.qy.T @ self.lay.pack(np.asarray(rho), np.asarray(z), lam)

    def x_of(self, result: Result) -> np.ndarray:
        return self.pack(result.contour.rho, result.contour.z, result.multipliers)

    def unpack(self, x: np.ndarray):
        """(ρ, z, multipliers) of x."""
        rho, z, _, lam = self.lay.unpack(self.qy @ x)
        rho[0] = rho[-1] = 0.0
        return rho, z, lam

    def lift(self, x: np.ndarray) -> np.ndarray:
        """The unknowns y of the whole space for x."""
        return np.asarray(self.qy @ x).ravel()

    def _state(self, x: np.ndarray, lam: float):
        c = self._state_cache
        if c is not None and c[0] == lam and np.array_equal(c[1], x):
            return c[2:]
        y = self.qy @ x
        f, geo, vn = self.sysm.residual(y, y, 0.0)
        f[self.i_load] += (self.lam_ref - lam) / self.load_scale
        self._state_cache = (lam, x.copy(), y, f, geo, vn)
        return y, f, geo, vn

    # --- the System callbacks -------------------------------------------------------------
    def residual(self, x: np.ndarray, lam: float) -> np.ndarray:
        if time.perf_counter() > self.deadline:
            self.expired = True
            raise OutOfTime("wall-time budget reached")
        return self.qe_t @ self._state(x, lam)[1]

    def full_jacobian(self, x: np.ndarray, lam: float):
        """F_y of the whole space at x (sparse); the last one is kept, for the stability
        analysis of the same state (:meth:`stability`)."""
        c = self._jac_cache
        if c is not None and c[0] == lam and np.array_equal(c[1], x):
            return c[2]
        y, f, geo, _ = self._state(x, lam)
        eps = jacobian_step(self.n, float(np.min(geo.chords)))
        # a tied ring off the mirror symmetry (the whole space): with the tie's derivative
        # (vesicle.ring_models.RingRows.tie_derivative), so that Newton's method converges
        # quadratically there
        exact = self.sector == "full"
        jac = self.sysm.jacobian(y, y, 0.0, f[: self.lay.n_local], geo, eps=eps, exact_tie=exact)
        self._jac_cache = (lam, x.copy(), jac)
        return jac

    def jacobian(self, x: np.ndarray, lam: float):
        """F_x in the system's sector, Q_eᵀ F_y Q_y, and F_λ.  Every unknown and every
        equation of the whole space belongs to one basis vector of a sector (with weight
        1 or ±1/√2) or to none, so the restriction maps each stored entry of F_y to one
        entry (or none) of F_x: no sparse products."""
        jac = self.full_jacobian(x, lam)
        if self.sector == "full":
            return jac, self.f_lam
        coo = jac.tocoo()
        p, q = self._e_map[0][coo.row], self._y_map[0][coo.col]
        keep = (p >= 0) & (q >= 0)
        data = (coo.data * self._e_map[1][coo.row] * self._y_map[1][coo.col])[keep]
        shape = (self.qe.shape[1], self.qy.shape[1])
        return sp.csc_matrix((data, (p[keep], q[keep])), shape=shape), self.f_lam

    def norm(self, f_s: np.ndarray) -> float:
        """The criterion of :func:`vesicle.solvers.fast` as one number (≤ 1: converged):
        max|v_n| against the tolerance (or the round-off level, measured as ``fast``
        does when the residual is within a factor 10 of it), the gauge rows against
        ``gauge_tol`` (or their round-off level, :meth:`vesicle.gauge.Gauge.roundoff`, on
        grids with very short chords) and the scaled constraint rows against
        :data:`ROW_TOL`."""
        f = self.qe @ f_s
        nn = self.n + 1
        nl = self.lay.n_local
        vn = float(np.max(np.abs(f[:nn])))
        gauge = float(np.max(np.abs(f[nn:nl]))) if nl > nn else 0.0
        cons = float(np.max(np.abs(f[nl:]))) if f.size > nl else 0.0
        if not (math.isfinite(vn) and math.isfinite(gauge) and math.isfinite(cons)):
            return math.inf
        c = self._state_cache
        chord_min = float(np.min(c[4].chords)) if c is not None else None
        tol = effective_tol(self.tol, self.n, chord_min)
        if c is not None and tol < vn <= 10.0 * tol:
            with contextlib.suppress(*CALLBACK_ERRORS):
                tol = max(tol, 2.0 * roundoff_noise(self.sysm, c[2], c[5]))
        gauge_tol = self.gauge_tol
        if c is not None and gauge > gauge_tol:
            size = max(float(np.max(np.abs(c[4].rho))), float(np.max(np.abs(c[4].z))))
            gauge_tol = max(gauge_tol, self.gauge.roundoff(chord_min, size))
        return max(vn / tol, gauge / gauge_tol, cons / ROW_TOL)

    def check(self, new: Point, prev: Point) -> str | None:
        """Why a new continuation point is refused (None: accepted): the wall-time budget,
        a bad shape (:func:`vesicle.solvers.bad_shape`), poles that touch, or a corrector
        that landed farther than ``jump_tol`` from the prediction (another branch)."""
        reason = self._check(new, prev)
        if reason:
            self.last_reason = reason
        return reason

    def _check(self, new: Point, prev: Point) -> str | None:
        if self.expired:
            return "wall-time budget reached"
        try:
            rho, z, _ = self.unpack(new.x)
            geo = Geometry(rho, z)
            bad = bad_shape(geo, self.gauge)
            if bad:
                return bad
            if geo.pole_distance <= 0.0:
                return "poles in contact"
            pred = prev.y + (new.s - prev.s) * prev.tangent
            rho_p, z_p, _ = self.unpack(pred[:-1])
            jump = float(np.max(np.hypot(rho - rho_p, z - z_p)))
        except CALLBACK_ERRORS as exc:
            return f"{type(exc).__name__}: {exc}"
        if jump > self.jump_tol:
            return f"the corrector landed {jump:.3g} R0 from the prediction"
        return None

    # --- what is stored ---------------------------------------------------------------------
    def result(self, x: np.ndarray, lam: float, steps: int = 0, wall: float = 0.0) -> Result:
        """The converged state x at λ as a :class:`vesicle.solvers.Result`."""
        vn = self._state(x, lam)[3]
        rho, z, mult = self.unpack(x)
        return Result(
            contour=Contour(rho, z),
            problem=replace(self.problem, **{self.param: float(lam)}),
            multipliers={k: float(val) for k, val in mult.items()},
            method="fast",
            status="converged",
            residual=float(np.max(np.abs(vn))),
            steps=int(steps),
            sim_time=0.0,
            wall_time=wall,
            tol=self.tol,
        )

    def stability(
        self, x: np.ndarray, lam: float, parities: tuple[int, ...] = (1, -1)
    ) -> Stability | None:
        """:func:`linear_stability` of the state (None if it fails), cached per mirror
        sector: on the symmetric sector the state is mirror-symmetric and ``parities``
        says which sectors are wanted (each solved once per state); on all states the
        whole pencil."""
        key = np.append(x, lam).tobytes()
        have = self._stab.setdefault(key, {})
        if len(self._stab) > STABILITY_CACHE:
            self._stab.pop(next(iter(self._stab)))
        symmetric = self.sector == "symmetric"
        wanted = tuple(parities) if symmetric else (0,)
        missing = tuple(p for p in wanted if p not in have)
        if missing:
            try:
                res = self.result(x, lam)
                # a tied ring off the mirror symmetry: the pencil needs the tie's derivative
                tied = res.multipliers.get(ring_models.SLIP, 0.0) != 0.0
                st = linear_stability(
                    res,
                    None,
                    None if tied else self.full_jacobian(x, lam),
                    mirror=symmetric,
                    parities=missing if symmetric else (1, -1),
                )
            except CALLBACK_ERRORS:
                return None
            for p in missing:
                sel = st.parity == p
                have[p] = (st.rates[sel], st.parity[sel], st.margin)
        parts = [have[p] for p in wanted]
        mu = np.concatenate([r for r, _, _ in parts])
        par = np.concatenate([q for _, q, _ in parts])
        order = np.argsort(-mu)
        return Stability(rates=mu[order], parity=par[order], margin=max(m for *_, m in parts))

    def rate_test(self, which: str):
        """A test function: the growth rate ``which`` (a :class:`Stability` property),
        from the one mirror sector it needs."""
        parities = {"growth_rate_symmetric": (1,), "growth_rate_antisymmetric": (-1,)}
        need = parities.get(which, (1, -1))

        def fn(p: Point) -> float:
            st = self.stability(p.x, p.lam, need)
            return math.nan if st is None else float(getattr(st, which))

        return fn

    def stability_reduction(self, x: np.ndarray, lam: float) -> dict[str, float]:
        """The growth rates and stability flags of x, for a reduction (empty if the
        stability is off or fails)."""
        if not self.stability_on:
            return {}
        st = self.stability(x, lam)
        if st is None:
            return {}
        return {
            "growth_rate": st.growth_rate,
            "growth_rate_symmetric": st.growth_rate_symmetric,
            "growth_rate_antisymmetric": st.growth_rate_antisymmetric,
            "stable": float(st.stable),
            "stable_symmetric": float(st.stable_symmetric),
        }

    def scalars(self, geo: Geometry, lam: dict) -> dict[str, float]:
        """The family's own scalars of a continuation point (the filament's force and
        shape measures), added by :meth:`reduce`; none here."""
        return {}

    def reduce(self, x: np.ndarray, lam_value: float) -> dict[str, float]:
        """The scalars stored per continuation point: the energy, σ, p and the pole
        distance, the family's :meth:`scalars` and the growth rates."""
        out = {"time": time.perf_counter()}
        try:
            rho, z, lam = self.unpack(x)
            geo = Geometry(rho, z)
            out.update(
                energy=geo.energy(self.problem.c0),
                sigma=float(lam.get("sigma", self.problem.tension)),
                pressure=float(lam.get("pressure", self.problem.pressure)),
                pole_distance=geo.pole_distance,
            )
            out.update(self.scalars(geo, lam))
        except CALLBACK_ERRORS:
            pass
        out.update(self.stability_reduction(x, lam_value))
        return out

    def stepped_settings(
        self,
        step_max: float,
        step_min: float,
        locate_tol: float,
        max_points: int,
        max_newton: int,
        **kw,
    ) -> Settings:
        """:meth:`settings` with the family's step bounds (first step half the largest),
        Newton budget (3 iterations the step control's target), location tolerance and
        point budget, updated by ``kw``."""
        base = {
            "ds": 0.5 * step_max,
            "ds_min": step_min,
            "ds_max": step_max,
            "max_newton": max_newton,
            "target_newton": 3,
            "locate_tol": locate_tol,
            "max_steps": max_points,
        }
        base.update(kw)
        return FilamentSystem.settings(self, **base)

    def settings(self, **kw) -> Settings:
        """Continuation settings on this system's weights and tolerance (``kw`` must give
        the steps)."""
        base = {
            "mode": "arclength",
            "newton": "full",
            "tol": 1.0,
            "x_weight": self.x_weight,
            "lam_weight": 1.0,
        }
        base.update(kw)
        return Settings(**base)

    def branch_derivative(
        self, x: np.ndarray, lam: float, fn: Callable[[Geometry], float], h: float = 1e-4
    ) -> float:
        r"""d fn/dλ along the branch through the converged state x: the tangent
        x_λ = −F_x⁻¹ F_λ (one sparse solve with the Jacobian at x) and the central
        difference [fn(x + h x_λ) − fn(x − h x_λ)]/(2h) of ``fn`` on the shapes of the
        linear prediction.  The chain rule makes this d fn(x(λ))/dλ to O(h²) (the
        curvature of the branch enters only at that order), without solving the
        neighbouring states.  NaN if the Jacobian is singular or a shape is bad."""
        try:
            f_x, f_lam = self.jacobian(x, lam)
            dx = factorised(f_x).solve(-np.asarray(f_lam))
            if not np.all(np.isfinite(dx)):
                return math.nan
            vals = []
            for sign in (1.0, -1.0):
                rho, z, _ = self.unpack(x + sign * h * dx)
                vals.append(float(fn(Geometry(rho, z))))
        except CALLBACK_ERRORS:
            return math.nan
        return (vals[0] - vals[1]) / (2.0 * h)

    # --- the reduced volume as a second parameter (vesicle.traced_boundaries) -------------
    def set_volume(self, v: float) -> None:
        """Hold the reduced volume at v: the problem (and its FastSystem's) becomes the one
        at v, so the volume row is V/(v V_sphere) − 1, exactly the steady problem at v;
        the cached states, Jacobians and stability results are dropped when v changes."""
        v = float(v)
        if self.problem.v == v:
            return
        self.problem = replace(self.problem, v=v)
        self.sysm.problem = self.problem
        self._state_cache = None
        self._jac_cache = None
        self._stab.clear()

    @property
    def i_volume(self) -> int:
        """The row of the volume constraint in the whole space."""
        return self.lay.n_local + self.lay.names.index("pressure")

    def volume_derivative(self, x: np.ndarray, lam: float) -> np.ndarray:
        """∂F/∂v of the continuation residual at (x, λ), exact: only the volume row
        (V − v V_sphere)/(v V_sphere) depends on v, with derivative −V/(v² V_sphere)."""
        geo = self._state(x, lam)[2]
        d = np.zeros(self.lay.size)
        d[self.i_volume] = -geo.volume / (self.problem.v**2 * VOLUME_SPHERE)
        return self.qe_t @ d

    # --- the spontaneous curvature as a second parameter (vesicle.traced_boundaries) -----
    def set_c0(self, c0: float) -> None:
        """Hold the spontaneous curvature at c0 (Eq. 1): the problem (and its FastSystem's)
        becomes the one at c0; the cached states, Jacobians and stability results are
        dropped when c0 changes."""
        c0 = float(c0)
        if self.problem.c0 == c0:
            return
        self.problem = replace(self.problem, c0=c0)
        self.sysm.problem = self.problem
        self._state_cache = None
        self._jac_cache = None
        self._stab.clear()

    def c0_residual_derivative(self, y: np.ndarray) -> np.ndarray:
        """∂F/∂c0 of the whole-space residual at the whole state y.  c0 enters the normal
        velocity only through 2 c0 C1 C2 − ½ c0² H (:func:`vesicle.dynamics.bending_velocity`),
        a quadratic in c0, so the central difference over ± :data:`C0_STEP` is its exact
        derivative (to round-off); the filament's load term does not depend on c0."""
        out = []
        for sign in (1.0, -1.0):
            self.sysm.problem = replace(self.problem, c0=self.problem.c0 + sign * C0_STEP)
            try:
                out.append(self.sysm.residual(y, y, 0.0)[0])
            finally:
                self.sysm.problem = self.problem
        return (out[0] - out[1]) / (2.0 * C0_STEP)

    def c0_derivative(self, x: np.ndarray, lam: float) -> np.ndarray:
        """∂F/∂c0 of the continuation residual at (x, λ) (:meth:`c0_residual_derivative`
        restricted to the sector)."""
        return self.qe_t @ self.c0_residual_derivative(self.qy @ x)

    def jacobian_at(self, y: np.ndarray) -> sp.csc_matrix:
        """F_y of the whole space at any whole-space state y (also mirror-asymmetric, off
        the sector), with the step :meth:`full_jacobian` uses; not cached."""
        f, geo, _ = self.sysm.residual(y, y, 0.0)
        eps = jacobian_step(self.n, float(np.min(geo.chords)))
        return self.sysm.jacobian(y, y, 0.0, f[: self.lay.n_local], geo, eps=eps)

    def point_at(self, x: np.ndarray, lam: float) -> Point | None:
        """The continuation point at the converged state x, λ (its tangent, F_x and F_λ),
        or None if Newton's method from x does not converge there."""
        b = continue_branch(self.system, x, float(lam), self.settings(max_steps=0))
        return b.last

    def lift_point(self, sym: FilamentSystem, p: Point) -> Point:
        """A point of the mirror-symmetric system ``sym`` as a point of this whole-space
        system: x, the tangent and F_x of the whole space (for branch switching along an
        antisymmetric null vector)."""
        x = self.pack(*sym.unpack(p.x))
        t_x = sym.lift(p.tangent[:-1])
        tangent = np.append(t_x, p.tangent[-1])
        jac, f_lam = self.system.linearise(x, p.lam)
        return Point(
            x=x,
            lam=p.lam,
            tangent=tangent,
            row=np.append(self.x_weight**2 * t_x, tangent[-1]),
            jac=jac,
            f_lam=f_lam,
            orientation=p.orientation,
            newton=0,
            s=0.0,
        )

    def solve_at(self, x: np.ndarray, lam: float, **kw) -> np.ndarray | None:
        """The state at exactly λ by Newton's method from x (None if it does not
        converge)."""
        b = continue_branch(self.system, x, float(lam), self.settings(max_steps=0, **kw))
        return None if b.x is None or b.lam.size == 0 else b.x[0]
