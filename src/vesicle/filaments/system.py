"""The steady problem of a vesicle held by a filament as a continuation system."""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import scipy.sparse as sp

from vesicle.model import ring_models
from vesicle.model.dynamics import ODD_MULTIPLIERS, Problem
from vesicle.model.geometry import Contour, Geometry
from vesicle.model.units import VOLUME_SPHERE
from vesicle.numerics.continuation import (
    CALLBACK_ERRORS,
    Point,
    Settings,
    System,
    continue_branch,
    factorised,
)
from vesicle.solvers.integrators import (
    FastSystem,
    Result,
    bad_shape,
    constraint_scale,
    effective_tol,
    roundoff_noise,
)
from vesicle.solvers.sectors import (
    C0_STEP,
    Stability,
    jacobian_step,
    linear_stability,
    mirror_maps,
    sector_basis,
)

__all__ = ["FilamentSystem", "OutOfTime"]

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
    the ring's equator radius, λ) as a :class:`vesicle.numerics.continuation.System` in λ.

    The unknowns are those of :class:`vesicle.solvers.integrators.FastSystem` at inv_dt = 0 (nodes,
    gauge unknowns, σ, p, the filament force, the centring multiplier).  With
    ``sector="symmetric"`` they are restricted to their mirror-symmetric combinations,
    x = Q_yᵀ y, and the equations to the symmetric combinations of the rows,
    F_s(x, λ) = Q_eᵀ F(Q_y x, λ), Q_y, Q_e the orthonormal bases of the symmetric sectors
    of :func:`mirror_maps`.  At a symmetric state F is symmetric, so F_s = 0 is the whole
    steady problem there; the restriction removes the centring multiplier and the
    antisymmetric directions, so a symmetry-breaking bifurcation is not a singularity of
    the continuation (it is a zero of the antisymmetric growth rate, a test function) and
    the branch followed stays symmetric to round-off.  With ``sector="full"`` x = y
    (asymmetric states; the centring multiplier, :data:`vesicle.model.dynamics.CENTRE`, fixes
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
        # (vesicle.model.ring_models.RingRows.tie_derivative), so that Newton's method converges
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
        """The criterion of :func:`vesicle.solvers.integrators.fast` as one number (≤ 1: converged):
        max|v_n| against the tolerance (or the round-off level, measured as ``fast``
        does when the residual is within a factor 10 of it), the gauge rows against
        ``gauge_tol`` (or their round-off level, :meth:`vesicle.model.gauge.Gauge.roundoff`, on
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
        a bad shape (:func:`vesicle.solvers.integrators.bad_shape`), poles that touch, or a
        corrector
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
        """The converged state x at λ as a :class:`vesicle.solvers.integrators.Result`."""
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

    # --- the reduced volume as a second parameter (vesicle.pipeline.traced_boundaries)
    # -------------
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

    # --- the spontaneous curvature as a second parameter (vesicle.pipeline.traced_boundaries) -----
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
        velocity only through 2 c0 C1 C2 − ½ c0² H
        (:func:`vesicle.model.dynamics.bending_velocity`),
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
