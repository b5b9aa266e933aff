r"""Two-parameter continuation: curves of special points of F(x, λ, μ) = 0 traced in μ.

A branch of F(x, λ) = 0 in λ has isolated special points (a fold, a symmetry-breaking
branch point, a zero of a scalar, two branches with equal energies).  As a second parameter
μ varies, each moves along a curve in the (μ, λ) plane.  Here each such curve is the branch
of an *extended system* G(z, μ) = 0, z = (x, λ) or (x_a, x_b, λ), followed in μ by the
one-parameter engine (:func:`vesicle.numerics.continuation.continue_branch`: pseudo-arclength,
sparse bordered corrector, targets, folds in μ).  The module knows nothing about vesicles:
a :class:`Family` supplies F, its sparse Jacobian and ∂F/∂μ; a :class:`JacobianBlock` the
matrix whose singularity is sought.

Minimally augmented system (Govaerts 2000, Ch. 3 (bordered matrices) and the minimally
extended systems of fold and branch-point curves; Kuznetsov 2004, Ch. 10)
    Let A(x, λ, μ) be an m × m matrix, singular at the special point: F_x itself for a
    fold, or one symmetry block Lᵀ J R of the Jacobian J of the whole space (its
    mirror-antisymmetric block for a symmetry-breaking branch point of a symmetric branch:
    there the antisymmetric growth rate of −J y = μ B y is zero exactly where that block
    is singular).  With borders b, c ∈ Rᵐ the bordered system

        [[A, b], [cᵀ, 0]] [w; g] = [0; 1]

    defines a scalar g(x, λ, μ), regular as long as b and c are not orthogonal to the left
    and right null vectors, that vanishes exactly where A is singular (then w spans its
    null space).  The curve is G = [F; g] = 0 in z = (x, λ), one equation and one unknown
    more than F.  Its derivatives need no second derivatives of F: with ψ from the
    transposed system [[Aᵀ, c], [bᵀ, 0]] [ψ; g] = [0; 1] (the same LU),

        g_z = −ψᵀ A_z w,

    and for A = Lᵀ J(P x) R, with u = R w and l = L ψ,
    ∇_x (ψᵀ A w) = Pᵀ (∂_ε J(P x + ε u))ᵀ l, one directional difference of the Jacobian
    (the symmetry of second derivatives turns the derivative of the bilinear form into
    the transposed directional derivative of J), and ψᵀ A_λ w, ψᵀ A_μ w from the parameter
    derivatives of J u (supplied, or by mixed central differences of the residual).
    Between steps the borders are replaced by the latest w and ψ (Govaerts' update), which
    keeps the bordered matrix well conditioned along the whole curve: :func:`trace` runs
    the engine in pieces of ``refresh_every`` steps and refreshes the borders between them.

Conditions (zeros of a scalar along a branch)
    G = [F(x, λ, μ); h(x, λ, μ)] with h a smooth scalar (a multiplier, a distance): the
    curve of the zero of a test function, e.g. a force that vanishes, followed in μ.

Crossings (two states with equal scalars)
    z = (x_a, x_b, λ), G = [F_a(x_a, λ, μ); F_b(x_b, λ, μ); s_a(x_a, λ, μ) − s_b(x_b, λ, μ)]:
    two solutions of two families at the same (λ, μ) whose scalars (energies) are equal,
    the curve of a first-order transition.

Symmetry-breaking pitchfork: which way the new branch leaves
    At a branch point of a symmetric branch (the antisymmetric block singular: right null
    vector φ, left ψ, both antisymmetric) the bifurcating branch is
    y = y* + a φ + a² w₂ + ..., λ = λ* + c a² + ..., with (the Lyapunov–Schmidt
    reduction of a Z₂-symmetric pitchfork, e.g. Kuznetsov 2004)

        w₂ = −½ A_s⁻¹ B(φ, φ),
        c = −[ψᵀ B(φ, w₂) + ⅙ ψᵀ C(φ, φ, φ)] / ψᵀ B(φ, y_λ),

    B and C the second and third derivatives of F (B(φ, φ) is symmetric, so A_s, the
    regular symmetric block, solves for w₂), y_λ the tangent of the symmetric branch.
    c > 0: the new branch exists on the side λ > λ* (supercritical in the direction of
    growing λ); c < 0: λ < λ*.  :func:`pitchfork_coefficient` evaluates c by central
    differences of F along φ, w₂ and y_λ (a dozen residuals, no Jacobian).

References
    W. J. F. Govaerts, *Numerical Methods for Bifurcations of Dynamical Equilibria*, SIAM
    (2000).  Yu. A. Kuznetsov, *Elements of Applied Bifurcation Theory*, 3rd ed., Springer
    (2004).  E. L. Allgower and K. Georg, *Numerical Continuation Methods*, Springer (1990).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp

from vesicle.numerics.continuation import (
    Branch,
    Check,
    Reduce,
    Settings,
    SpecialPoint,
    System,
    TestFunction,
    bordered,
    continue_branch,
    factorised,
    max_abs,
    null_vector,
)

__all__ = [
    "Condition",
    "Conditioned",
    "Crossing",
    "Family",
    "JacobianBlock",
    "MinimallyAugmented",
    "join_branches",
    "pitchfork_coefficient",
    "trace",
    "trace_both",
]


@dataclass(frozen=True)
class Family:
    """F(x, λ, μ) = 0, x ∈ Rⁿ: a family of one-parameter problems (λ) with a second
    parameter μ.

    Parameters
    ----------
    residual : ``residual(x, lam, mu) -> F`` (n,).
    jacobian : ``jacobian(x, lam, mu) -> (F_x, F_lam, F_mu)``: F_x a scipy.sparse (n, n)
        matrix, F_lam and F_mu (n,) vectors.
    norm : the residual norm of F (what the corrector drives below 1 once the extended
        system's norm has been divided by the tolerance: see the ``norm`` of each system).
    """

    residual: Callable[[np.ndarray, float, float], np.ndarray]
    jacobian: Callable[[np.ndarray, float, float], tuple]
    norm: Callable[[np.ndarray], float] = max_abs


@dataclass(frozen=True)
class JacobianBlock:
    """A(x, λ, μ) = Lᵀ J(P x, λ, μ) R: a block of the Jacobian J of a residual of the whole
    state Y = P x (module docstring).

    Parameters
    ----------
    jacobian : ``jacobian(Y, lam, mu) -> J`` (N, N) sparse, at any whole state Y (also off
        the continuation's subspace: the directional difference leaves it).
    lift : P (N, n), the whole state of the continuation unknowns x; None: Y = x.
    left, right : L, R (N, m): the bases of the block's rows and columns; None: identity.
    parameter_derivative : ``fn(Y, lam, mu, u) -> (J_lam u, J_mu u)``, the derivatives of
        J u in the two parameters; None: mixed central differences of ``residual``.
    residual : ``residual(Y, lam, mu)``, the whole residual (for the default above).
    step : the directional difference of J moves Y by ``step`` in its largest entry.
    central : central (two Jacobians) instead of forward (one more) directional
        differences.
    param_step : step of the mixed differences in λ and μ (relative to max(1, |λ|)).
    """

    jacobian: Callable[[np.ndarray, float, float], sp.spmatrix]
    lift: sp.spmatrix | None = None
    left: sp.spmatrix | None = None
    right: sp.spmatrix | None = None
    parameter_derivative: Callable | None = None
    residual: Callable[[np.ndarray, float, float], np.ndarray] | None = None
    step: float = 1e-6
    central: bool = False
    param_step: float = 1e-5

    def whole(self, x: np.ndarray) -> np.ndarray:
        return x if self.lift is None else np.asarray(self.lift @ x).ravel()

    def _right(self, w: np.ndarray) -> np.ndarray:
        return w if self.right is None else np.asarray(self.right @ w).ravel()

    def _left(self, psi: np.ndarray) -> np.ndarray:
        return psi if self.left is None else np.asarray(self.left @ psi).ravel()

    def restrict(self, jac: sp.spmatrix) -> sp.csc_matrix:
        """Lᵀ J R."""
        a = sp.csc_matrix(jac)
        if self.right is not None:
            a = a @ self.right
        if self.left is not None:
            a = sp.csc_matrix(self.left.T) @ a
        return sp.csc_matrix(a)

    def matrix(self, x: np.ndarray, lam: float, mu: float) -> sp.csc_matrix:
        """A at (x, λ, μ)."""
        return self.restrict(self.jacobian(self.whole(x), lam, mu))

    def bilinear_gradient(
        self, x: np.ndarray, lam: float, mu: float, w: np.ndarray, psi: np.ndarray
    ) -> tuple[np.ndarray, float, float]:
        """The derivatives of ψᵀ A(x, λ, μ) w (w, ψ held fixed) in x, λ and μ: one
        forward directional difference of J along u = R w (module docstring) and the
        parameter derivatives of J u."""
        y = self.whole(x)
        u = self._right(w)
        l_vec = self._left(psi)
        size = float(np.max(np.abs(u)))
        if size == 0.0:
            raise ArithmeticError("zero right vector of the block")
        eps = self.step * max(1.0, float(np.max(np.abs(y)))) / size
        j1 = sp.csc_matrix(self.jacobian(y + eps * u, lam, mu))
        if self.central:
            j0 = sp.csc_matrix(self.jacobian(y - eps * u, lam, mu))
            grad_y = np.asarray((j1 - j0).T @ l_vec).ravel() / (2.0 * eps)
        else:
            j0 = sp.csc_matrix(self.jacobian(y, lam, mu))
            grad_y = np.asarray((j1 - j0).T @ l_vec).ravel() / eps
        grad_x = grad_y if self.lift is None else np.asarray(self.lift.T @ grad_y).ravel()
        if self.parameter_derivative is not None:
            d_lam, d_mu = self.parameter_derivative(y, lam, mu, u)
        else:
            d_lam, d_mu = self._mixed(y, lam, mu, u, eps)
        return grad_x, float(l_vec @ d_lam), float(l_vec @ d_mu)

    def _mixed(self, y, lam, mu, u, eps):
        """J_λ u and J_μ u by mixed central differences of the residual."""
        if self.residual is None:
            raise ValueError("JacobianBlock needs parameter_derivative or residual")
        r = self.residual

        def mixed(d_lam: float, d_mu: float, h: float):
            return (
                r(y + eps * u, lam + d_lam, mu + d_mu)
                - r(y - eps * u, lam + d_lam, mu + d_mu)
                - r(y + eps * u, lam - d_lam, mu - d_mu)
                + r(y - eps * u, lam - d_lam, mu - d_mu)
            ) / (4.0 * eps * h)

        h_lam = self.param_step * max(1.0, abs(lam))
        h_mu = self.param_step * max(1.0, abs(mu))
        return mixed(h_lam, 0.0, h_lam), mixed(0.0, h_mu, h_mu)


def _unit(a: np.ndarray) -> np.ndarray:
    return a / float(np.linalg.norm(a))


class MinimallyAugmented:
    """The minimally augmented system G = [F; g] of a singular block (module docstring):
    z = (x, λ), the parameter μ.

    Parameters
    ----------
    family : F and its derivatives.
    block : the matrix A whose singularity the curve follows.
    borders : (b, c), each of length m; default from :meth:`refresh` at the start.
    g_tol : |g| ≤ g_tol · s counts as met, s measured at each :meth:`refresh`: with
        ``scale="gradient"`` s = ‖∇_z g‖ (g_tol a first-order distance to the zero set of
        g in the units of z: for a fold, where λ is quadratic along the branch), with
        ``scale="branch"`` s = |dg/dλ| along the branch of F at fixed μ, the tangent
        x_λ = −F_x⁻¹ F_λ (g_tol a bound on the error in λ: for a block whose singularity
        the branch crosses transversally, F_x regular).  Where the
        round-off of g is larger (a Jacobian by differences), ``noise_factor`` times that
        level counts instead: it is measured at every refresh as the spread of g over
        ``noise_probes`` states whose entries are moved by a few units in their last place
        (relative to s; it changes along a curve with the slope of g).
    """

    def __init__(
        self,
        family: Family,
        block: JacobianBlock,
        borders: tuple[np.ndarray, np.ndarray] | None = None,
        *,
        g_tol: float = 1e-10,
        scale: str = "gradient",
        noise_probes: int = 3,
        noise_factor: float = 10.0,
    ):
        if scale not in ("gradient", "branch"):
            raise ValueError(f"scale must be 'gradient' or 'branch', not {scale!r}")
        self.scale = scale
        self.family = family
        self.block = block
        self.g_tol = float(g_tol)
        self.noise_probes = int(noise_probes)
        self.noise_factor = float(noise_factor)
        self.noise = None  # round-off of g over its scale, measured at each refresh
        self.b = None if borders is None else _unit(np.asarray(borders[0], float))
        self.c = None if borders is None else _unit(np.asarray(borders[1], float))
        self.g_scale = 1.0
        self._last: tuple | None = None
        self.system = System(self.residual, self.jacobian, self.norm)

    # --- the test function ----------------------------------------------------------------
    def _borders_for(self, a: sp.csc_matrix) -> None:
        """Borders from the approximate right and left null vectors of A
        (:func:`vesicle.numerics.continuation.null_vector` of A and of Aᵀ)."""
        self.c = null_vector(a)
        self.b = null_vector(sp.csc_matrix(a.T))

    def test(self, x: np.ndarray, lam: float, mu: float):
        """(g, w, ψ) at (x, λ, μ): one scaled LU of the bordered A
        (:class:`~vesicle.numerics.continuation.ScaledLU`), two solves (cached for the last
        point)."""
        key = (float(lam), float(mu), x.tobytes())
        if self._last is not None and self._last[0] == key:
            return self._last[1]
        a = self.block.matrix(x, lam, mu)
        if self.b is None or self.c is None:
            self._borders_for(a)
        m = a.shape[0]
        lu = factorised(bordered(a, self.b, np.append(self.c, 0.0)))
        rhs = np.zeros(m + 1)
        rhs[-1] = 1.0
        sol = lu.solve(rhs)
        psi = lu.solve(rhs, trans="T")[:m]
        out = (float(sol[m]), sol[:m], psi)
        self._last = (key, out)
        return out

    def gradient(self, x: np.ndarray, lam: float, mu: float):
        """(g_x, g_λ, g_μ) = −ψᵀ A_z w (module docstring)."""
        _, w, psi = self.test(x, lam, mu)
        gx, gl, gm = self.block.bilinear_gradient(x, lam, mu, w, psi)
        return -gx, -gl, -gm

    def refresh(self, z: np.ndarray, mu: float) -> None:
        """Govaerts' border update at z: b ← ψ, c ← w (normalised), and the scale of g's
        tolerance ‖∇_z g‖ with the new borders."""
        x, lam = z[:-1], float(z[-1])
        _, w, psi = self.test(x, lam, mu)
        self.b, self.c = _unit(psi), _unit(w)
        self._last = None
        gx, gl, _ = self.gradient(x, lam, mu)
        if self.scale == "branch":
            f_x, f_lam, _ = self.family.jacobian(x, lam, mu)
            x_lam = -factorised(sp.csc_matrix(f_x)).solve(np.asarray(f_lam, dtype=float))
            self.g_scale = abs(float(gx @ x_lam) + gl) or 1.0
        else:
            self.g_scale = float(math.hypot(float(np.linalg.norm(gx)), gl)) or 1.0
        self.noise = self._noise(x, lam, mu) / self.g_scale

    def _noise(self, x: np.ndarray, lam: float, mu: float) -> float:
        """The spread of g over states moved by 4 units in the last place of each entry
        (a fixed pseudo-random pattern)."""
        if self.noise_probes < 2:
            return 0.0
        rng = np.random.default_rng(0)
        vals = []
        for _ in range(self.noise_probes):
            xp = x * (1.0 + 4.0 * np.finfo(float).eps * rng.uniform(-1.0, 1.0, x.size))
            vals.append(self.test(xp, lam, mu)[0])
        self._last = None
        return float(np.std(vals))

    @property
    def tolerance(self) -> float:
        """The |g| that counts as zero (class docstring)."""
        rel = max(self.g_tol, self.noise_factor * (self.noise or 0.0))
        return rel * self.g_scale

    # --- the System callbacks ----------------------------------------------------------------
    def residual(self, z: np.ndarray, mu: float) -> np.ndarray:
        x, lam = z[:-1], float(z[-1])
        f = self.family.residual(x, lam, mu)
        return np.append(f, self.test(x, lam, mu)[0])

    def jacobian(self, z: np.ndarray, mu: float):
        x, lam = z[:-1], float(z[-1])
        f_x, f_lam, f_mu = self.family.jacobian(x, lam, mu)
        gx, gl, gm = self.gradient(x, lam, mu)
        top = sp.hstack((sp.csc_matrix(f_x), sp.csc_matrix(np.asarray(f_lam)[:, None])))
        bottom = sp.csr_matrix(np.append(gx, gl)[None, :])
        return sp.csc_matrix(sp.vstack((top, bottom))), np.append(f_mu, gm)

    def norm(self, big: np.ndarray) -> float:
        g = abs(float(big[-1])) / self.tolerance
        return max(self.family.norm(big[:-1]), g)

    def value(self, z: np.ndarray, mu: float) -> float:
        """g at z (with the current borders)."""
        return self.test(z[:-1], float(z[-1]), mu)[0]

    @staticmethod
    def split(z: np.ndarray) -> tuple[np.ndarray, float]:
        return z[:-1], float(z[-1])


@dataclass(frozen=True)
class Condition:
    """A scalar equation h(x, λ, μ) = 0.

    ``gradient(x, lam, mu) -> (h_x, h_lam, h_mu)``; None: central differences of ``value``
    in every unknown (small problems only).  ``tol``: |h| ≤ tol is met."""

    value: Callable[[np.ndarray, float, float], float]
    gradient: Callable[[np.ndarray, float, float], tuple[np.ndarray, float, float]] | None = None
    tol: float = 1e-10
    step: float = 1e-7

    def grad(self, x: np.ndarray, lam: float, mu: float) -> tuple[np.ndarray, float, float]:
        if self.gradient is not None:
            gx, gl, gm = self.gradient(x, lam, mu)
            return np.asarray(gx, float), float(gl), float(gm)
        h = self.step
        gx = np.empty(x.size)
        for k in range(x.size):
            e = np.zeros(x.size)
            e[k] = h
            gx[k] = (self.value(x + e, lam, mu) - self.value(x - e, lam, mu)) / (2 * h)
        gl = (self.value(x, lam + h, mu) - self.value(x, lam - h, mu)) / (2 * h)
        gm = (self.value(x, lam, mu + h) - self.value(x, lam, mu - h)) / (2 * h)
        return gx, float(gl), float(gm)


class Conditioned:
    """G = [F(x, λ, μ); h(x, λ, μ)] in z = (x, λ): the curve of a zero of h on the
    branches of F (module docstring)."""

    def __init__(self, family: Family, condition: Condition):
        self.family = family
        self.condition = condition
        self.system = System(self.residual, self.jacobian, self.norm)

    def residual(self, z: np.ndarray, mu: float) -> np.ndarray:
        x, lam = z[:-1], float(z[-1])
        return np.append(self.family.residual(x, lam, mu), self.condition.value(x, lam, mu))

    def jacobian(self, z: np.ndarray, mu: float):
        x, lam = z[:-1], float(z[-1])
        f_x, f_lam, f_mu = self.family.jacobian(x, lam, mu)
        hx, hl, hm = self.condition.grad(x, lam, mu)
        top = sp.hstack((sp.csc_matrix(f_x), sp.csc_matrix(np.asarray(f_lam)[:, None])))
        bottom = sp.csr_matrix(np.append(hx, hl)[None, :])
        return sp.csc_matrix(sp.vstack((top, bottom))), np.append(f_mu, hm)

    def norm(self, big: np.ndarray) -> float:
        return max(self.family.norm(big[:-1]), abs(float(big[-1])) / self.condition.tol)

    def refresh(self, z: np.ndarray, mu: float) -> None:
        """Nothing to update between steps."""

    @staticmethod
    def split(z: np.ndarray) -> tuple[np.ndarray, float]:
        return z[:-1], float(z[-1])


class Crossing:
    """Two states at the same (λ, μ) with equal scalars: z = (x_a, x_b, λ),
    G = [F_a(x_a); F_b(x_b); s_a(x_a) − s_b(x_b)] (module docstring).

    ``scalar_a``, ``scalar_b`` are :class:`Condition` objects (their ``value`` is s, not
    required to vanish); the difference is met to ``tol``."""

    def __init__(
        self,
        family_a: Family,
        family_b: Family,
        scalar_a: Condition,
        scalar_b: Condition,
        n_a: int,
        *,
        tol: float = 1e-10,
    ):
        self.family_a = family_a
        self.family_b = family_b
        self.scalar_a = scalar_a
        self.scalar_b = scalar_b
        self.n_a = int(n_a)
        self.tol = float(tol)
        self.system = System(self.residual, self.jacobian, self.norm)

    def split(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        return z[: self.n_a], z[self.n_a : -1], float(z[-1])

    def residual(self, z: np.ndarray, mu: float) -> np.ndarray:
        xa, xb, lam = self.split(z)
        fa = self.family_a.residual(xa, lam, mu)
        fb = self.family_b.residual(xb, lam, mu)
        gap = self.scalar_a.value(xa, lam, mu) - self.scalar_b.value(xb, lam, mu)
        return np.concatenate((fa, fb, [gap]))

    def jacobian(self, z: np.ndarray, mu: float):
        xa, xb, lam = self.split(z)
        ja, la, ma = self.family_a.jacobian(xa, lam, mu)
        jb, lb, mb = self.family_b.jacobian(xb, lam, mu)
        sa, sal, sam = self.scalar_a.grad(xa, lam, mu)
        sb, sbl, sbm = self.scalar_b.grad(xb, lam, mu)
        blocks = sp.block_diag((sp.csc_matrix(ja), sp.csc_matrix(jb)), format="csc")
        col = sp.csc_matrix(np.concatenate((la, lb))[:, None])
        top = sp.hstack((blocks, col))
        bottom = sp.csr_matrix(np.concatenate((sa, -sb, [sal - sbl]))[None, :])
        f_mu = np.concatenate((ma, mb, [sam - sbm]))
        return sp.csc_matrix(sp.vstack((top, bottom))), f_mu

    def norm(self, big: np.ndarray) -> float:
        na = self.n_a
        fa, fb, gap = big[:na], big[na:-1], abs(float(big[-1]))
        return max(self.family_a.norm(fa), self.family_b.norm(fb), gap / self.tol)

    def refresh(self, z: np.ndarray, mu: float) -> None:
        """Nothing to update between steps."""


# ----------------------------------------------------------------------------------------
# tracing a curve: the engine in pieces, the borders refreshed between them
# ----------------------------------------------------------------------------------------
def join_branches(runs: Sequence[Branch]) -> Branch:
    """One Branch from consecutive runs, each starting where the previous ended (its first
    point, a repeat, is dropped; arclengths and special-point indices shifted)."""
    runs = [b for b in runs if b.lam.size]
    if not runs:
        raise ValueError("no points to join")
    cols: dict[str, list] = {k: [] for k in ("lam", "s", "tangent_lam", "newton", "orientation")}
    xs, reduced, tests, special = [], {}, {}, []
    offset, count, rejected = 0.0, 0, 0
    for i, b in enumerate(runs):
        first = 0 if i == 0 else 1
        base = count - first
        for k in cols:
            a = getattr(b, k)[first:]
            cols[k].append(a + offset if k == "s" else a)
        if b.x is not None:
            xs.append(b.x[first:])
        for k, v in b.reduced.items():
            reduced.setdefault(k, []).append(v[first:])
        for k, v in b.tests.items():
            tests.setdefault(k, []).append(v[first:])
        for q in b.special:
            q.point.s += offset
            special.append(SpecialPoint(q.kind, q.status, q.point, base + q.index, q.name))
        offset += float(b.s[-1])
        count += b.lam.size - first
        rejected += b.rejected
    last = runs[-1]
    return Branch(
        **{k: np.concatenate(v) for k, v in cols.items()},
        x=np.concatenate(xs) if xs else None,
        reduced={k: np.concatenate(v) for k, v in reduced.items()},
        tests={k: np.concatenate(v) for k, v in tests.items()},
        special=special,
        status=last.status,
        message=last.message,
        rejected=rejected,
        last=last.last,
    )


def trace(
    extended,
    z0: np.ndarray,
    mu0: float,
    settings: Settings,
    *,
    refresh_every: int = 4,
    tangent: np.ndarray | None = None,
    tests: Mapping[str, TestFunction] | None = None,
    check: Check | None = None,
    reduce: Reduce | None = None,
) -> Branch:
    """Follow the curve of an extended system (:class:`MinimallyAugmented`,
    :class:`Conditioned`, :class:`Crossing`) from (z0, μ0) in the direction
    ``settings.direction`` of μ: :func:`vesicle.numerics.continuation.continue_branch` in pieces of
    ``refresh_every`` steps (0: one piece), ``extended.refresh`` at the last point of each
    piece (new borders), the next piece started there along its tangent with the last
    step length.  Returns the pieces joined (:func:`join_branches`); its ``special`` holds
    the targets, bounds and folds in μ met."""
    k = settings.max_steps if refresh_every <= 0 else int(refresh_every)
    extended.refresh(np.asarray(z0, dtype=float), float(mu0))
    runs: list[Branch] = []
    left = settings.max_steps
    b = continue_branch(
        extended.system,
        z0,
        mu0,
        replace(settings, max_steps=min(k, left)),
        tangent=tangent,
        tests=tests,
        check=check,
        reduce=reduce,
    )
    runs.append(b)
    left -= max(b.lam.size - 1, 0)
    while b.status == "max_steps" and left > 0 and b.last is not None:
        last = b.last
        h = float(b.s[-1] - b.s[-2]) if b.s.size > 1 else settings.ds
        h = min(settings.ds_max, max(settings.ds_min, h))
        extended.refresh(last.x, last.lam)
        b = continue_branch(
            extended.system,
            last.x,
            last.lam,
            replace(settings, max_steps=min(k, left), ds=h),
            tangent=last.tangent,
            tests=tests,
            check=check,
            reduce=reduce,
        )
        if b.lam.size == 0:
            b = replace(runs[-1], status="start_failed", message=b.message)
            runs[-1] = b
            break
        runs.append(b)
        left -= max(b.lam.size - 1, 0)
    if b.lam.size == 0:  # the start itself failed: the engine's empty branch says why
        return b
    out = join_branches(runs)
    if out.status == "max_steps":
        out.message = f"{settings.max_steps} steps taken"
    return out


def trace_both(
    extended,
    z0: np.ndarray,
    mu0: float,
    settings: Settings,
    **kw,
) -> tuple[Branch, Branch]:
    """:func:`trace` toward smaller and toward larger μ from the same start (the
    extended system refreshed at the start before each); returns (lower, upper)."""
    out = []
    for direction in (-1, 1):
        out.append(trace(extended, z0, mu0, replace(settings, direction=direction), **kw))
    return out[0], out[1]


def pitchfork_coefficient(
    residual: Callable[[np.ndarray], np.ndarray],
    y: np.ndarray,
    phi: np.ndarray,
    psi: np.ndarray,
    y_lam: np.ndarray,
    solve_symmetric: Callable[[np.ndarray], np.ndarray],
    step: float = 1e-3,
) -> float:
    """c of λ − λ* = c a² on the branch that bifurcates at a symmetry-breaking branch
    point y* (module docstring).

    Parameters
    ----------
    residual : F(y) of the whole space at the branch point's λ (and μ).
    y : the branch point; phi, psi : the right and left null vectors of the
        antisymmetric block, as whole-space vectors (any scale: c is returned for the
        amplitude a along ``phi`` as given).
    y_lam : dy/dλ of the symmetric branch at y.
    solve_symmetric : ``r -> u`` with A u = r for a symmetric right-hand side r
        (u symmetric), A the Jacobian at y.
    step : the differences move y by ``step`` times each direction.
    """
    h = float(step)

    def d2(u):
        return (residual(y + h * u) - 2.0 * residual(y) + residual(y - h * u)) / h**2

    def mixed(u, v):
        return (
            residual(y + h * u + h * v)
            - residual(y + h * u - h * v)
            - residual(y - h * u + h * v)
            + residual(y - h * u - h * v)
        ) / (4.0 * h**2)

    def d3(u):
        return (
            residual(y + 2 * h * u)
            - 2.0 * residual(y + h * u)
            + 2.0 * residual(y - h * u)
            - residual(y - 2 * h * u)
        ) / (2.0 * h**3)

    w2 = -0.5 * solve_symmetric(d2(phi))
    num = float(psi @ mixed(phi, w2)) + float(psi @ d3(phi)) / 6.0
    den = float(psi @ mixed(phi, y_lam))
    return -num / den
