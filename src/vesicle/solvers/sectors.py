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
and the equations of :class:`vesicle.solvers.integrators.FastSystem` onto themselves
(:func:`mirror_maps`), and :func:`sector_basis` spans a sector, for the continuation
systems restricted to symmetric states and for branch switching along an
antisymmetric null vector.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from vesicle.model import ring_models
from vesicle.model.dynamics import ODD_MULTIPLIERS, Problem
from vesicle.model.geometry import Contour, Geometry
from vesicle.solvers.integrators import (
    FastSystem,
    Layout,
    Result,
)

__all__ = [
    "Mode",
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
    the unknowns and rows of :class:`vesicle.solvers.integrators.FastSystem` (the gauge's included);
    ``jac``, if given, is J at this state, already computed (a continuation point's,
    :meth:`FilamentSystem.full_jacobian`; a tied ring's at a mirror-symmetric state);
    else J by central differences of step ``eps`` (default :func:`jacobian_step`) and,
    for a tied ring off the mirror-symmetric states, the tie's own derivative
    (:meth:`vesicle.model.ring_models.RingRows.tie_derivative`)."""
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
    (:mod:`vesicle.model.ring_models`): the steady row t_ρ(m) times −F (the linearisation of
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
    multipliers (+) but the odd ones (−, :data:`vesicle.model.dynamics.ODD_MULTIPLIERS`: the one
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
    jac : the Jacobian of the :class:`vesicle.solvers.integrators.FastSystem` rows at this state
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
    in the unknowns of :class:`vesicle.solvers.integrators.FastSystem`."""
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
