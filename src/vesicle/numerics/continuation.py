"""Continuation of F(x, λ) = 0 with a sparse Jacobian: branches, folds, branch points.

One engine follows a branch of solutions of F(x, λ) = 0, x ∈ Rⁿ, λ ∈ R, from a start
(x0, λ0), locates the special points it passes and can switch onto a bifurcating branch.
It knows nothing about vesicles: a family (rod, ring) supplies a :class:`System`, i.e. the
residual and its sparse Jacobian, and optional callbacks (test functions, a check that can
reject a point, a reduction of x stored along the branch).  Details, and why it is ours
rather than an existing package, in ``docs/continuation.md``.

Pseudo-arclength continuation (Keller 1977; Allgower & Georg 1990, Ch. 2 and 10)
    Write y = (x, λ) and ⟨a, b⟩_W = Σ w_x,i² a_i b_i + w_λ² a_λ b_λ (the weights scale x
    against λ).  At a solution y_a with unit tangent t_a (F_y t_a = 0, ⟨t_a, t_a⟩_W = 1) the
    predictor is y_a + h t_a and the corrector is Newton's method on

        F(x, λ) = 0,    ⟨t_a, y − y_a⟩_W = h,

    whose Jacobian is F_x bordered by the column F_λ and the row W t_a.  That (n+1)² matrix
    is factorised by :func:`scipy.sparse.linalg.splu` after scaling its rows and columns
    (:class:`ScaledLU`; stable through folds, where F_x
    itself is singular).  At the converged point the same bordered matrix, with the
    previous tangent as border, gives the new tangent from one solve with right-hand side
    e_{n+1} (so that ⟨t, t_a⟩_W > 0: the orientation is kept), and, from its LU, the sign
    of its determinant.  The step h grows or shrinks with the corrector's iteration count;
    a failed corrector or a point the user's check rejects halves it.  With
    ``Settings.newton = "chord"`` every corrector iteration from a point reuses the LU of the
    bordered matrix there (no Jacobian per iteration).

Natural-parameter continuation
    The same engine with the border row e_λ: λ is stepped and x corrected at fixed λ.  It
    stops at a fold (F_x singular), for comparison and for short steps between given λ.

Special points, located along the branch by the Illinois (safeguarded regula falsi)
method on the arclength σ from the last point, each evaluation a corrector solve at fixed σ
    * ``fold``: the λ-component of the tangent changes sign (arclength mode only);
    * ``branch_point``: the sign of det [F_x F_λ; t_aᵀW] changes, i.e. the orientation of
      the tangent does (Allgower & Georg 1990, Sec. 8.1): a simple bifurcation point of the
      augmented Jacobian.  A sign carries no magnitude, so this one is bisected;
    * ``zero``: a user test function (e.g. the smallest eigenvalue of F_x in the
      mirror-antisymmetric sector, or the largest growth rate) changes sign.  A sign change
      whose magnitude does not fall toward the zero (a jump, e.g. when the eigenvalue
      tracked switches) is reported with status ``discontinuous``;
    * ``target`` and ``bound``: λ reaches a requested value or a bound of the run; the point
      is solved at that λ exactly.
    Location stops when the bracket [σ_lo, σ_hi] bounds λ to ``locate_tol``:
    (σ_hi − σ_lo) max(|t_λ(σ_lo)|, |t_λ(σ_hi)|) ≤ tol, which holds at a fold as well as at a
    transversal zero (dλ/dσ = t_λ).

Branch switching (Keller 1977)
    At a branch point y* with φ in the null space of F_x (given, or from :func:`null_vector`
    restricted to a symmetry sector), the new branch starts from y* + ε t₀ with t₀ = (φ, 0)
    made W-orthogonal to the old tangent; its first point is corrected on the hyperplane
    ⟨t₀, y − y* − ε t₀⟩_W = 0, which the old branch does not cross near y*.

References
    H. B. Keller, *Numerical solution of bifurcation and nonlinear eigenvalue problems*, in
    Applications of Bifurcation Theory, Academic Press (1977) 359-384.
    E. L. Allgower and K. Georg, *Numerical Continuation Methods*, Springer (1990).
    W. J. F. Govaerts, *Numerical Methods for Bifurcations of Dynamical Equilibria*, SIAM
    (2000), Ch. 3 (bordered matrices).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

#: errors a residual or Jacobian callback may raise at a bad iterate: the corrector fails
CALLBACK_ERRORS = (ArithmeticError, ValueError, np.linalg.LinAlgError, RuntimeError)

#: values of :attr:`Branch.status`
BRANCH_STATUSES = ("max_steps", "bound", "stopped", "step_too_small", "start_failed")

#: values of :attr:`SpecialPoint.status`
LOCATE_STATUSES = ("located", "discontinuous", "not_located")


def max_abs(f: np.ndarray) -> float:
    """The default residual norm, max_i |F_i|."""
    return float(np.max(np.abs(f))) if f.size else 0.0


@dataclass(frozen=True)
class System:
    """The equations F(x, λ) = 0 of one branch family.

    Parameters
    ----------
    residual : ``residual(x, lam) -> F`` (shape (n,)).
    jacobian : ``jacobian(x, lam) -> (F_x, F_lam)``: F_x a scipy.sparse (n, n) matrix;
        F_lam the (n,) vector ∂F/∂λ, or None for central differences of ``residual``.
    norm : the residual norm the corrector drives below ``Settings.tol`` (default
        :func:`max_abs`).
    fd_step : relative λ step of the finite-difference F_λ, h = fd_step max(1, |λ|).
    """

    residual: Callable[[np.ndarray, float], np.ndarray]
    jacobian: Callable[[np.ndarray, float], tuple[sp.spmatrix, np.ndarray | None]]
    norm: Callable[[np.ndarray], float] = max_abs
    fd_step: float = 1e-6

    def linearise(self, x: np.ndarray, lam: float) -> tuple[sp.csc_matrix, np.ndarray]:
        """F_x (as CSC) and F_λ at (x, λ); F_λ by central differences if not supplied."""
        f_x, f_lam = self.jacobian(x, lam)
        if f_lam is None:
            h = self.fd_step * max(1.0, abs(lam))
            f_lam = (self.residual(x, lam + h) - self.residual(x, lam - h)) / (2.0 * h)
        return sp.csc_matrix(f_x), np.asarray(f_lam, dtype=float)


@dataclass(frozen=True)
class Settings:
    """Parameters of a continuation run.

    Parameters
    ----------
    mode : ``"arclength"`` (pseudo-arclength) or ``"natural"`` (λ stepped, x corrected).
    newton : ``"full"`` (a new Jacobian every corrector iteration) or ``"chord"`` (every
        iteration from a point reuses one LU: the bordered matrix at that point, whose
        F_x is already there for its tangent; full Newton only if the chord iteration
        fails).  Chord saves Jacobians where they are expensive (the vesicle's costs 36
        residuals) at the price of linear convergence: raise ``target_newton`` with it.
    ds, ds_min, ds_max : first, smallest and largest step (W-arclength; Δλ in natural mode).
    direction : sign of dλ/ds on the first step (when no start tangent is given).
    max_steps : accepted points after the start.
    lam_min, lam_max : the run ends on these bounds, with a point solved exactly there.
    targets : λ values at which a point is solved exactly whenever the branch crosses them.
    stop_at : kinds (``fold``, ``branch_point``, ``zero``, ``target``) or test-function
        names whose first special point ends the run there (status ``stopped``), e.g. the
        rod's force returning to zero.
    tol : the corrector has converged when ``System.norm(F) <= tol``.
    max_newton : corrector iterations before the step is called failed.
    target_newton : iterations the step control aims at (h ← h (t+1)/(k+1), clipped to
        [0.5, 2]).
    x_weight, lam_weight : the weights w_x (scalar or (n,)) and w_λ of the arclength norm.
    detect_folds, detect_branch_points : look for sign changes of t_λ and of the orientation.
    locate_tol : the bound on the error in λ of every located point.
    max_locate : corrector solves allowed to locate one special point.
    store_x : keep the full x of every point in :attr:`Branch.x`.
    """

    mode: str = "arclength"
    newton: str = "full"
    ds: float = 0.05
    ds_min: float = 1e-8
    ds_max: float = 0.5
    direction: int = 1
    max_steps: int = 200
    lam_min: float = -math.inf
    lam_max: float = math.inf
    targets: tuple[float, ...] = ()
    stop_at: tuple[str, ...] = ()
    tol: float = 1e-10
    max_newton: int = 8
    target_newton: int = 3
    x_weight: float | np.ndarray = 1.0
    lam_weight: float = 1.0
    detect_folds: bool = True
    detect_branch_points: bool = True
    locate_tol: float = 1e-8
    max_locate: int = 80
    store_x: bool = True

    def __post_init__(self):
        if self.mode not in ("arclength", "natural"):
            raise ValueError(f"mode must be 'arclength' or 'natural', not {self.mode!r}")
        if self.newton not in ("full", "chord"):
            raise ValueError(f"newton must be 'full' or 'chord', not {self.newton!r}")
        if not 0.0 < self.ds_min <= self.ds <= self.ds_max:
            raise ValueError("need 0 < ds_min <= ds <= ds_max")
        if self.direction not in (1, -1):
            raise ValueError("direction must be +1 or -1")
        if not self.lam_min < self.lam_max:
            raise ValueError("need lam_min < lam_max")


@dataclass
class Point:
    """A converged point of a branch, with what the engine computed there.

    ``tangent`` is dy/dσ for y = (x, λ): the predictor direction (unit in the W-norm in
    arclength mode; λ-component ±1 in natural mode); ``row`` the border of the corrector
    that starts from here (W t, or ±e_λ), with ⟨row, tangent⟩ = 1.  ``jac`` and ``f_lam``
    are F_x and F_λ at the point, for the test functions.
    """

    x: np.ndarray
    lam: float
    tangent: np.ndarray
    row: np.ndarray
    jac: sp.csc_matrix
    f_lam: np.ndarray
    orientation: int
    newton: int
    s: float
    tests: Mapping[str, float] = field(default_factory=dict)
    #: the LU of [[F_x, F_λ], [row]] here, made on the first chord step from this point
    chord_lu: ScaledLU | None = field(default=None, repr=False)
    #: the LU of [[F_x, F_λ], [e_λ]] here, made on the first fixed-λ solve from this point
    lam_lu: ScaledLU | None = field(default=None, repr=False)

    @property
    def y(self) -> np.ndarray:
        return np.append(self.x, self.lam)

    @property
    def tangent_lam(self) -> float:
        return float(self.tangent[-1])


#: a test function: a smooth scalar of a converged point whose zeros are special points
TestFunction = Callable[[Point], float]


class PointTests(Mapping):
    """The test-function values of a point, each evaluated when first read.

    A location iterate needs one of them (the one it locates); the others, e.g. growth
    rates from an eigenvalue problem, are computed only if read (a point stored on the
    branch or a located special point reads them all)."""

    def __init__(self, tests: Mapping[str, TestFunction], point: Point):
        self._tests = tests
        self._point = point
        self._values: dict[str, float] = {}

    def __getitem__(self, name: str) -> float:
        if name not in self._values:
            self._values[name] = float(self._tests[name](self._point))
        return self._values[name]

    def __iter__(self):
        return iter(self._tests)

    def __len__(self) -> int:
        return len(self._tests)


#: the check of a new point against the previous one: None to accept, else the reason
Check = Callable[[Point, Point], str | None]

#: a reduction of a point to named scalars stored along the branch
Reduce = Callable[[np.ndarray, float], Mapping[str, float]]


@dataclass
class SpecialPoint:
    """A located special point.

    ``kind`` is ``fold``, ``branch_point``, ``zero`` (of the test function ``name``),
    ``target`` or ``bound``; ``status`` one of :data:`LOCATE_STATUSES`; ``index`` the
    branch index of the regular point before it; ``point`` the solution there (with its
    tangent, Jacobian and test-function values).
    """

    kind: str
    status: str
    point: Point
    index: int
    name: str | None = None

    @property
    def lam(self) -> float:
        return self.point.lam

    @property
    def x(self) -> np.ndarray:
        return self.point.x

    @property
    def tests(self) -> Mapping[str, float]:
        return self.point.tests


@dataclass
class Branch:
    """A computed branch: one entry per accepted point (the start first).

    Attributes
    ----------
    lam, s, tangent_lam, newton, orientation : λ, arclength from the start, dλ/ds, corrector
        iterations and the orientation sign (±1) of each point.
    x : (points, n) array of the solutions, or None without ``Settings.store_x``.
    tangent : (points, n + 1) array of the unit tangents dy/dσ at the points (with ``x``),
        or None.
    reduced : arrays of the named scalars returned by the ``reduce`` callback.
    tests : arrays of the test-function values.
    special : the special points in the order met.
    status : why the run ended (:data:`BRANCH_STATUSES`); ``message`` says more.
    rejected : steps halved (corrector failures and rejections by the check).
    last : the last accepted point (restart a run from it with :func:`continue_branch`).
    """

    lam: np.ndarray
    s: np.ndarray
    tangent_lam: np.ndarray
    newton: np.ndarray
    orientation: np.ndarray
    x: np.ndarray | None
    reduced: dict[str, np.ndarray]
    tests: dict[str, np.ndarray]
    special: list[SpecialPoint]
    status: str
    message: str
    rejected: int
    last: Point | None
    tangent: np.ndarray | None = None

    def specials(self, kind: str, name: str | None = None) -> list[SpecialPoint]:
        """The special points of one kind (and test-function name)."""
        return [p for p in self.special if p.kind == kind and (name is None or p.name == name)]

    def to_xarray(self):
        """The branch as an :class:`xarray.Dataset` (dimensions ``point``, ``dof``,
        ``special``; the run's status and message as attributes)."""
        import xarray as xr

        data = {
            "lam": ("point", self.lam),
            "s": ("point", self.s),
            "tangent_lam": ("point", self.tangent_lam),
            "newton": ("point", self.newton),
            "orientation": ("point", self.orientation),
        }
        data.update({k: ("point", v) for k, v in self.reduced.items()})
        data.update({f"test_{k}": ("point", v) for k, v in self.tests.items()})
        if self.x is not None:
            data["x"] = (("point", "dof"), self.x)
        sp_ = self.special
        data["special_kind"] = ("special", np.array([p.kind for p in sp_], dtype=str))
        data["special_name"] = ("special", np.array([p.name or "" for p in sp_], dtype=str))
        data["special_status"] = ("special", np.array([p.status for p in sp_], dtype=str))
        data["special_lam"] = ("special", np.array([p.lam for p in sp_], dtype=float))
        data["special_index"] = ("special", np.array([p.index for p in sp_], dtype=int))
        return xr.Dataset(data, attrs={"status": self.status, "message": self.message})


# ----------------------------------------------------------------------------------------
# linear algebra
# ----------------------------------------------------------------------------------------
def bordered(a: sp.spmatrix, col: np.ndarray, row: np.ndarray) -> sp.csc_matrix:
    """The (m+1)² matrix [[A, col], [rowᵀ]] for an (m, m) A and a row of length m+1, as
    CSC (zero entries of the border are not stored)."""
    m = a.shape[0]
    coo = a.tocoo() if sp.issparse(a) else sp.coo_matrix(a)
    ic = np.flatnonzero(col)
    ir = np.flatnonzero(row)
    rows = np.concatenate((coo.row, ic, np.full(ir.size, m)))
    cols = np.concatenate((coo.col, np.full(ic.size, m), ir))
    vals = np.concatenate((coo.data, col[ic], row[ir]))
    return sp.csc_matrix((vals, (rows, cols)), shape=(m + 1, m + 1))


class ScaledLU:
    """The sparse LU of A with its rows and then its columns scaled to a largest entry of
    about 1 (by powers of 2, which round nothing): M = D_r A D_c is factorised by
    :func:`scipy.sparse.linalg.splu`, and A x = b is solved as x = D_c M⁻¹ D_r b (Aᵀ x = b
    as x = D_r M⁻ᵀ D_c b).  The Jacobians of the vesicle's equations hold rows of sizes from
    1 (the constraints) to 1/Δs⁴ (the bending rows at the shortest chords): unscaled their
    condition number reaches 1e16 at N = 120, and the tangent of a branch and every
    quantity taken along it change by parts in 1e4 when the state moves by 1e-12; scaled,
    by parts in 1e8.  det A has the sign of det M (the scales are positive).  The scales
    are applied to the stored entries of the CSC matrix (no sparse products)."""

    def __init__(self, a: sp.spmatrix):
        a = a if sp.isspmatrix_csc(a) else sp.csc_matrix(a)
        a.sum_duplicates()
        n_rows, n_cols = a.shape
        cols = np.repeat(np.arange(n_cols), np.diff(a.indptr))
        mag = np.abs(a.data)
        row_max = np.zeros(n_rows)
        np.maximum.at(row_max, a.indices, mag)
        self.dr = _power_of_two_inverse(row_max)
        data = a.data * self.dr[a.indices]
        col_max = np.zeros(n_cols)
        np.maximum.at(col_max, cols, np.abs(data))
        self.dc = _power_of_two_inverse(col_max)
        data *= self.dc[cols]
        self.lu = spla.splu(sp.csc_matrix((data, a.indices, a.indptr), shape=a.shape))

    def solve(self, b: np.ndarray, trans: str = "N") -> np.ndarray:
        if trans == "N":
            return self.dc * self.lu.solve(self.dr * b)
        return self.dr * self.lu.solve(self.dc * b, trans=trans)

    @property
    def sign(self) -> int:
        """The sign of det A."""
        return det_sign(self.lu)


def _power_of_two_inverse(x: np.ndarray) -> np.ndarray:
    """2^−round(log2 x) for x > 0 (1 where x is 0): a scale that makes x about 1."""
    out = np.ones_like(x)
    pos = x > 0
    out[pos] = np.exp2(-np.round(np.log2(x[pos])))
    return out


def factorised(a: sp.spmatrix) -> ScaledLU:
    """:class:`ScaledLU` of A (raises as ``splu`` does for a singular matrix)."""
    return ScaledLU(a)


def _parity(perm: np.ndarray) -> int:
    """The sign (±1) of a permutation given as an index array."""
    seen = np.zeros(perm.size, dtype=bool)
    transpositions = 0
    for start in range(perm.size):
        length = 0
        j = start
        while not seen[j]:
            seen[j] = True
            j = perm[j]
            length += 1
        transpositions += max(length - 1, 0)
    return -1 if transpositions % 2 else 1


def det_sign(lu: spla.SuperLU) -> int:
    """The sign of det A from ``splu(A)``: Pr A Pc = L U with L unit lower triangular."""
    d = lu.U.diagonal()
    sign = int(np.prod(np.sign(d)))
    return sign * _parity(lu.perm_r) * _parity(lu.perm_c)


def _sector(jac: sp.spmatrix, basis, left_basis):
    """F_x restricted to a sector: Lᵀ F_x Q (L = Q unless given), as CSC."""
    if basis is None:
        return sp.csc_matrix(jac)
    q = sp.csc_matrix(basis)
    left = q if left_basis is None else sp.csc_matrix(left_basis)
    return sp.csc_matrix(left.T @ jac @ q)


def null_vector(jac: sp.spmatrix, basis=None, left_basis=None, seed: int = 0) -> np.ndarray:
    """The right null vector φ of F_x (unit 2-norm), optionally within a sector.

    Solves the bordered system [[A, b], [cᵀ, 0]] [v; g] = [0; 1] for A = Lᵀ F_x Q, which is
    regular when A has a one-dimensional null space and b, c are not orthogonal to its left
    and right null vectors (Govaerts 2000, Sec. 3.2); then v spans the null space of A up
    to O(g).  One refinement with c = v and b = the left null vector (from the transposed
    solve of the same LU) makes the borders nearly optimal.  Returns Q v (the vector in
    the full space), unit, its largest-magnitude entry positive (a reproducible sign).

    Parameters
    ----------
    jac : F_x at the (located) singular point, (n, n) sparse.
    basis : (n, m) matrix whose columns span the sector (e.g. the mirror-antisymmetric
        combinations of unknowns); None for the whole space.
    left_basis : (n, m) matrix spanning the sector of the equations, if the rows map under
        the symmetry differently from the unknowns; default ``basis``.
    seed : the seed of the first, random borders.
    """
    a = _sector(jac, basis, left_basis)
    m = a.shape[0]
    rng = np.random.default_rng(seed)
    b = rng.standard_normal(m)
    c = rng.standard_normal(m)
    rhs = np.zeros(m + 1)
    rhs[-1] = 1.0
    for _ in range(2):
        lu = factorised(bordered(a, b, np.append(c, 0.0)))
        v = lu.solve(rhs)[:m]
        w = lu.solve(rhs, trans="T")[:m]
        c = v / np.linalg.norm(v)
        b = w / np.linalg.norm(w)
    phi = c if basis is None else np.asarray(sp.csc_matrix(basis) @ c).ravel()
    phi = phi / np.linalg.norm(phi)
    return phi if phi[np.argmax(np.abs(phi))] > 0 else -phi


# ----------------------------------------------------------------------------------------
# the engine
# ----------------------------------------------------------------------------------------
class _Engine:
    """Corrector, tangent and location on one system with one set of settings."""

    def __init__(self, system: System, settings: Settings, tests, check):
        self.system = system
        self.settings = settings
        self.tests = dict(tests or {})
        self.check = check
        self.arclength = settings.mode == "arclength"
        self.w2 = None  # the weights w² of ⟨·,·⟩_W, set on the first point (needs n)

    def weights(self, n: int) -> np.ndarray:
        if self.w2 is None:
            wx = np.broadcast_to(np.asarray(self.settings.x_weight, dtype=float), (n,))
            self.w2 = np.append(wx**2, float(self.settings.lam_weight) ** 2)
        return self.w2

    def inner(self, a: np.ndarray, b: np.ndarray) -> float:
        return float(np.sum(self.weights(a.size - 1) * a * b))

    def correct(self, y_pred: np.ndarray, row: np.ndarray, lu: ScaledLU | None = None):
        """Newton on F(y) = 0, rowᵀ(y − y_pred) = 0 from y_pred; with ``lu`` (a
        factorised bordered matrix with this row) the chord iteration on it.

        Returns (y, iterations) or None if it failed (no convergence in ``max_newton``
        iterations, a non-finite or growing residual, a singular matrix or a callback
        error)."""
        st = self.settings
        sysm = self.system
        n = y_pred.size - 1
        y = y_pred.copy()
        first = None
        chord = lu is not None
        try:
            for it in range(st.max_newton + 1):
                f = sysm.residual(y[:n], y[n])
                nrm = sysm.norm(f)
                if not math.isfinite(nrm):
                    return None
                if nrm <= st.tol:
                    return y, it
                first = nrm if first is None else first
                if it == st.max_newton or nrm > 1e6 * first:
                    return None
                if not chord:
                    f_x, f_lam = sysm.linearise(y[:n], y[n])
                    lu = factorised(bordered(f_x, f_lam, row))
                y = y - lu.solve(np.append(f, row @ (y - y_pred)))
        except CALLBACK_ERRORS:
            return None
        return None

    def point(self, y: np.ndarray, newton: int, s: float, prev_tangent: np.ndarray):
        """The Point at a converged y: F_x, F_λ, the tangent oriented along
        ``prev_tangent`` (⟨t, prev⟩_W > 0; λ-direction only in natural mode), the
        orientation sign and the test functions.  None if the tangent solve fails."""
        n = y.size - 1
        try:
            f_x, f_lam = self.system.linearise(y[:n], y[n])
            if self.arclength:
                border = self.weights(n) * prev_tangent
            else:
                border = np.zeros(n + 1)
                border[n] = np.sign(prev_tangent[n]) or self.settings.direction
            lu = factorised(bordered(f_x, f_lam, border))
        except CALLBACK_ERRORS:
            return None
        rhs = np.zeros(n + 1)
        rhs[n] = 1.0
        t = lu.solve(rhs)
        if not np.all(np.isfinite(t)):
            return None
        if self.arclength:
            t = t / math.sqrt(self.inner(t, t))
            row = self.weights(n) * t
        else:
            row = border  # t_λ = ±1: λ moves in the run's direction
        p = Point(
            x=y[:n].copy(),
            lam=float(y[n]),
            tangent=t,
            row=row,
            jac=f_x,
            f_lam=f_lam,
            orientation=lu.sign,
            newton=newton,
            s=s,
        )
        p.tests = PointTests(self.tests, p)
        return p

    def step(self, a: Point, h: float) -> Point | None:
        """The corrected point at σ = h from ``a`` along its tangent (None on failure);
        chord iterations first if asked for (``Settings.newton``)."""
        y_pred = a.y + h * a.tangent
        out = None
        if self.settings.newton == "chord" and self.chord_lu(a) is not None:
            out = self.correct(y_pred, a.row, a.chord_lu)
        if out is None:
            out = self.correct(y_pred, a.row)
        if out is None:
            return None
        y, it = out
        return self.point(y, it, a.s + h, a.tangent)

    @staticmethod
    def hermite(a: Point, b: Point, sigma: float) -> np.ndarray:
        """The cubic Hermite interpolant at σ from a of the run from a to b (0 ≤ σ ≤
        b.s − a.s), from the two points and their tangents: error O(h⁴) against O(σ²)
        along a's tangent alone."""
        h = b.s - a.s
        t = sigma / h
        return (
            (2 * t**3 - 3 * t**2 + 1) * a.y
            + (t**3 - 2 * t**2 + t) * h * a.tangent
            + (-2 * t**3 + 3 * t**2) * b.y
            + (t**3 - t**2) * h * b.tangent
        )

    def step_between(self, a: Point, b: Point, sigma: float) -> Point | None:
        """The corrected point at σ from ``a`` on the run from a to b (0 < σ < b.s − a.s):
        predicted by :meth:`hermite` (so that the corrector converges in one or two
        iterations), moved along a's tangent onto the hyperplane of :meth:`step`'s
        corrector at σ and corrected there: the same point as :meth:`step`, from a better
        start.  The chord iteration on a's bordered matrix first (that start is close
        enough for it to converge at once, and no new Jacobian is made), full Newton if
        it fails.  None on failure."""
        y_pred = self.hermite(a, b, sigma)
        # on a's hyperplane at σ exactly (⟨row, tangent⟩ = 1), as the iterates of
        # :meth:`step`: the location's bracket is in that parameter
        y_pred += (sigma - a.row @ (y_pred - a.y)) * a.tangent
        out = None
        if self.chord_lu(a) is not None:
            out = self.correct(y_pred, a.row, a.chord_lu)
        if out is None:
            out = self.correct(y_pred, a.row)
        if out is None:
            return self.step(a, sigma)
        y, it = out
        return self.point(y, it, a.s + sigma, a.tangent)

    @staticmethod
    def chord_lu(a: Point) -> ScaledLU | None:
        """The LU of the bordered matrix at ``a`` (cached on it), None if singular."""
        if a.chord_lu is None:
            try:
                a.chord_lu = factorised(bordered(a.jac, a.f_lam, a.row))
            except CALLBACK_ERRORS:
                return None
        return a.chord_lu

    def at_lam(self, a: Point, b: Point, lam: float) -> Point | None:
        """The point at exactly λ = ``lam`` between a and b, by a corrector at fixed λ.

        The start is :meth:`hermite` at the σ where its λ equals ``lam`` (a few secant
        steps on the cubic λ(σ), from the linear interpolation in λ), its λ set to
        ``lam``; the chord iteration on a's matrix bordered by e_λ (factorised once per
        point, for every target between a and b), full Newton if that fails."""
        h = b.s - a.s
        theta = (lam - a.lam) / (b.lam - a.lam)
        lo, hi = 0.0, h  # a bracket of the σ sought (λ(σ) − lam changes sign there)
        f_lo, f_hi = a.lam - lam, b.lam - lam
        sigma = theta * h
        for _ in range(6):
            f = self.hermite(a, b, sigma)[-1] - lam
            if abs(f) <= 1e-12 * max(1.0, abs(lam)):
                break
            if (f > 0) == (f_lo > 0):
                lo, f_lo = sigma, f
            else:
                hi, f_hi = sigma, f
            sigma = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        y_pred = self.hermite(a, b, sigma)
        y_pred[-1] = lam
        row = np.zeros(a.y.size)
        row[-1] = 1.0
        out = None
        if a.lam_lu is None:
            with contextlib.suppress(CALLBACK_ERRORS):
                a.lam_lu = factorised(bordered(a.jac, a.f_lam, row))
        if a.lam_lu is not None:
            out = self.correct(y_pred, row, a.lam_lu)
        if out is None:
            out = self.correct(y_pred, row)
        if out is None:
            return None
        y, it = out
        return self.point(y, it, a.s + sigma, a.tangent)

    def locate(self, a: Point, b: Point, value: Callable[[Point], float], smooth: bool):
        """The zero of ``value`` between a and b (values of opposite signs there).

        Illinois iteration on σ ∈ (0, h) (bisection if not ``smooth``), each iterate the
        corrector at fixed σ from a, predicted by :meth:`step_between`.  Returns (point,
        status)."""
        st = self.settings
        h = b.s - a.s
        v_a, v_b = value(a), value(b)
        lo, hi = (0.0, v_a, a), (h, v_b, b)
        f_lo, f_hi = v_a, v_b  # the Illinois values: halved when an end is kept twice
        kept = 0  # which end the last iterate left in place: −1 lo, +1 hi
        status = "not_located"
        for _ in range(st.max_locate):
            width = hi[0] - lo[0]
            bound = width * max(abs(lo[2].tangent_lam), abs(hi[2].tangent_lam))
            if bound <= st.locate_tol or width <= 1e-14 * h:
                status = "located"
                break
            if smooth:
                sigma = (lo[0] * f_hi - hi[0] * f_lo) / (f_hi - f_lo)
                sigma = min(max(sigma, lo[0] + 1e-3 * width), hi[0] - 1e-3 * width)
            else:
                sigma = 0.5 * (lo[0] + hi[0])
            p = self.step_between(a, b, sigma)
            if p is None:
                break
            v = value(p)
            if v == 0.0:
                lo = hi = (sigma, v, p)
                status = "located"
                break
            if (v > 0) == (lo[1] > 0):
                lo, f_lo = (sigma, v, p), v
                f_hi = 0.5 * f_hi if kept == 1 else f_hi
                kept = 1
            else:
                hi, f_hi = (sigma, v, p), v
                f_lo = 0.5 * f_lo if kept == -1 else f_lo
                kept = -1
        best = min((lo, hi), key=lambda e: abs(e[1])) if smooth else lo
        if smooth and status == "located" and abs(best[1]) > 1e-3 * max(abs(v_a), abs(v_b)):
            status = "discontinuous"
        return best[2], status

    def specials_between(self, a: Point, b: Point, index: int) -> list[SpecialPoint]:
        """Locate every special point between the consecutive points a and b."""
        st = self.settings
        found = []
        if self.arclength and st.detect_folds and a.tangent_lam * b.tangent_lam < 0:
            p, status = self.locate(a, b, lambda q: q.tangent_lam, smooth=True)
            found.append(SpecialPoint("fold", status, p, index))
        if st.detect_branch_points and a.orientation != b.orientation:
            p, status = self.locate(a, b, lambda q: float(q.orientation), smooth=False)
            found.append(SpecialPoint("branch_point", status, p, index))
        for name in self.tests:
            if a.tests[name] * b.tests[name] < 0:
                p, status = self.locate(a, b, lambda q, k=name: q.tests[k], smooth=True)
                found.append(SpecialPoint("zero", status, p, index, name))
        for lam in st.targets:
            if (a.lam - lam) * (b.lam - lam) < 0 or b.lam == lam:
                found.append(self.solve_at(a, b, lam, "target", index))
        return sorted(found, key=lambda q: q.point.s)

    def solve_at(self, a: Point, b: Point, lam: float, kind: str, index: int) -> SpecialPoint:
        """The point at λ = ``lam`` between a and b: solved at fixed λ, or located along
        the branch if that fails (e.g. next to a fold)."""
        p = self.at_lam(a, b, lam)
        if p is not None:
            return SpecialPoint(kind, "located", p, index)
        p, status = self.locate(a, b, lambda q: q.lam - lam, smooth=True)
        return SpecialPoint(kind, status, p, index)

    def start(self, x0: np.ndarray, lam0: float, tangent: np.ndarray | None) -> Point | None:
        """The first point: (x0, λ0) corrected at fixed λ, or, with a start ``tangent``, on
        the hyperplane through (x0, λ0) W-orthogonal to it (branch switching)."""
        n = x0.size
        y0 = np.append(np.asarray(x0, dtype=float), float(lam0))
        if tangent is None:
            row = np.zeros(n + 1)
            row[n] = 1.0
            prev = self.settings.direction * row
        else:
            prev = np.asarray(tangent, dtype=float)
            prev = prev / math.sqrt(self.inner(prev, prev))
            row = self.weights(n) * prev
        out = self.correct(y0, row)
        if out is None:
            return None
        return self.point(out[0], out[1], 0.0, prev)

    def next_step(self, h: float, newton: int) -> float:
        """The step after an accepted one: h (t+1)/(k+1), clipped to [h/2, 2h] and to
        [ds_min, ds_max] (t the target and k the corrector's iterations)."""
        st = self.settings
        factor = min(2.0, max(0.5, (st.target_newton + 1) / (newton + 1)))
        return min(st.ds_max, max(st.ds_min, h * factor))

    def stops(self, q: SpecialPoint) -> bool:
        """Whether the run ends at the special point q (a bound, or ``Settings.stop_at``)."""
        return (
            q.kind == "bound"
            or q.kind in self.settings.stop_at
            or (q.name is not None and q.name in self.settings.stop_at)
        )

    def bound_crossed(self, b: Point) -> float | None:
        st = self.settings
        if b.lam > st.lam_max:
            return st.lam_max
        if b.lam < st.lam_min:
            return st.lam_min
        return None

    def run(self, a: Point, reduce: Reduce | None) -> Branch:
        """Follow the branch from the start point ``a`` (module docstring)."""
        st = self.settings
        record = _Record(store_x=st.store_x, reduce=reduce)
        record.add(a)
        special: list[SpecialPoint] = []
        h = st.ds
        rejected = 0
        status, message = "max_steps", f"{st.max_steps} steps taken"
        while record.size <= st.max_steps:
            b = self.step(a, h)
            reason = "corrector failed" if b is None else (self.check and self.check(b, a))
            if reason:
                rejected += 1
                h *= 0.5
                if h < st.ds_min:
                    status = "step_too_small"
                    message = f"step below ds_min at lam={a.lam:.10g}: {reason}"
                    break
                continue
            found = self.specials_between(a, b, record.size - 1)
            bound = self.bound_crossed(b)
            if bound is not None:
                end = self.solve_at(a, b, bound, "bound", record.size - 1)
                # what lies on the bound itself (a target at the bound's λ) is kept
                found = [q for q in found if q.point.s <= end.point.s] + [end]
            stop = next((q for q in found if self.stops(q)), None)
            if stop is not None:
                special += found[: found.index(stop) + 1]
                record.add(stop.point)
                a = stop.point
                status = "bound" if stop.kind == "bound" else "stopped"
                what = stop.kind if stop.name is None else f"{stop.kind} of {stop.name}"
                message = f"{status}: the {what} at lam={a.lam:.10g}"
                break
            special += found
            record.add(b)
            a = b
            h = self.next_step(h, b.newton)
        return record.branch(special, status, message, rejected, a)


class _Record:
    """The per-point arrays of a branch, filled as points are accepted."""

    _FIELDS = ("lam", "s", "tangent_lam", "newton", "orientation")

    def __init__(self, store_x: bool, reduce: Reduce | None):
        self.store_x = store_x
        self.reduce = reduce
        self.size = 0
        self.columns: dict[str, list] = {k: [] for k in self._FIELDS}
        self.xs: list[np.ndarray] = []
        self.ts: list[np.ndarray] = []
        self.reduced: dict[str, list[float]] = {}
        self.tests: dict[str, list[float]] = {}

    def add(self, p: Point):
        self.size += 1
        for k in self._FIELDS:
            self.columns[k].append(getattr(p, k))
        for k, v in p.tests.items():
            self.tests.setdefault(k, []).append(v)
        if self.store_x:
            self.xs.append(p.x)
            self.ts.append(p.tangent)
        if self.reduce is not None:
            for k, v in self.reduce(p.x, p.lam).items():
                self.reduced.setdefault(k, []).append(v)

    def branch(self, special, status, message, rejected, last) -> Branch:
        cols = {k: np.asarray(v) for k, v in self.columns.items()}
        return Branch(
            **cols,
            x=np.array(self.xs) if self.store_x else None,
            tangent=np.array(self.ts) if self.store_x else None,
            reduced={k: np.asarray(v) for k, v in self.reduced.items()},
            tests={k: np.asarray(v) for k, v in self.tests.items()},
            special=special,
            status=status,
            message=message,
            rejected=rejected,
            last=last,
        )


def continue_branch(
    system: System,
    x0: np.ndarray,
    lam0: float,
    settings: Settings | None = None,
    *,
    tangent: np.ndarray | None = None,
    tests: Mapping[str, TestFunction] | None = None,
    check: Check | None = None,
    reduce: Reduce | None = None,
) -> Branch:
    """Follow the branch of F(x, λ) = 0 through (x0, λ0) (module docstring).

    Parameters
    ----------
    system : the equations and their Jacobian.
    x0, lam0 : the start; corrected at fixed λ0 first (so a nearby guess will do).
    settings : the run's parameters (:class:`Settings`).
    tangent : an (n+1) start direction in (x, λ); the start is then corrected on the
        hyperplane through (x0, λ0) orthogonal to it, and the branch leaves along it.  With
        ``Branch.last.tangent`` this restarts a run where another ended.
    tests : named test functions ``fn(point) -> float`` evaluated at every point; their
        sign changes are located as ``zero`` special points.
    check : ``check(new, previous) -> None or reason``: a reason rejects the new point and
        halves the step (e.g. a shape check, or a jump to another branch).  It sees the
        regular points; the iterates of a location are not checked.
    reduce : ``reduce(x, lam) -> {name: float}`` stored per point in ``Branch.reduced``.

    Returns
    -------
    Branch
        The points, the special points and why the run ended (``start_failed`` if the
        start did not converge: then the branch has no point).
    """
    settings = settings or Settings()
    engine = _Engine(system, settings, tests, check)
    first = engine.start(np.asarray(x0, dtype=float), lam0, tangent)
    if first is None:
        return _empty_branch(f"no converged start at lam={lam0:.10g}")
    return engine.run(first, reduce)


def _empty_branch(message: str) -> Branch:
    empty = np.zeros(0)
    return Branch(
        lam=empty,
        s=empty,
        tangent_lam=empty,
        newton=np.zeros(0, dtype=int),
        orientation=np.zeros(0, dtype=int),
        x=None,
        reduced={},
        tests={},
        special=[],
        status="start_failed",
        message=message,
        rejected=0,
        last=None,
    )


def switch_branch(
    system: System,
    at: SpecialPoint | Point,
    settings: Settings | None = None,
    *,
    amplitude: float = 1e-2,
    phi: np.ndarray | None = None,
    basis=None,
    left_basis=None,
    tests: Mapping[str, TestFunction] | None = None,
    check: Check | None = None,
    reduce: Reduce | None = None,
) -> Branch:
    """Follow the branch that bifurcates at a located branch point (module docstring).

    Parameters
    ----------
    system : the equations, as for the branch the point was found on.
    at : the branch point (a :class:`SpecialPoint` or its :class:`Point`).
    settings : the new run's parameters.
    amplitude : ε, the W-distance of the first point from the branch point along φ; its
        sign picks the half of the new branch.
    phi : the null vector of F_x to leave along; default :func:`null_vector` of F_x at the
        point, within the sector spanned by ``basis`` (and ``left_basis``) if given.
    tests, check, reduce : as for :func:`continue_branch`.
    """
    settings = settings or Settings()
    p = at.point if isinstance(at, SpecialPoint) else at
    if phi is None:
        phi = null_vector(p.jac, basis, left_basis)
    engine = _Engine(system, settings, tests, check)
    t0 = np.append(np.asarray(phi, dtype=float), 0.0)
    old = p.tangent / math.sqrt(engine.inner(p.tangent, p.tangent))
    t0 = t0 - engine.inner(t0, old) * old
    t0 = t0 / math.sqrt(engine.inner(t0, t0))
    y0 = p.y + amplitude * t0
    return continue_branch(
        system,
        y0[:-1],
        y0[-1],
        settings,
        tangent=math.copysign(1.0, amplitude) * t0,
        tests=tests,
        check=check,
        reduce=reduce,
    )
