"""Continuation of F(x, λ) = 0 with a sparse Jacobian: branches, folds, branch points.

One engine follows a branch of solutions of F(x, λ) = 0, x ∈ Rⁿ, λ ∈ R, from a start
(x0, λ0), locates the special points it passes and can switch onto a bifurcating branch.
It knows nothing about vesicles: a family (rod, ring) supplies a :class:`System`, i.e. the
residual and its sparse Jacobian, and optional callbacks (test functions, a check that can
reject a point, a reduction of x stored along the branch).  Details, and why it is ours
rather than an existing package, in ``docs/continuation.md``.

This module holds the engine (corrector, tangent, step control, location of the special
points) and its two entry points, :func:`continue_branch` and :func:`switch_branch`; the
records a run takes and gives (:class:`System`, :class:`Settings`, :class:`Point`,
:class:`SpecialPoint`, :class:`Branch`) are in :mod:`vesicle.numerics.branch` and the
bordered matrices, their scaled LU and :func:`null_vector` in
:mod:`vesicle.numerics.bordered`; both are re-exported here.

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

import numpy as np

from vesicle.numerics.bordered import ScaledLU, bordered, det_sign, factorised, null_vector
from vesicle.numerics.branch import (
    BRANCH_STATUSES,
    CALLBACK_ERRORS,
    LOCATE_STATUSES,
    Branch,
    Check,
    Point,
    PointTests,
    Reduce,
    Settings,
    SpecialPoint,
    System,
    TestFunction,
    max_abs,
)

__all__ = [
    "BRANCH_STATUSES",
    "CALLBACK_ERRORS",
    "LOCATE_STATUSES",
    "Branch",
    "Check",
    "Point",
    "PointTests",
    "Reduce",
    "ScaledLU",
    "Settings",
    "SpecialPoint",
    "System",
    "TestFunction",
    "bordered",
    "continue_branch",
    "det_sign",
    "factorised",
    "max_abs",
    "null_vector",
    "switch_branch",
]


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
