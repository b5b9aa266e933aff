"""Two integrators of the dissipative dynamics behind one interface, and the steady state.

``explicit``
    The paper's scheme: forward Euler in time of Eq. 11 with the tangential velocity of
    Eq. 10, the multipliers fixed at every step by the linear conditions dA/dt = dV/dt = 0
    (Eq. 6, and the same for a filament constraint).  A weak restoring term, −γ (C − C0),
    in each constraint rate and a weak pull of the nodes toward equal chords remove the drift
    of round-off and time stepping.  Stable for Δt ≲ 0.03 Δs⁴ only: the reference, and the
    baseline of every speed comparison.

``fast``
    Pseudo-transient continuation: linearly implicit (backward) Euler steps of the same
    dynamics, projected on the normal, with the node spacing fixed by the algebraic rows of
    the problem's gauge (:mod:`vesicle.model.gauge`: curvature-adaptive equidistribution by
    default, or all chords equal), the constraints imposed exactly and the multipliers
    solved with the shape.  The step grows as the residual falls (switched evolution
    relaxation), so the iteration turns into Newton's method on the steady state v_n = 0
    and converges quadratically.  A step that cuts max|v_n| by :data:`CHORD_RATIO` or more
    hands its LU factors to the next step (a chord step: the same factors, a new residual),
    which saves a Jacobian where Newton's method has already converged to a few digits
    (the last steps of a warm start); the solution is that of the steady rows whatever
    factors are used.  The Jacobian is banded (each v_n reaches ±4 nodes)
    bordered by the multiplier columns and constraint rows; its banded part is built by
    coloured finite differences (:mod:`vesicle.numerics.jacobian`) from 2 F (2 b + 1) residual
    evaluations, whatever N (b = 4 the band, F the per-node fields: ρ, z and, for the
    adaptive gauge, its W; 54 evaluations, 36 with equal chords).

Steady-state criterion (both methods): max_i |v_n,i| ≤ max(``tol``, round-off floor) with
every constraint met to 1e-10 (relative); the floor, 20 ε (N/π)⁴, is the round-off of the
fourth differences in v_n (4e-10 at N = 120, 8e-8 at N = 240).  Every :class:`Result`
records whether it was met, the steps taken, the final residual, the simulated time and
the wall time.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.spatial import cKDTree

from vesicle.errors import ParameterError, check_range
from vesicle.model import ring_models
from vesicle.model.dynamics import (
    CENTRE,
    Problem,
    constraint_gradients,
    constraint_values,
    fixed_fields,
    multiplier_fields,
    node_velocity,
    rod_imbalance_load,
    velocity_adjoint,
)
from vesicle.model.gauge import EQUAL, Gauge
from vesicle.model.geometry import Contour, Geometry
from vesicle.numerics.jacobian import banded_fd, colour_groups
from vesicle.numerics.threads import limited

#: integrator names accepted by :func:`relax` and ``--method``
METHODS = ("explicit", "fast")

#: status values a result can carry
STATUSES = ("converged", "not_converged", "diverged", "infeasible", "failed")

#: half-width, in nodes, of the dependence of v_n_i on the node positions
BAND = 4


def band(problem: Problem) -> int:
    """Half-width of the local rows of the fast system: v_n's and the gauge's."""
    return max(BAND, problem.gauge.band)


#: default steady-state tolerance on max |v_n|
DEFAULT_TOL = 1e-8

_CONSTRAINT_RTOL = 1e-10

#: a Newton step that cut max|v_n| by this factor or more leaves its LU factors to the next
#: step (a chord step, no new Jacobian), and so on while the steps keep cutting it so
CHORD_RATIO = 1e-2


def roundoff_floor(n: int, chord_min: float | None = None) -> float:
    """The smallest max|v_n| that can be resolved at N intervals: v_n holds fourth
    differences over Δs⁴, so its round-off is about 20 ε/Δs⁴, with Δs the shorter of π/N
    (the unit sphere's spacing) and ``chord_min``, the shortest chord of the grid."""
    inv = n / math.pi if chord_min is None else max(n / math.pi, 1.0 / chord_min)
    return 20.0 * np.finfo(float).eps * inv**4


def roundoff_noise(sysm: FastSystem, y: np.ndarray, vn: np.ndarray) -> float:
    """The round-off level of max|v_n| at the state y, measured: the largest change of v_n
    when every node coordinate is moved by a few units in its last place (a fixed
    pseudo-random pattern).  On graded grids it can exceed :func:`roundoff_floor`, whose
    constant is that of equal chords."""
    lay = sysm.lay
    k = lay.n_rho + lay.n_z
    scale = float(np.max(np.abs(y[:k])))
    pattern = np.random.default_rng(0).uniform(-1.0, 1.0, k)
    yp = y.copy()
    yp[:k] += 4.0 * np.finfo(float).eps * scale * pattern
    _, _, vn_p = sysm.residual(yp, yp, 0.0)
    return float(np.max(np.abs(vn_p - vn)))


def effective_tol(tol: float, n: int, chord_min: float | None = None) -> float:
    """The tolerance actually applied: ``tol``, or the round-off floor if that is larger."""
    return max(tol, roundoff_floor(n, chord_min))


@dataclass
class Result:
    """The outcome of a relaxation."""

    contour: Contour
    problem: Problem
    multipliers: dict[str, float]
    method: str
    status: str
    residual: float
    steps: int
    sim_time: float
    wall_time: float
    tol: float
    history: dict[str, np.ndarray] = field(default_factory=dict)
    message: str = ""

    @property
    def converged(self) -> bool:
        return self.status == "converged"

    @property
    def geometry(self) -> Geometry:
        return self.contour.geometry()

    @property
    def energy(self) -> float:
        return self.geometry.energy(self.problem.c0)

    @property
    def sigma(self) -> float:
        return self.multipliers.get("sigma", self.problem.tension)

    @property
    def pressure(self) -> float:
        return self.multipliers.get("pressure", self.problem.pressure)


def _result(method, problem, rho, z, lam, status, residual, steps, t, t0, tol, hist, message):
    """Pack the end state of a run into a :class:`Result`."""
    return Result(
        contour=Contour(rho, z),
        problem=problem,
        multipliers={k: float(v) for k, v in lam.items()},
        method=method,
        status=status,
        residual=residual,
        steps=steps,
        sim_time=t,
        wall_time=time.perf_counter() - t0,
        tol=tol,
        history={k: np.array(v) for k, v in hist.items() if v},
        message=message,
    )


def unsolved(
    problem: Problem,
    contour: Contour,
    status: str,
    message: str,
    *,
    multipliers: dict[str, float] | None = None,
    residual: float = math.nan,
    tol: float = math.nan,
    wall_time: float = 0.0,
) -> Result:
    """A :class:`Result` for a state no solve converged to (a solve that raised, a radius a
    branch did not reach): the contour and multipliers given, no steps taken."""
    return Result(
        contour=contour,
        problem=problem,
        multipliers=dict(multipliers or {}),
        method="fast",
        status=status,
        residual=residual,
        steps=0,
        sim_time=0.0,
        wall_time=wall_time,
        tol=tol,
        message=message,
    )


def constraint_scale(problem: Problem, name: str) -> float:
    """The size a constraint residual is divided by: A for the area, V for the volume."""
    if name == "sigma":
        return problem.area
    if name == "pressure":
        return problem.volume
    return 1.0


def _constraints_met(
    geo: Geometry, problem: Problem, lam: dict | None = None, explicit: bool = False
) -> float:
    """Largest relative constraint violation (the centring excluded) of the ``explicit``
    scheme's constraints or the steady system's (the ring's slip row is an equation of
    the multipliers, met with the normal rows)."""
    vals = constraint_values(geo, problem, explicit=explicit)
    worst = 0.0
    for name, val in vals.items():
        if name in CENTRE:
            continue
        if name == "rod_force":
            val = min(val, 0.0)  # the rod only pushes: a longer vesicle meets it
        worst = max(worst, abs(val) / constraint_scale(problem, name))
    return worst


def self_intersects(rho: np.ndarray, z: np.ndarray) -> bool:
    """True if two non-adjacent segments of the meridian cross (each straddles the other's
    line).

    Segments that cross lie within half a segment length of the crossing point, so their
    midpoints are at most the longest segment apart: only those pairs (found by a k-d tree,
    O(N log N)) go to the orientation test.
    """
    a = np.stack((rho[:-1], z[:-1]), axis=1)
    d = np.diff(np.stack((rho, z), axis=1), axis=0)
    reach = float(np.max(np.hypot(d[:, 0], d[:, 1])))
    if not math.isfinite(reach):
        return False
    pairs = cKDTree(a + 0.5 * d).query_pairs(reach * (1 + 1e-9), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    keep = np.abs(i - j) >= 2
    i, j = i[keep], j[keep]

    def side(k, point):  # orientation of ``point`` against segment k
        rel = point - a[k]
        return d[k, 0] * rel[:, 1] - d[k, 1] * rel[:, 0]

    j_straddles_i = side(i, a[j]) * side(i, a[j] + d[j]) < 0.0
    i_straddles_j = side(j, a[i]) * side(j, a[i] + d[i]) < 0.0
    return bool(np.any(j_straddles_i & i_straddles_j))


def bad_shape(geo: Geometry, gauge: Gauge = EQUAL) -> str:
    """Why a contour is no longer usable, or '' if it is: non-finite nodes, a chord far
    shorter than the ``gauge`` gives it (nodes colliding), a node on or across the axis,
    a self-intersection."""
    if not (np.all(np.isfinite(geo.rho)) and np.all(np.isfinite(geo.z))):
        return "non-finite node coordinates"
    if gauge.collapsed(geo.rho, geo.z):
        return "nodes colliding"
    if np.any(geo.rho[1:-1] <= 0.0):
        return "contour crossed the axis"
    if self_intersects(geo.rho, geo.z):
        return "self-intersection"
    return ""


# --------------------------------------------------------------------------------------
# explicit scheme
# --------------------------------------------------------------------------------------
def _explicit_multipliers(geo, problem, v0, gauge, gamma):
    """Multipliers making every constraint rate −γ(C − C0) for ṙ from v0 + Σλφ (Eq. 6).

    The ring's field is the rate of its constraint under the node velocity of Eq. 10 over
    the node's area, a/W (the velocity adjoint a of ρ_{N/2}, W of
    :func:`vesicle.model.ring_models.node_area`): Eq. 10 keeps the node at mid-arclength (the
    pinned ring), and the field carries the tangential part of the ring's radial force
    where the meridian is tilted at the ring; at a mirror-symmetric state it is the
    radial load of :func:`vesicle.model.dynamics.ring_load`."""
    phis = multiplier_fields(geo, problem, explicit=True)
    grads = constraint_gradients(geo, problem, explicit=True)
    vals = constraint_values(geo, problem, explicit=True)
    names = list(phis)
    adj = {j: velocity_adjoint(geo, grads[j]) for j in names}
    if "ring_force" in phis:
        phis["ring_force"] = adj["ring_force"] / ring_models.node_area(geo)
    gauge_rate = {j: float(grads[j][0] @ gauge[0] + grads[j][1] @ gauge[1]) for j in names}

    def solve(active):
        a = np.array([[adj[j] @ phis[k] for k in active] for j in active])
        b = np.array([-gamma * vals[j] - adj[j] @ v0 - gauge_rate[j] for j in active])
        return dict(zip(active, np.linalg.solve(a, b)))

    lam = solve(names)
    if "rod_force" in lam and lam["rod_force"] < 0.0:
        # the rod only pushes: a vesicle longer than the rod feels no force
        lam = solve([k for k in names if k != "rod_force"])
        lam["rod_force"] = 0.0
    vn = v0 + sum(lam[k] * phis[k] for k in names)
    return lam, vn


def _gauge_pull(geo: Geometry, rate: float):
    """Tangential pull of the nodes toward equal chords: v_t = rate (S_i^target − S_i)."""
    s = np.concatenate(([0.0], np.cumsum(geo.chords)))
    target = s[-1] * np.arange(geo.n + 1) / geo.n
    vt = rate * (target - s)
    t_r, t_z = geo.tangent
    gr, gz = vt * t_r, vt * t_z
    gr[0] = gr[-1] = 0.0
    gz[0] = gz[-1] = 0.0
    return gr, gz


def explicit_stable_dt(geo: Geometry, problem: Problem, sigma: float = 0.0) -> float:
    """Largest safe forward-Euler step: 0.03 Δs⁴, and 0.1 Δs²/|σ| under tension."""
    ds = float(np.min(geo.g))
    dt = 0.03 * ds**4
    if sigma:
        dt = min(dt, 0.1 * ds**2 / abs(sigma))
    return dt


def explicit(
    problem: Problem,
    contour: Contour,
    *,
    tol: float = DEFAULT_TOL,
    dt: float | None = None,
    max_steps: int = 10_000_000,
    max_time: float = math.inf,
    max_wall: float = math.inf,
    check_every: int = 200,
    record_every: int = 0,
    asymmetric_kick: float = 0.0,
    kick_time: float = 0.0,
    stop_at_tol: bool = True,
    observer=None,
    observe_every: int = 1,
) -> Result:
    """Relax ``contour`` by the paper's explicit scheme (see module docstring).

    ``observer(t, rho, z, multipliers)`` is called every ``observe_every`` steps (and at
    t = 0); ``stop_at_tol=False`` integrates to ``max_time`` whatever the residual.

    ``asymmetric_kick`` (rod only): for simulated time t < ``kick_time`` the top pole gets
    (1 + kick) and the bottom (1 − kick) times the rod force, the paper's asymmetric start.
    ``record_every`` > 0 stores (t, E, max|v_n|, A, V) every that many steps.
    """
    t0 = time.perf_counter()
    if problem.ring is not None and problem.ring_model != "pinned":
        raise ParameterError(
            "ring_model",
            problem.ring_model,
            "the explicit scheme holds the ring by Eq. 10 at mid-arclength: pinned only",
        )
    rho = contour.rho.copy()
    z = contour.z.copy()
    t = 0.0
    lam: dict[str, float] = {}
    hist = {k: [] for k in ("time", "energy", "residual", "area", "volume")}
    status, message, residual = "not_converged", "", math.inf
    step = 0
    sigma_guess = 0.0
    tol_eff = effective_tol(tol, contour.n)
    for step in range(1, max_steps + 1):
        geo = Geometry(rho, z)
        step_dt = dt if dt is not None else explicit_stable_dt(geo, problem, sigma_guess)
        gamma = 0.02 / step_dt
        v0 = fixed_fields(geo, problem)
        gauge = _gauge_pull(geo, 0.01 / step_dt)
        lam, vn = _explicit_multipliers(geo, problem, v0, gauge, gamma)
        if asymmetric_kick and t < kick_time and "rod_force" in lam:
            vn = vn + asymmetric_kick * lam["rod_force"] * rod_imbalance_load(geo)
        sigma_guess = lam.get("sigma", problem.tension)
        if step % check_every == 0 or step == 1:
            residual = float(np.max(np.abs(vn)))
            if not math.isfinite(residual):
                status, message = "diverged", "non-finite normal velocity"
                break
            if (
                stop_at_tol
                and residual <= tol_eff
                and _constraints_met(geo, problem, explicit=True) < 1e-8
            ):
                status = "converged"
                break
        if record_every and (step - 1) % record_every == 0:
            hist["time"].append(t)
            hist["energy"].append(geo.energy(problem.c0))
            hist["residual"].append(float(np.max(np.abs(vn))))
            hist["area"].append(geo.area)
            hist["volume"].append(geo.volume)
        if observer is not None and (step - 1) % observe_every == 0:
            observer(t, rho, z, lam)
        rdot, zdot = node_velocity(geo, vn)
        rho = rho + step_dt * (rdot + gauge[0])
        z = z + step_dt * (zdot + gauge[1])
        t += step_dt
        bad = bad_shape(Geometry(rho, z)) if step % check_every == 0 else ""
        if bad:
            status, message = "diverged", bad
            break
        if t >= max_time:
            message = "simulated-time budget reached"
            break
        if time.perf_counter() - t0 > max_wall:
            message = "wall-time budget reached"
            break
    else:
        message = "step budget reached"
    if status == "not_converged" and not stop_at_tol:
        geo = Geometry(rho, z)
        v0 = fixed_fields(geo, problem)
        lam, vn = _explicit_multipliers(geo, problem, v0, (0 * rho, 0 * z), 0.0)
        residual = float(np.max(np.abs(vn)))
        if residual <= tol_eff:
            status = "converged"
    return _result(
        "explicit", problem, rho, z, lam, status, residual, step, t, t0, tol, hist, message
    )


# --------------------------------------------------------------------------------------
# fast scheme: pseudo-transient continuation to Newton
# --------------------------------------------------------------------------------------
class Layout:
    """Unknown vector y = [ρ_1..ρ_{N−1}, z_0..z_N, W_0..W_{N−1}, λ_1..λ_m] of the fast
    system (W: the gauge's unknowns, :meth:`vesicle.model.gauge.Gauge.extra`, none for equal
    chords) and its rows [normal 0..N, gauge, constraints]."""

    def __init__(self, n: int, names: tuple[str, ...], gauge: Gauge):
        self.n = n
        self.names = names
        self.gauge = gauge
        self.m = len(names)
        self.n_rho = n - 1
        self.n_z = n + 1
        self.n_w = gauge.extra(n)
        self.off_w = self.n_rho + self.n_z
        self.off_lam = self.off_w + self.n_w
        self.size = self.off_lam + self.m
        self.n_local = (n + 1) + (n - 1) + self.n_w  # normal rows, gauge rows

    def pack(self, rho, z, lam) -> np.ndarray:
        """y of a contour and its multipliers; the gauge unknowns are those that go with
        the nodes (:meth:`vesicle.model.gauge.Gauge.smoothed`)."""
        w = self.gauge.smoothed(rho, z)
        return np.concatenate((rho[1:-1], z, w, [lam.get(k, 0.0) for k in self.names]))

    def unpack(self, y):
        """(ρ, z, W, multipliers) of y; for a batch y (one state per row) ρ, z and W are
        2-D and the multipliers are the first row's (they are never perturbed in a
        batch)."""
        n = self.n
        rho = np.zeros((*y.shape[:-1], n + 1))
        rho[..., 1:-1] = y[..., : self.n_rho]
        z = y[..., self.n_rho : self.off_w]
        w = y[..., self.off_w : self.off_lam]
        lam_vals = y[self.off_lam :] if y.ndim == 1 else y[0, self.off_lam :]
        return rho, z, w, dict(zip(self.names, lam_vals))

    def row_nodes(self) -> np.ndarray:
        """The node each local row is attached to: normal rows 0..N, then the gauge's."""
        return np.concatenate((np.arange(self.n + 1), self.gauge.row_nodes(self.n)))

    def fields(self) -> tuple[tuple[int, int, int], ...]:
        """(first node, last node, offset) of each per-node field of y, for the colouring."""
        out = ((1, self.n - 1, 0), (0, self.n, self.n_rho))
        return out + (((0, self.n - 1, self.off_w),) if self.n_w else ())


class FastSystem:
    """Residual and Jacobian of one linearly implicit step (or of the steady state).

    With a ring, the gauge's monitor carries the grading of the ring model's unknown
    ``ring_shift`` (:func:`vesicle.model.ring_models.grading`), and the constraint rows hold the
    model's position and slip rows (:mod:`vesicle.model.ring_models`).  ``time_accurate``: a
    sliding ring moves with its drag (ζ τ̇ = F t_ρ) instead of sitting where t_ρ = 0 (the
    steady row; the two agree at a steady state with F ≠ 0)."""

    def __init__(self, problem: Problem, n: int, time_accurate: bool = False):
        self.problem = problem
        self.lay = Layout(n, problem.multipliers(), problem.gauge)
        self.groups = colour_groups(self.lay.row_nodes(), self.lay.fields(), band(problem))
        self.graded = ring_models.SHIFT in self.lay.names
        self.ring = ring_models.RingRows(problem, self.lay, time_accurate) if self.graded else None

    def grading(self, lam: dict) -> np.ndarray | None:
        """The ring's grading of the gauge's monitor (None without a ring model)."""
        if not self.graded:
            return None
        return ring_models.grading(self.lay.n, float(lam[ring_models.SHIFT]))

    def local(self, y, y_old, inv_dt, vn_extra=None, geo=None, tie=None):
        """Normal rows inv_dt n·(r − r_old) − v_n and the gauge rows
        (:meth:`vesicle.model.gauge.Gauge.rows`); ``geo``, if given, is the Geometry of ``y``
        (built once by the caller); ``tie``, the ring's tie at the state the differences
        are taken about (:meth:`vesicle.model.ring_models.RingRows.tie`; computed for ``y``
        when not given)."""
        rho, z, w, lam = self.lay.unpack(y)
        if geo is None:
            geo = Geometry(rho, z)
        vn = fixed_fields(geo, self.problem)
        for k, phi in multiplier_fields(geo, self.problem).items():
            vn = vn + lam[k] * phi
        if self.ring is not None and self.ring.tied and lam[ring_models.SLIP]:
            if tie is None:
                tie = self.ring.tie(y, geo)
            vn = vn + self.ring.normal_extra(lam, tie)
        if vn_extra is not None:
            vn = vn + vn_extra
        n_r, n_z = geo.normal
        if inv_dt:
            rho_o, z_o, _, _ = self.lay.unpack(y_old)
            normal = inv_dt * ((rho - rho_o) * n_r + (z - z_o) * n_z) - vn
        else:
            normal = -vn
        gauge = self.problem.gauge.rows(rho, z, w, self.grading(lam))
        return np.concatenate((normal, gauge), axis=-1), geo, vn

    def residual(self, y, y_old, inv_dt, geo=None):
        loc, geo, vn = self.local(y, y_old, inv_dt, geo=geo)
        vals = constraint_values(geo, self.problem)
        if self.ring is not None:
            lam = self.lay.unpack(y)[3]
            self.ring.values(vals, y, y_old, inv_dt, geo, lam)
        cons = [vals[k] / constraint_scale(self.problem, k) for k in self.lay.names]
        return np.concatenate((loc, cons)), geo, vn

    def jacobian(self, y, y_old, inv_dt, r_local, geo, eps=None, exact_tie: bool = False):
        """The sparse Jacobian of :meth:`residual`: the banded local part by coloured
        central differences of step ``eps`` (default 1e-6 times the shortest chord), the
        multiplier columns and the constraint rows exactly.  A tied ring's tie is held
        fixed in the differences (exact where its μ vanishes, at a mirror-symmetric
        state); ``exact_tie`` adds its derivative where μ ≠ 0
        (:meth:`vesicle.model.ring_models.RingRows.tie_derivative`: one solve of the tie's
        linear system for all the state unknowns)."""
        lay = self.lay
        if eps is None:
            eps = 1e-6 * float(np.min(geo.chords))
        tie = None
        if self.ring is not None and self.ring.tied:
            tie = self.ring.tie(y, geo)
        r, c, v = banded_fd(
            lambda yp: self.local(yp, y_old, inv_dt, tie=tie)[0],
            y,
            r_local,
            self.groups,
            eps=eps,
            batched=True,
        )
        rows_all, cols_all, vals_all = [r], [c], [v]
        # multiplier columns of the normal rows: −φ_k
        phis = multiplier_fields(geo, self.problem)
        for a, k in enumerate(lay.names):
            phi = phis[k]
            nz = np.nonzero(phi)[0]
            rows_all.append(nz)
            cols_all.append(np.full(len(nz), lay.off_lam + a))
            vals_all.append(-phi[nz])
        # constraint rows
        grads = constraint_gradients(geo, self.problem)
        if self.ring is not None and self.ring.own_shift_row:
            grads[ring_models.SHIFT] = (np.zeros(lay.n + 1), np.zeros(lay.n + 1))
        for a, k in enumerate(lay.names):
            gr, gz = grads[k]
            scale = constraint_scale(self.problem, k)
            g = np.concatenate((gr[1:-1], gz)) / scale
            nz = np.nonzero(g)[0]
            rows_all.append(np.full(len(nz), lay.n_local + a))
            cols_all.append(nz)
            vals_all.append(g[nz])
        if self.ring is not None:
            lam = lay.unpack(y)[3]
            for rows, cols, vals in self.ring.entries(y, geo, lam, inv_dt):
                rows_all.append(rows)
                cols_all.append(cols)
                vals_all.append(vals)
        r = np.concatenate(rows_all)
        c = np.concatenate(cols_all)
        v = np.concatenate(vals_all)
        jac = sp.csc_matrix((v, (r, c)), shape=(lay.size, lay.size))
        tied = exact_tie and self.ring is not None and self.ring.tied
        if tied and lay.unpack(y)[3].get(ring_models.SLIP):
            jac = (jac + sp.csc_matrix(self.ring.tie_derivative(y, eps))).tocsc()
        return jac


def _initial_multipliers(problem: Problem, geo: Geometry) -> dict[str, float]:
    """Least-squares multipliers for the start: minimise |v_c + Σλφ| (a good Newton start)."""
    phis = multiplier_fields(geo, problem)
    v0 = fixed_fields(geo, problem)
    names = list(phis)
    a = np.stack([phis[k] for k in names], axis=1)
    w = np.sqrt(np.maximum(geo.ops.w * geo.rho * geo.g, 1e-12))
    lam, *_ = np.linalg.lstsq(a * w[:, None], -v0 * w, rcond=None)
    out = dict(zip(names, lam))
    if "rod_force" in out:
        out["rod_force"] = max(out["rod_force"], 0.0)
    return out


def _fast_start(
    sysm: FastSystem, contour: Contour, multipliers: dict[str, float] | None, place: bool
) -> tuple[Contour, dict[str, float]]:
    """The start of :func:`fast`: ``contour`` with its nodes placed by the gauge (if
    ``place`` and they are not already; graded by the ring's shift in ``multipliers``) and
    the multipliers, those given or else :func:`_initial_multipliers`, every one of the
    problem's present."""
    problem, gauge = sysm.problem, sysm.problem.gauge
    grading = None
    if sysm.graded:
        grading = sysm.grading({ring_models.SHIFT: (multipliers or {}).get(ring_models.SHIFT, 0.0)})
    if place and gauge.misplaced(contour.rho, contour.z, grading):
        contour = Contour(*gauge.place(contour.rho, contour.z, grading=grading))
    geo = contour.geometry()
    lam0 = dict(multipliers) if multipliers else _initial_multipliers(problem, geo)
    for k in sysm.lay.names:
        lam0.setdefault(k, 0.0)
    return contour, lam0


def _at_steady_state(
    sysm: FastSystem,
    tol: float,
    y: np.ndarray,
    vn: np.ndarray,
    residual: float,
    geo: Geometry,
    lam: dict[str, float],
) -> bool:
    """The steady-state criterion of :func:`fast` (module docstring) at the state ``y``
    (``vn`` its normal velocity, ``residual`` = max|v_n|, ``geo`` its geometry and ``lam``
    its multipliers): max|v_n| at most the effective tolerance, raised to twice the
    measured round-off noise of v_n when the residual is within a factor 10 of it, and the
    constraints met."""
    tol_eff = effective_tol(tol, sysm.lay.n, float(np.min(geo.chords)))
    if tol_eff < residual <= 10.0 * tol_eff:
        tol_eff = max(tol_eff, 2.0 * roundoff_noise(sysm, y, vn))
    return residual <= tol_eff and _constraints_met(geo, sysm.problem, lam) < _CONSTRAINT_RTOL


def fast(
    problem: Problem,
    contour: Contour,
    *,
    tol: float = DEFAULT_TOL,
    dt0: float = 1e-4,
    dt_max: float = 1e12,
    max_steps: int = 400,
    max_wall: float = math.inf,
    multipliers: dict[str, float] | None = None,
    record: bool = False,
    dt_fixed: float | None = None,
    max_time: float = math.inf,
    stop_at_tol: bool = True,
    observer=None,
) -> Result:
    """Relax ``contour`` to the steady state by pseudo-transient continuation (see module
    docstring).  ``multipliers`` warm-starts σ, p and the forces (from a neighbouring
    solution).

    With ``dt_fixed`` the step stays fixed: a time-accurate (first-order, L-stable)
    linearly implicit Euler integration of the dynamics up to ``max_time``;
    ``observer(t, rho, z, multipliers)`` is then called after every step (and at t = 0).
    """
    t0 = time.perf_counter()
    sysm = FastSystem(problem, contour.n, time_accurate=bool(dt_fixed))
    lay = sysm.lay
    gauge = problem.gauge
    contour, lam0 = _fast_start(sysm, contour, multipliers, place=not dt_fixed)
    dt = dt_fixed if dt_fixed else dt0
    y = lay.pack(contour.rho, contour.z, lam0)
    t = 0.0
    if observer is not None:
        observer(0.0, contour.rho, contour.z, lam0)
    hist = {k: [] for k in ("time", "energy", "residual", "dt")}
    status, message = "not_converged", "step budget reached"
    # the residual of the current state (y_old = y: the inv_dt term vanishes, so it serves
    # every step from this state, accepted or rejected)
    r, geo, vn = sysm.residual(y, y, 0.0)
    residual = float(np.max(np.abs(vn)))
    prev = max(residual, 1e-300)
    prev_rms = math.sqrt(max(geo.integrate(vn**2), 0.0) / geo.area)
    steps = 0
    rejected = 0
    stalled = 0
    lu, reuse = None, False  # the last step's LU factors, and whether the next reuses them
    tol_eff = effective_tol(tol, contour.n, float(np.min(geo.chords)))
    while steps < max_steps:
        if time.perf_counter() - t0 > max_wall:
            message = "wall-time budget reached"
            break
        inv_dt = 0.0 if dt >= dt_max else 1.0 / dt
        # a chord step (the last factors, no new Jacobian) while the iteration contracts
        # fast; the right-hand side is always the steady residual, so the factors' step
        # size only damps the update (never with dt_fixed: the integration stays exact)
        chord = reuse and lu is not None and not dt_fixed
        try:
            if not chord:
                lu = spla.splu(sysm.jacobian(y, y, inv_dt, r[: lay.n_local], geo))
            dy = lu.solve(-r)
        except (RuntimeError, ValueError) as exc:  # singular matrix
            dy = np.full_like(y, np.nan)
            lu = None
            message = f"linear solve failed: {exc}"
        y_new = y + dy
        rho_n, z_n, _, lam_n = lay.unpack(y_new)
        geo_n = Geometry(rho_n, z_n)
        bad = "non-finite step" if not np.all(np.isfinite(dy)) else bad_shape(geo_n, gauge)
        if bad and dt_fixed:
            status, message = "diverged", bad
            break
        if bad:
            lu, reuse = None, False
            rejected += 1
            dt *= 0.1
            if rejected > 30 or dt < 1e-14:
                status, message = "diverged", bad
                break
            continue
        steps += 1
        t += dt if inv_dt else 0.0
        y = y_new
        r, geo, vn = sysm.residual(y, y, 0.0, geo_n)
        residual = float(np.max(np.abs(vn)))
        # the next Newton step keeps this factor while the iteration contracts fast
        reuse = residual <= CHORD_RATIO * prev
        if record:
            hist["time"].append(t)
            hist["energy"].append(geo_n.energy(problem.c0))
            hist["residual"].append(residual)
            hist["dt"].append(dt)
        if not math.isfinite(residual):
            status, message = "diverged", "non-finite normal velocity"
            break
        if observer is not None:
            observer(t, rho_n, z_n, lam_n)
        if dt_fixed:
            if t >= max_time * (1 - 1e-12):
                converged = residual <= tol_eff
                status, message = ("converged" if converged else "not_converged"), ""
                break
            continue
        if stop_at_tol and _at_steady_state(sysm, tol, y, vn, residual, geo_n, lam_n):
            status, message = "converged", ""
            break
        stalled = stalled + 1 if (dt >= dt_max and residual > 0.5 * prev) else 0
        if stalled >= 8:
            message = "residual stalled above the tolerance (round-off level?)"
            break
        # switched evolution relaxation on the area-weighted rms of v_n (the max over nodes
        # jumps from step to step), with the squared ratio: dt ∝ 1/rms² lets the iteration
        # reach the Newton regime in about ten steps
        rms = math.sqrt(max(geo_n.integrate(vn**2), 0.0) / geo_n.area)
        dt = min(dt_max, dt * min(4.0, max(0.25, (prev_rms / max(rms, 1e-300)) ** 2)))
        prev_rms = rms
        prev = residual
    rho, z, _, lam = lay.unpack(y)
    return _result("fast", problem, rho, z, lam, status, residual, steps, t, t0, tol, hist, message)


@limited
def relax(
    problem: Problem,
    contour: Contour,
    method: str = "fast",
    **kwargs,
) -> Result:
    """Relax ``contour`` under ``problem`` with the named integrator (``explicit``/``fast``)."""
    if method not in METHODS:
        raise ParameterError("method", method, f"must be one of {', '.join(METHODS)}")
    tol = kwargs.get("tol", DEFAULT_TOL)
    check_range("tol", tol, 0.0, 1.0, lo_open=True)
    return (
        explicit(problem, contour, **kwargs)
        if method == "explicit"
        else fast(problem, contour, **kwargs)
    )
