r"""The phase boundaries of Figs. 2b and 3c as curves in v, by two-parameter continuation.

Each boundary is started from the special point of the family's branch file at a start
volume v₀ (:mod:`vesicle.filaments.rod.branches`, :mod:`vesicle.filaments.ring.branches`: every
branch of one
v continued once by the engine, its special points located on it; which stored state is
which boundary is read by :func:`vesicle.filaments.special_points.rod_points` and
:func:`vesicle.filaments.special_points.ring_points`, where each boundary is defined) and then
traced in v by :mod:`vesicle.numerics.two_parameter` on the filament systems of
:class:`vesicle.filaments.system.FilamentSystem` (the ring's ``_RingSystem``, the rod's
``_RodSystem``) with the reduced volume as the second parameter: the volume row
V/(v V_sphere) − 1 is the only one that depends on v, so ∂F/∂v = −V/(v² V_sphere) in that
row is exact (:meth:`~vesicle.filaments.system.FilamentSystem.volume_derivative`), and so is the
parameter derivative of the Jacobian (the volume row of J u, times −1/v).

What each boundary is, as a regular curve
    fold (``prolate_fold``, ``oblate_fold``)
        the mirror-symmetric Jacobian F_x singular: the minimally augmented system
        [F; g] with A = F_x (:class:`~vesicle.numerics.two_parameter.MinimallyAugmented`).
    symmetry-breaking branch point (``ell_branch_point``; ``ell_metastable_end`` where the
    branch point is supercritical)
        the mirror-antisymmetric block of the whole Jacobian singular at a symmetric state
        (a zero antisymmetric growth rate of −J y = μ B y: the block is singular exactly
        there): [F; g] with A = Q_e,antiᵀ J(Q_y x) Q_y,anti, g's gradient from the
        directional difference of J along the antisymmetric null vector (off the sector).
    zero of a force (``prolate_force_zero``, ``oblate_force_zero``, ``ell_free``)
        the filament's multiplier f = 0: a curve of free shapes with ρ_{N/2} = r (ring) or
        z_N − z_0 = ℓ (rod) (:class:`~vesicle.numerics.two_parameter.Conditioned`).
    energy crossing (``r_c``; ``ell_energy_crossing`` where the branch point is
    subcritical)
        two states at the same r (ℓ) with equal energies
        (:class:`~vesicle.numerics.two_parameter.Crossing`; the energy gradients by central
        differences of a batch of contours), started from the two states the branch file
        stores at the located crossing.  Where the branch point is supercritical the
        one-tube energy is below the symmetric one on the whole one-tube branch and the
        energies meet at the branch point
        (:func:`vesicle.filaments.special_points.rod_energy_crossing`),
        so ``ell_energy_crossing`` is the branch-point curve there.

What is not a regular special point, and how it is traced
    ``oblate_end``
        the oblate's first pass ends at its fold or where the poles touch, whichever comes
        first.  Below the v where the contact begins to cut the first pass the end is the
        curve of z_N = z_0 on the oblate (a condition), started from the last state of the
        oblate's lower side at :data:`V_CONTACT_START` and traced up to its fold in v,
        v_cut; above v_cut the end is the oblate's fold.  Two pieces (``piece`` says
        which), a jump in r at v_cut.
    ``ell_protrusion``
        the zero of min C2 over the nodes 3..(the widest parallel of the lobe)
        (:func:`vesicle.filaments.rod.protrusion_measure`): a minimum over nodes, smooth only while
        the same node holds it.  Traced per piece as the zero of C2 at that node, each
        piece ending where another node's C2 in the range turns negative (a test
        function); the next piece starts there with that node.  The curve has a kink at
        each switch.
    ``ell_metastable_end``
        a fold of the one-tube branch where the branch point is subcritical, a rising
        zero of the antisymmetric growth rate (a branch point of the symmetric branch)
        where it is supercritical.  Traced as the one the start's branch file says; where
        the criticality changes along the branch-point curve (the sign of its pitchfork
        coefficient) the tracing stops and the per-v points are the fallback
        (``fallback`` says where).
    Curves that end inside the range (a branch that stops existing, pole contact, a
    shape check failing) end there; the reason is in ``lower_end_reason`` and
    ``upper_end_reason``.  Where the end is a failure of the tracing rather than the
    boundary's own, the grid volumes past it are read per v from their branch files.

The same boundaries traced in the spontaneous curvature c0 at one v (:func:`traced_in_c0`:
the (c0, ℓ) and (c0, r) diagrams) are the same curves with c0 as the second parameter: c0
enters the residual only through the normal velocity's 2 c0 C1 C2 − ½ c0² H (Eq. 1's
variational derivative), a quadratic, so ∂F/∂c0 by a central difference is exact
(:meth:`~vesicle.filaments.system.FilamentSystem.c0_residual_derivative`), and so is the c0
derivative of the energy in a crossing; the branch files checked against are those of
each c0 at that v.  The ring's oblate end is then its fold (the pole-contact piece
belongs to the curves in v below v_cut).

The Dataset has dims (boundary, point): ``v``, ``location`` (r or ℓ), ``energy``,
``force``, ``pole_distance``, ``on_grid`` (1 where the point was solved at exactly a
grid volume, the targets of the continuation), ``piece``, ``pitchfork_coefficient``; per
boundary ``method``, ``start_v``, ``start_location`` (the per-v located value the curve
was started from), ``start_traced`` (the curve's value there), the ends and their
reasons, and ``fallback`` (docs/pipeline.md lists them with their units).
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np
import scipy.sparse as sp
import xarray as xr

from vesicle.errors import ParameterError, check_choice, check_range
from vesicle.filaments import branch_file, special_points
from vesicle.model.datasets import provenance
from vesicle.model.dynamics import CENTRE
from vesicle.model.geometry import Geometry
from vesicle.model.units import FORCE_UNIT
from vesicle.model.variables import var
from vesicle.numerics.continuation import (
    CALLBACK_ERRORS,
    Branch,
    Settings,
    continue_branch,
    factorised,
)
from vesicle.numerics.threads import limited
from vesicle.numerics.two_parameter import (
    Condition,
    Conditioned,
    Crossing,
    Family,
    JacobianBlock,
    MinimallyAugmented,
    pitchfork_coefficient,
    trace,
)
from vesicle.pipeline.config import C0_MAX
from vesicle.pipeline.families import FAMILIES as FAMILY_REGISTRY
from vesicle.pipeline.families import FILAMENTS

__all__ = [
    "BOUNDARIES",
    "FAMILIES",
    "PAPER_GRID",
    "V_CONTACT_START",
    "V_START",
    "branch_file_at",
    "failed_c0_curves",
    "failed_curves",
    "read_branch_files",
    "to_json",
    "traced_boundaries",
    "traced_in_c0",
]

#: the two diagrams
FAMILIES = FILAMENTS

#: the v of config/paper.yaml's sweeps: 0.5, 0.525, ..., 0.95
PAPER_GRID = tuple(round(0.5 + 0.025 * k, 10) for k in range(19))

#: the boundaries of each diagram and what they are (the family registry)
BOUNDARIES = {name: FAMILY_REGISTRY[name].boundaries for name in FILAMENTS}

#: the reduced volume the curves are started from
V_START = 0.7

#: the second parameters a boundary is traced in: the reduced volume (Figs. 2b, 3c) or the
#: spontaneous curvature at one v (the (c0, ℓ) and (c0, r) diagrams)
SECOND_PARAMETERS = ("v", "c0")

#: the step of the central differences in c0 (exact at any step: the residual and the
#: energy are quadratic in c0)
C0_STEP = 0.5

#: largest step of the tracing in its arclength sqrt(dv² + dλ² + mean node displacement²)
#: (chord iterations), and of a minimally augmented system (full Newton)
STEP_MAX = 0.3
STEP_MAX_AUGMENTED = 0.4
STEP_MIN = 1e-6
#: the tracing's corrector: chord iterations, the step control's target (the residual of
#: a condition or a crossing is cheap, its Jacobian is not: many chord iterations per
#: point; ell_free at N = 120: 56 points with STEP_MAX 0.3 and target 8, 110 with 0.1
#: and 5)
TARGET_NEWTON = 6
MAX_NEWTON = 12
TARGET_NEWTON_AUGMENTED = 5
#: steps between border updates of a minimally augmented system
REFRESH_EVERY = 4
#: points per direction, at most
MAX_POINTS = 300
#: |g| ≤ G_TOL ‖∇g‖ (a first-order distance in R0 to the singular set; g carries the
#: round-off of the difference Jacobian, about 1e-10 of that) and |E_a − E_b| ≤ ENERGY_TOL
G_TOL = 1e-8
ENERGY_TOL = 1e-11
#: |f| ≤ FORCE_TOL, |z_N − z_0| ≤ CONTACT_TOL, |C2_k| ≤ CURVATURE_TOL at a traced point
FORCE_TOL = 1e-11
CONTACT_TOL = 1e-11
CURVATURE_TOL = 1e-10
#: step of the central differences of the energy and of C2 in the node coordinates
NODE_STEP = 1e-6


# ----------------------------------------------------------------------------------------
# a filament system as a family in (λ, v)
# ----------------------------------------------------------------------------------------
class _VolumeFamily:
    """A :class:`vesicle.filaments.system.FilamentSystem` as a
    :class:`~vesicle.numerics.two_parameter.Family`
    in (λ, μ), with a small cache of whole-space Jacobians shared with its blocks.

    ``second``: the second parameter μ, ``v`` (the reduced volume: ∂F/∂v exact, in the
    volume row) or ``c0`` (the spontaneous curvature of Eq. 1: ∂F/∂c0 exact, the residual
    being quadratic in c0, :meth:`~vesicle.filaments.system.FilamentSystem.c0_residual_derivative`;
    J_c0 u by a central directional difference of it)."""

    def __init__(self, fs, second: str = "v"):
        self.fs = fs
        self.second = check_choice("second", second, SECOND_PARAMETERS)
        self._jac: dict = {}
        n_nodes = fs.lay.n_rho + fs.lay.n_z
        self.n_nodes = n_nodes
        self.family = Family(self.residual, self.jacobian, fs.norm)

    def hold(self, mu: float) -> None:
        """Hold the second parameter at μ."""
        if self.second == "v":
            self.fs.set_volume(mu)
        else:
            self.fs.set_c0(mu)

    def whole_jacobian(self, y: np.ndarray, lam: float, v: float) -> sp.csc_matrix:
        self.hold(v)
        key = (float(v), y.tobytes())
        if key not in self._jac:
            if len(self._jac) >= 3:
                self._jac.pop(next(iter(self._jac)))
            self._jac[key] = self.fs.jacobian_at(y)
        return self._jac[key]

    def residual(self, x: np.ndarray, lam: float, v: float) -> np.ndarray:
        self.hold(v)
        return self.fs.residual(x, lam)

    def jacobian(self, x: np.ndarray, lam: float, v: float):
        fs = self.fs
        jac = self.whole_jacobian(fs.lift(x), lam, v)
        f_x = sp.csc_matrix(fs.qe_t @ jac @ fs.qy)
        if self.second == "c0":
            return f_x, fs.f_lam, fs.c0_derivative(x, lam)
        return f_x, fs.f_lam, fs.volume_derivative(x, lam)

    def parameter_derivative(self, y, lam, v, u):
        """(J_λ u, J_μ u): J does not depend on λ; in v only its volume row does
        (∇V/(v V_sphere): its derivative is that row over −v), exactly; in c0 the
        directional derivative of ∂F/∂c0 along u, by a central difference."""
        if self.second == "c0":
            self.hold(v)
            size = float(np.max(np.abs(u)))
            eps = NODE_STEP * max(1.0, float(np.max(np.abs(y)))) / max(size, 1e-300)
            fs = self.fs
            d = fs.c0_residual_derivative(y + eps * u) - fs.c0_residual_derivative(y - eps * u)
            return np.zeros(y.size), d / (2.0 * eps)
        ju = self.whole_jacobian(y, lam, v) @ u
        d = np.zeros(y.size)
        i = self.fs.i_volume
        d[i] = -ju[i] / v
        return np.zeros(y.size), d

    def block(self, sector: str, central: bool = False) -> JacobianBlock:
        """The block of the whole Jacobian at the symmetric state whose singularity a curve
        follows: the system's own sector (a fold) or the antisymmetric one (a
        symmetry-breaking branch point)."""
        fs = self.fs
        if sector == "antisymmetric":
            left, right = fs.qe_anti, fs.qy_anti
        else:
            left, right = fs.qe, fs.qy
        return JacobianBlock(
            jacobian=self.whole_jacobian,
            lift=fs.qy,
            left=left,
            right=right,
            parameter_derivative=self.parameter_derivative,
            central=central,
        )

    # --- scalars of a state -------------------------------------------------------------
    def geometry(self, x: np.ndarray) -> Geometry:
        rho, z, _ = self.fs.unpack(x)
        return Geometry(rho, z)

    def force(self, x: np.ndarray) -> float:
        return float(self.fs.unpack(x)[2][self.fs.load]) / FORCE_UNIT

    def force_condition(self) -> Condition:
        """f = 0: the filament's multiplier, exact gradient."""
        fs = self.fs
        row = np.asarray(fs.qy[fs.i_load].todense()).ravel() / FORCE_UNIT
        return Condition(
            lambda x, lam, v: self.force(x), lambda x, lam, v: (row, 0.0, 0.0), FORCE_TOL
        )

    def contact_condition(self) -> Condition:
        """z_N − z_0 = 0 (the poles touch), exact gradient."""
        fs = self.fs
        i0 = fs.lay.n_rho
        i1 = i0 + fs.n
        row = np.asarray((fs.qy[i1] - fs.qy[i0]).todense()).ravel()
        return Condition(
            lambda x, lam, v: float(fs.lift(x)[i1] - fs.lift(x)[i0]),
            lambda x, lam, v: (row, 0.0, 0.0),
            CONTACT_TOL,
        )

    def node_gradient(self, x: np.ndarray, fn) -> np.ndarray:
        """∇_x of a scalar of the contour, ``fn(Geometry of a batch) -> (batch,)``, by
        central differences in every node coordinate at once (one batch of contours)."""
        fs = self.fs
        y = fs.lift(x)
        k = self.n_nodes
        batch = np.repeat(y[None, :], 2 * k, axis=0)
        idx = np.arange(k)
        batch[idx, idx] += NODE_STEP
        batch[k + idx, idx] -= NODE_STEP
        rho, z, _, _ = fs.lay.unpack(batch)
        vals = np.asarray(fn(Geometry(rho, z)), dtype=float)
        gy = np.zeros(y.size)
        gy[:k] = (vals[:k] - vals[k:]) / (2.0 * NODE_STEP)
        return np.asarray(fs.qy.T @ gy).ravel()

    def energy_scalar(self) -> Condition:
        """The energy of Eq. 1; in c0 (the second parameter) with its derivative in c0,
        exact by a central difference (E is quadratic in c0)."""
        if self.second == "c0":

            def grad(x, lam, mu):
                geo = self.geometry(x)
                d_mu = (geo.energy(mu + C0_STEP) - geo.energy(mu - C0_STEP)) / (2.0 * C0_STEP)
                return self.node_gradient(x, lambda g: g.energy(mu)), 0.0, float(d_mu)

            return Condition(lambda x, lam, mu: self.geometry(x).energy(mu), grad)
        c0 = self.fs.problem.c0
        return Condition(
            lambda x, lam, v: self.geometry(x).energy(c0),
            lambda x, lam, v: (self.node_gradient(x, lambda g: g.energy(c0)), 0.0, 0.0),
        )

    def curvature_condition(self, node: int) -> Condition:
        """C2 at ``node`` = 0."""
        return Condition(
            lambda x, lam, v: float(self.geometry(x).c2[node]),
            lambda x, lam, v: (self.node_gradient(x, lambda g: g.c2[:, node]), 0.0, 0.0),
            CURVATURE_TOL,
        )

    # --- the shape check of a traced point --------------------------------------------------
    def state_check(self, new_x, new_s, prev_x, prev_tx, prev_s, contact: bool = False):
        """The system's check (bad shape, poles in contact, a jump) on the state part of
        two points of an extended system; with ``contact`` touching poles are allowed."""
        fs = self.fs
        new = SimpleNamespace(x=new_x, s=new_s)
        prev = SimpleNamespace(y=np.append(prev_x, 0.0), tangent=np.append(prev_tx, 0.0), s=prev_s)
        reason = fs.check(new, prev)
        if reason == "poles in contact" and contact:
            pd = self.geometry(new_x).pole_distance
            if abs(pd) <= 1e-8:
                return None
        return reason


# ----------------------------------------------------------------------------------------
# one traced curve
# ----------------------------------------------------------------------------------------
@dataclass
class _Piece:
    """The points of one traced piece of a boundary (ordered in v along the curve)."""

    v: np.ndarray
    location: np.ndarray
    states: list  # per point: (family, x) pairs of the state(s)
    on_grid: np.ndarray
    lower_end: str
    upper_end: str
    label: str
    meta: dict = field(default_factory=dict)


#: how far past the ends of the v range a run goes (its last point is dropped)
_END_MARGIN = 1e-7


def _settings(weights: np.ndarray, v_min: float, v_max: float, grid, **kw) -> Settings:
    base = {
        "mode": "arclength",
        "newton": "chord",
        "ds": 0.5 * STEP_MAX,
        "ds_min": STEP_MIN,
        "ds_max": STEP_MAX,
        "tol": 1.0,
        "max_newton": MAX_NEWTON,
        "target_newton": TARGET_NEWTON,
        "max_steps": MAX_POINTS,
        # the ends of the range a margin out, so that a grid volume at an end is a target
        # (solved at exactly it) like the others; points past the ends are dropped
        "lam_min": float(v_min) - _END_MARGIN,
        "lam_max": float(v_max) + _END_MARGIN,
        "targets": tuple(
            sorted({float(v_min), float(v_max), *(float(g) for g in grid if v_min <= g <= v_max)})
        ),
        "x_weight": weights,
        "lam_weight": 1.0,
        "detect_folds": True,
        "detect_branch_points": False,
        "locate_tol": 1e-10,
    }
    base.update(kw)
    return Settings(**base)


def _points(branch: Branch, v_range=None, grid=()) -> list[tuple[float, np.ndarray, bool]]:
    """(v, z, on_grid) of the regular points and the targets of a traced run, in the order
    of the arclength (the points past the ends of ``v_range`` dropped; ``on_grid``: a
    target at a volume of ``grid``, or the start of the run when it lies at one: both are
    solved at exactly their v)."""
    pts = [
        (float(s), float(v), z, k == 0 and any(abs(v - g) < 1e-12 for g in grid))
        for k, (s, v, z) in enumerate(zip(branch.s, branch.lam, branch.x))
    ]
    for q in branch.special:
        if q.kind in ("target", "bound") and q.status == "located":
            hit = q.kind == "target" and any(abs(q.lam - g) < 1e-10 for g in grid)
            pts.append((float(q.point.s), float(q.lam), q.x, hit))
    if v_range is not None:  # the targets are solved at their v to round-off
        pts = [p for p in pts if v_range[0] - 1e-10 <= p[1] <= v_range[1] + 1e-10]
    pts.sort(key=lambda p: p[0])
    out = []
    for _, v, z, grid in pts:
        # one point per v: a run stops where its curve turns back in v (a fold in v), so
        # two consecutive points at one v are one point solved twice (the start at a grid
        # volume and the target or bound located there again, to round-off)
        if out and abs(out[-1][0] - v) < 1e-12:
            out[-1] = (out[-1][0], out[-1][1], out[-1][2] or grid)
            continue
        out.append((v, z, grid))
    return out


def _end_reason(branch: Branch) -> str:
    if branch.status == "bound":
        return f"end of the range, v={branch.lam[-1]:.6g}"
    if branch.status == "stopped" and branch.special and branch.special[-1].kind == "fold":
        return (
            f"turns back in v at v={branch.lam[-1]:.10g} (a boundary has one value per v: "
            "past the turn the zero traced is another special point)"
        )
    return branch.message


class _Curve:
    """Tracing of one extended system in both directions of v from a start."""

    def __init__(self, ext, fams: Sequence[_VolumeFamily], sizes: Sequence[int], contact=False):
        self.ext = ext
        self.fams = list(fams)
        self.sizes = list(sizes)
        self.contact = contact
        self.v_range: tuple[float, float] | None = None  # set by the first run
        self.grid: tuple = ()
        self.kw: dict = {}  # the corrector's options of the last run
        self.targets: tuple = ()

    def split(self, z: np.ndarray) -> list[np.ndarray]:
        out, i = [], 0
        for n in self.sizes:
            out.append(z[i : i + n])
            i += n
        return out

    def check(self, new, prev):
        xs_new = self.split(new.x)
        xs_prev = self.split(prev.x)
        ts_prev = self.split(prev.tangent[:-1])
        for fam, xn, xp, tp in zip(self.fams, xs_new, xs_prev, ts_prev):
            reason = fam.state_check(xn, new.s, xp, tp, prev.s, self.contact)
            if reason:
                return reason
        return None

    def weights(self) -> np.ndarray:
        return np.concatenate([f.fs.x_weight for f in self.fams] + [np.ones(1)])

    def run(self, z0, v0, v_min, v_max, grid, direction, tests=None, stop_at=(), **kw):
        if self.v_range is None:
            self.v_range = (v_min, v_max)
            self.grid = tuple(grid)
        if isinstance(self.ext, MinimallyAugmented):
            # every residual of [F; g] costs a Jacobian (for g): full Newton converges in
            # fewer of them than chord iterations do (measured: 114 against 224 Jacobians
            # for one side of the prolate fold curve, N = 48)
            kw = {
                "newton": "full",
                "target_newton": TARGET_NEWTON_AUGMENTED,
                "ds_max": STEP_MAX_AUGMENTED,
                **kw,
            }
        # a boundary has one value per v: a curve that turns back in v (a fold in v)
        # stops there
        stop_at = tuple(stop_at) + (() if "fold" in stop_at else ("fold",))
        st = _settings(
            self.weights(), v_min, v_max, grid, direction=direction, stop_at=stop_at, **kw
        )
        self.kw = {k: kw[k] for k in ("newton", "max_newton") if k in kw}
        self.targets = st.targets
        out = trace(
            self.ext,
            z0,
            v0,
            st,
            refresh_every=REFRESH_EVERY if isinstance(self.ext, MinimallyAugmented) else 0,
            tests=tests,
            check=self.check,
        )
        if out.lam.size:
            self.snap(out)
        return out

    def snap(self, branch: Branch) -> None:
        """A target the engine could not solve at exactly its v (its corrector from the
        interpolation between two points failed; the engine then locates it along the
        arclength, to within 1e-7 or so in v) is solved at exactly that v here, from the
        located state."""
        for q in branch.special:
            if q.kind != "target" or q.status != "located":
                continue
            g = min(self.targets, key=lambda t: abs(t - q.lam), default=None)
            if g is None or abs(g - q.lam) < 1e-12 or abs(g - q.lam) > 1e-4:
                continue
            st = _settings(self.weights(), *self.v_range, (), max_steps=0, **self.kw)
            b = continue_branch(self.ext.system, q.x, g, st)
            if b.lam.size:
                q.point.x, q.point.lam = b.x[0], float(b.lam[0])

    def piece(self, lower: Branch | None, upper: Branch | None, label: str) -> _Piece:
        """The points of the two runs from one start, in the order of v along the curve
        (the start once); either run may be None (a piece traced one way)."""
        low = _points(lower, self.v_range, self.grid)[::-1] if lower is not None else []
        up = _points(upper, self.v_range, self.grid) if upper is not None else []
        # the two runs start from the same point (each corrects it: equal to round-off)
        same = low and up and abs(low[-1][0] - up[0][0]) < 1e-12
        if same:
            low[-1] = (low[-1][0], low[-1][1], low[-1][2] or up[0][2])
        pts = low + (up[1:] if same else up)
        v = np.array([p[0] for p in pts])
        loc = np.array([float(p[1][-1]) for p in pts])
        states = [list(zip(self.fams, self.split(p[1]))) for p in pts]
        return _Piece(
            v=v,
            location=loc,
            states=states,
            on_grid=np.array([p[2] for p in pts]),
            lower_end="traced one way only" if lower is None else _end_reason(lower),
            upper_end="traced one way only" if upper is None else _end_reason(upper),
            label=label,
        )

    def both(self, z0, v0, v_min, v_max, grid, label, **kw) -> tuple[_Piece, Branch, Branch]:
        t0 = time.perf_counter()
        lower = self.run(z0, v0, v_min, v_max, grid, -1, **kw)
        upper = self.run(z0, v0, v_min, v_max, grid, 1, **kw)
        if lower.lam.size == 0 or upper.lam.size == 0:
            raise ArithmeticError(f"the {label} curve did not start at v={v0:g}: {lower.message}")
        piece = self.piece(lower, upper, label)
        piece.meta["wall_time"] = time.perf_counter() - t0
        return piece, lower, upper


# ----------------------------------------------------------------------------------------
# the branch files the curves start from (and fall back on)
# ----------------------------------------------------------------------------------------
def branch_file_at(
    family: str, v: float, n: int, tol: float, max_wall: float = 1800.0, c0: float = 0.0
) -> xr.Dataset:
    """The family's branch file at v (and spontaneous curvature c0) as ``vesicle
    boundaries`` computes it
    (:func:`vesicle.filaments.phase_boundaries.rod_boundaries`,
    :func:`vesicle.filaments.phase_boundaries.ring_boundaries`:
    the rod's one-tube branch followed
    :data:`vesicle.filaments.phase_boundaries.ROD_ONE_TUBE_REACH` past
    its branch point, no seeded branch; both ring branches through their folds)."""
    from vesicle.filaments.phase_boundaries import ROD_ONE_TUBE_REACH
    from vesicle.filaments.ring import branches as ring_branches
    from vesicle.filaments.rod import branches as rod_branches

    if family == "rod":
        return rod_branches.compute(
            v,
            n=n,
            tol=tol,
            one_tube_reach=ROD_ONE_TUBE_REACH,
            seeded=False,
            max_wall=max_wall,
            c0=c0,
        )
    return ring_branches.compute(v, n=n, tol=tol, max_wall=max_wall, c0=c0)


def read_branch_files(paths: Sequence, by: str = "v") -> dict[float, xr.Dataset]:
    """Branch files (netCDF) by their v (``by="v"``, for :func:`traced_boundaries`'s
    ``branches``) or by their c0 (``by="c0"``, for :func:`traced_in_c0`)."""
    by = check_choice("by", by, SECOND_PARAMETERS)
    out = {}
    for path in paths:
        ds = branch_file.open_branch_file(path)
        if ds.attrs.get("v") is None:
            raise ParameterError("branches", str(path), "must be a branch file of one v")
        key = _key(ds.attrs["v"]) if by == "v" else _key(float(ds.attrs.get("c0", 0.0)))
        if key in out:
            raise ParameterError("branches", str(path), f"repeats {by} = {key:g}")
        out[key] = ds
    return out


def _key(v: float) -> float:
    return round(float(v), 10)


class _BranchFiles:
    """The branch files of one family, N and tol by the second parameter μ (``second``):
    by v at one spontaneous curvature ``c0`` (None: that of the given files, which must
    share one, else 0), or by c0 at one reduced volume ``v``; those given, and those
    computed here (:func:`branch_file_at`) when a μ is first asked for."""

    def __init__(
        self,
        family,
        n,
        tol,
        max_wall,
        given: Mapping | None,
        *,
        second: str = "v",
        c0: float | None = None,
        v: float | None = None,
    ):
        self.family, self.n, self.tol, self.max_wall = family, int(n), float(tol), max_wall
        self.second = check_choice("second", second, SECOND_PARAMETERS)
        self.files: dict[float, xr.Dataset] = {}
        self.oblate_only: dict[float, xr.Dataset] = {}
        self._points: dict[float, dict] = {}
        self.computed: list[float] = []
        self.wall_time = 0.0
        given = dict(given or {})
        if self.second == "v" and c0 is None:
            found = {_key(float(ds.attrs.get("c0", 0.0))) for ds in given.values()}
            if len(found) > 1:
                raise ParameterError(
                    "branches", sorted(found), "must be branch files of one c0 (traced in v)"
                )
            c0 = found.pop() if found else 0.0
        if self.second == "c0" and v is None:
            raise ParameterError("v", v, "must be given: the volume of the curves in c0")
        self.c0 = None if self.second == "c0" else float(c0)
        self.v = None if self.second == "v" else _key(v)
        for key, ds in given.items():
            self._check(key, ds)
            self.files[_key(key)] = ds

    def at(self, key: float) -> tuple[float, float]:
        """(v, c0) of the branch file at μ = ``key``."""
        return (_key(key), self.c0) if self.second == "v" else (self.v, _key(key))

    def _check(self, key, ds: xr.Dataset) -> None:
        a = ds.attrs
        v, c0 = self.at(key)
        what = f"{self.second}={key:g}"
        want = (
            f"{self.family} branch files at N = {self.n}, tol = {self.tol:g}, v = {v:g} and "
            f"c0 = {c0:g}"
        )
        n = int(a.get("N", a.get("n", -1)))  # (a failed file keeps the job's options)
        if str(a.get("family")) != self.family or n != self.n:
            raise ParameterError("branches", what, f"must be {want}")
        if _key(float(a.get("c0", 0.0))) != _key(c0) or _key(a.get("v", math.nan)) != v:
            raise ParameterError("branches", what, f"must be {want}")
        failed = int(a.get("failed", 0))
        if not failed and float(a.get("tol", math.nan)) != self.tol:
            raise ParameterError("branches", what, f"must be {want}")

    def get(self, v: float) -> xr.Dataset:
        k = _key(v)
        if k not in self.files:
            t0 = time.perf_counter()
            at_v, c0 = self.at(k)
            self.files[k] = branch_file_at(
                self.family, at_v, self.n, self.tol, self.max_wall, c0=c0
            )
            self.wall_time += time.perf_counter() - t0
            self.computed.append(k)
        return self.files[k]

    def oblate(self, v: float) -> xr.Dataset:
        """The ring's branch file at v if at hand, else one of the oblate branch alone
        (kept apart: it holds no prolate boundaries)."""
        k = _key(v)
        if k in self.files:
            return self.files[k]
        if k not in self.oblate_only:
            from vesicle.filaments.ring import branches as ring_branches

            t0 = time.perf_counter()
            at_v, c0 = self.at(k)
            self.oblate_only[k] = ring_branches.compute(
                at_v, n=self.n, tol=self.tol, inits=("oblate",), max_wall=self.max_wall, c0=c0
            )
            self.wall_time += time.perf_counter() - t0
            self.computed.append(k)
        return self.oblate_only[k]

    def points(self, v: float) -> dict:
        """The special points of the branch file at v (:mod:`vesicle.filaments.special_points`);
        ``{"error": ...}`` where it failed."""
        from vesicle.pipeline.sweep import is_failed

        k = _key(v)
        if k not in self._points:
            try:
                ds = self.get(k)
            except (ArithmeticError, ParameterError, ValueError) as exc:
                self._points[k] = {"error": f"{type(exc).__name__}: {exc}"}
                return self._points[k]
            if is_failed(ds):
                self._points[k] = {"error": str(ds.attrs.get("message", "failed"))}
            elif self.family == "rod":
                self._points[k] = special_points.rod_points(ds)
            else:
                self._points[k] = special_points.ring_points(ds)
        return self._points[k]


def _stored(ds: xr.Dataset, source: str, kind, value: float | None, names=()) -> int | None:
    """The stored state of ``source`` and ``kind`` (a test of ``names``, if given) whose
    parameter is ``value`` exactly: the state :mod:`vesicle.filaments.special_points` read that
    value from."""
    if value is None:
        return None
    par = ds.attrs["parameter"]
    for i in branch_file.select(ds, source, kind):
        if names and str(ds["name"].values[i]) not in names:
            continue
        if float(ds[par].values[i]) == float(value):
            return int(i)
    return None


def _x_of(fs, ds: xr.Dataset, i: int) -> np.ndarray:
    """The unknowns of the system ``fs`` for the stored state i (:func:`branch_file.state`;
    the ring stores its force multiplier as ``force``)."""
    rho, z, lam = branch_file.state(ds, i)
    if "force" not in lam and "force" in ds:
        lam["force"] = FORCE_UNIT * float(ds["force"].values[i])
    names = {"force": fs.load}
    centre = [k for k in CENTRE if k in fs.lay.names]
    out = {}
    for k, val in lam.items():
        if k == "centre":
            for c in centre:
                out[c] = val if math.isfinite(val) else 0.0
        else:
            out[names.get(k, k)] = val
    return fs.pack(rho, z, out)


def _usable(ds: xr.Dataset, v: float, family: str) -> xr.Dataset:
    from vesicle.pipeline.sweep import is_failed

    if is_failed(ds):
        raise ArithmeticError(
            f"the {family} branch file at v={v:g} failed: {ds.attrs.get('message', '')}"
        )
    return ds


# ----------------------------------------------------------------------------------------
# the ring (Fig. 3c)
# ----------------------------------------------------------------------------------------
#: the reduced volume the oblate's pole-contact end is started from (below the v where
#: the first pass of the oblate begins to be cut by pole contact: v_cut = 0.66454 at
#: N = 120, in (0.65, 0.7) at N = 32)
V_CONTACT_START = 0.6


def _first_pass_state(ds: xr.Dataset, source: str, kind: str, value, names=()) -> int | None:
    """The stored special point of the first pass (segment 0) at exactly ``value``."""
    i = _stored(ds, source, kind, value, names)
    if i is not None and int(ds["segment"].values[i]) != 0:
        return None
    return i


def _lower_end_state(ds: xr.Dataset, source: str) -> int:
    """The last stored step of the lower side of a ring branch."""
    steps = branch_file.select(ds, source, ("free", "step", "bound"))
    return int(steps[np.argmin(ds["arclength"].values[steps])])


def _ring_curves(v0, v_min, v_max, grid, files: _BranchFiles, max_wall) -> tuple[dict, dict]:
    from vesicle.filaments import ring

    n, tol = files.n, files.tol
    t0 = time.perf_counter()
    ds0 = _usable(files.get(v0), v0, "ring")
    start = special_points.ring_points(ds0)
    at_v, c0 = files.at(v0)
    t_start = time.perf_counter() - t0

    def family():
        fs = ring._RingSystem(at_v, n, tol, ring.RING_GAUGE, c0)
        fs.deadline = time.perf_counter() + max_wall
        return _VolumeFamily(fs, files.second)

    pieces: dict[str, list[_Piece]] = {}
    info: dict[str, dict] = {"start": {"v": v0, "wall_time": t_start, "per_v": start}}

    def record(name, piece, method, started_from, **extra):
        if "lower_cut" in extra:
            piece.lower_end = extra["lower_cut"]
        pieces.setdefault(name, []).append(piece)
        info.setdefault(name, {}).update(method=method, start_location=started_from, **extra)

    # the oblate's pole contact: started below the v where it begins to cut the first pass,
    # traced up to its fold in v (there the pole distance along the branch touches zero:
    # above it the first pass reaches the oblate's fold)
    # (in v only: traced in c0 at one v, the oblate's end is the one the start's v has)
    v_cut, contact = None, None
    vc = V_CONTACT_START
    if files.second == "v" and vc < v0:  # (below v_min too: v_cut may lie inside the range)
        t1 = time.perf_counter()
        ds_c = _usable(files.oblate(vc), vc, "ring")
        at = special_points.ring_points(ds_c)
        info["start_contact"] = {"v": vc, "wall_time": time.perf_counter() - t1}
        if at["oblate_fold"] is None and str(at["oblate_end_reason"]).startswith("pole contact"):
            fam = family()
            i_c = _lower_end_state(ds_c, "oblate")
            x_c = _x_of(fam.fs, ds_c, i_c)
            r_end = float(ds_c["r"].values[i_c])
            ext = Conditioned(fam.family, fam.contact_condition())
            curve = _Curve(ext, [fam], [x_c.size], contact=True)
            curve.v_range, curve.grid = (v_min, v_max), tuple(grid)  # the points kept
            z_c = np.append(x_c, r_end)
            t2 = time.perf_counter()
            lo_c = min(v_min, vc)
            at_ends = (v_min, *grid)  # v_min a target also when the start lies below it
            lower = curve.run(z_c, vc, lo_c, v_max, at_ends, -1) if vc > v_min else None
            upper = curve.run(z_c, vc, lo_c, v_max, at_ends, 1, stop_at=("fold",))
            if upper.lam.size and (lower is None or lower.lam.size):
                contact = curve.piece(lower, upper, "pole contact")
                contact.meta["wall_time"] = time.perf_counter() - t2
                if upper.status == "stopped":
                    v_cut = float(upper.lam[-1])
                    contact.upper_end = (
                        f"fold in v at v={v_cut:.10g}: above it the poles of the oblate's "
                        "first pass do not touch (the end is its fold)"
                    )
                info["oblate_end"] = {"contact_start_location": float(at["oblate_end"])}
    if v_cut is not None and v_cut <= v_min:
        contact = None  # the contact cuts the first pass only below the range
    low_oblate = v_min if v_cut is None else max(v_min, v_cut)
    cut_note = (
        {}
        if v_cut is None
        else {
            "lower_cut": f"below v={v_cut:.10g} the oblate's first pass ends by pole "
            "contact before this boundary (per-v: none)"
        }
    )

    # folds: minimally augmented on F_x of the symmetric sector
    for name, source, lo in (
        ("prolate_fold", "prolate", v_min),
        ("oblate_fold", "oblate", low_oblate),
    ):
        r0 = start[name]
        i = _first_pass_state(ds0, source, "fold", r0)
        if i is None:
            info[name] = {"method": "fold", "note": f"no {name} at the start v={v0:g}"}
            continue
        fam = family()
        ext = MinimallyAugmented(fam.family, fam.block("symmetric"), g_tol=G_TOL)
        x0 = _x_of(fam.fs, ds0, i)
        curve = _Curve(ext, [fam], [x0.size])
        piece, _, _ = curve.both(np.append(x0, r0), v0, lo, v_max, grid, "fold")
        extra = cut_note if name == "oblate_fold" else {}
        record(name, piece, "fold: minimally augmented F_x (symmetric sector)", r0, **extra)
    # force zeros: curves of free shapes
    for name, source, lo in (
        ("prolate_force_zero", "prolate", v_min),
        ("oblate_force_zero", "oblate", low_oblate),
    ):
        r0 = start[name]
        i = _first_pass_state(ds0, source, "zero", r0, ("force",))
        if i is None:
            info[name] = {"method": "force zero", "note": f"no {name} at the start v={v0:g}"}
            continue
        fam = family()
        ext = Conditioned(fam.family, fam.force_condition())
        x0 = _x_of(fam.fs, ds0, i)
        piece, _, _ = _Curve(ext, [fam], [x0.size]).both(
            np.append(x0, r0), v0, lo, v_max, grid, "force zero"
        )
        extra = cut_note if name == "oblate_force_zero" else {}
        record(name, piece, "zero of the ring force (free shapes, f = 0)", r0, **extra)
    # the energy crossing, from the two states the branch file stores there
    r0 = start["r_c"]
    ia = _stored(ds0, "prolate", "crossing", r0)
    ib = _stored(ds0, "oblate", "crossing", r0)
    if ia is not None and ib is not None:
        fa, fb = family(), family()
        xa, xb = _x_of(fa.fs, ds0, ia), _x_of(fb.fs, ds0, ib)
        ext = Crossing(
            fa.family, fb.family, fa.energy_scalar(), fb.energy_scalar(), xa.size, tol=ENERGY_TOL
        )
        curve = _Curve(ext, [fa, fb], [xa.size, xb.size])
        piece, _, _ = curve.both(np.concatenate((xa, xb, [r0])), v0, low_oblate, v_max, grid, "r_c")
        record(
            "r_c",
            piece,
            "energy crossing: prolate and oblate states, equal energies",
            r0,
            **cut_note,
        )
    else:
        info["r_c"] = {"method": "energy crossing", "note": start.get("r_c_note", "")}
    # the oblate's end: pole contact below v_cut, its fold above
    ends = [p for p in (contact, *pieces.get("oblate_fold", [])) if p is not None]
    if ends:
        pieces["oblate_end"] = ends
        info.setdefault("oblate_end", {}).update(
            method="pole contact (z_N = z_0 on the oblate) below the v where the contact "
            "stops cutting the first pass, the oblate's fold above (a jump in r there)",
            start_location=start["oblate_end"],
        )
    return pieces, info


# ----------------------------------------------------------------------------------------
# the rod (Fig. 2b)
# ----------------------------------------------------------------------------------------
def _lobe_min_node(geo: Geometry, exclude: int | None = None) -> tuple[int, float]:
    """The node 3..i (i the widest parallel of the lobe at pole 0) of the smallest C2, and
    that C2 (:func:`vesicle.filaments.rod.protrusion_measure` on one side; ``exclude`` left out)."""
    rho, c2 = geo.rho, geo.c2
    half = len(rho) // 2
    drop = np.flatnonzero(np.diff(rho[: half + 1]) < 0.0)
    i_max = int(drop[0]) if drop.size else half
    nodes = [j for j in range(3, i_max + 1) if j != exclude]
    if not nodes:
        return -1, math.inf
    j = min(nodes, key=lambda k: c2[k])
    return int(j), float(c2[j])


#: the switches between the protrusion curve's pieces are located to this in v (a grid
#: volume within it of a switch would be solved on the other piece: a kink, no error)
SWITCH_TOL = 1e-8

#: pieces of the protrusion curve per direction, at most (at N = 120 the node of the
#: smallest C2 moves by one node every 0.02-0.05 in v)
MAX_PIECES = 80


def _protrusion(fam_factory, x0, ell0, v0, v_min, v_max, grid) -> tuple[list[_Piece], dict]:
    """The zero of the protrusion measure traced per piece of one node (module
    docstring): each direction from the start, a new piece where another node's C2 turns
    negative."""
    t0 = time.perf_counter()
    runs = {}
    nodes_used = []
    for direction in (-1, 1):
        fam = fam_factory()
        node, _ = _lobe_min_node(fam.geometry(x0))
        z, v = np.append(x0, ell0), v0
        out = []
        for _ in range(MAX_PIECES):
            ext = Conditioned(fam.family, fam.curvature_condition(node))

            # the node the last piece ended on has C2 = 0 to the switch's tolerance at the
            # start of this one: the test is shifted by twice its size there (and by ten
            # times C2's tolerance), so that it does not stop the piece at once
            at_start = _lobe_min_node(fam.geometry(z[:-1]), exclude=node)[1]
            shift = 10 * CURVATURE_TOL + 2 * max(0.0, -at_start)

            def others(p, fam=fam, node=node, shift=shift):
                return _lobe_min_node(fam.geometry(p.x[:-1]), exclude=node)[1] + shift

            curve = _Curve(ext, [fam], [x0.size])
            b = curve.run(
                z,
                v,
                v_min,
                v_max,
                grid,
                direction,
                tests={"others": others},
                stop_at=("others",),
                locate_tol=SWITCH_TOL,
            )
            if b.lam.size == 0:
                break
            out.append((curve, b, node))
            nodes_used.append(node)
            stop = b.special[-1] if b.special else None
            if b.status != "stopped" or stop.kind == "fold":
                break
            z, v = stop.x, float(stop.lam)
            node = _lobe_min_node(fam.geometry(z[:-1]), exclude=node)[0]
        runs[direction] = out
    pieces = []
    for curve, b, node in runs[-1][::-1]:
        pieces.append(curve.piece(b, None, f"C2 = 0 at node {node}"))
    for k, (curve, b, node) in enumerate(runs[1]):
        first = k == 0 and pieces
        p = curve.piece(None, b, f"C2 = 0 at node {node}")
        if first:  # the start is already the last point of the lower side
            p = _drop_first(p)
        pieces.append(p)
    if pieces:
        pieces[0].meta["wall_time"] = time.perf_counter() - t0
    return pieces, {"nodes": sorted(set(nodes_used))}


def _subset(p: _Piece, keep: np.ndarray, **ends) -> _Piece:
    """The points ``keep`` (a mask) of a piece, its per-point metadata with them; ``ends``
    (``lower_end``, ``upper_end``) replace its end reasons."""
    keep = np.asarray(keep, bool)
    meta = {
        k: (np.asarray(m)[keep] if isinstance(m, np.ndarray) and m.shape == keep.shape else m)
        for k, m in p.meta.items()
    }
    return _Piece(
        v=p.v[keep],
        location=p.location[keep],
        states=[st for st, k in zip(p.states, keep) if k],
        on_grid=p.on_grid[keep],
        lower_end=ends.get("lower_end", p.lower_end),
        upper_end=ends.get("upper_end", p.upper_end),
        label=p.label,
        meta=meta,
    )


def _drop_first(p: _Piece) -> _Piece:
    keep = np.ones(p.v.size, bool)
    keep[:1] = False
    return _subset(p, keep)


def _criticality(fam: _VolumeFamily, ext: MinimallyAugmented, piece: _Piece) -> np.ndarray:
    """c of ℓ − ℓ_bp = c a² (:func:`vesicle.numerics.two_parameter.pitchfork_coefficient`, a the
    amplitude along the antisymmetric null vector scaled to a largest entry 1) at the
    grid points of the branch-point curve (NaN elsewhere): c > 0 supercritical (the
    one-tube branch toward longer rods), c < 0 subcritical; and its error, from the
    same differences with twice the step."""
    fs = fam.fs
    out = np.full(piece.v.size, np.nan)
    err = np.full(piece.v.size, np.nan)
    for k, (st, v, ell, grid) in enumerate(
        zip(piece.states, piece.v, piece.location, piece.on_grid)
    ):
        if not grid:
            continue
        x = st[0][1]
        try:
            _, w, psi = ext.test(x, ell, v)
            phi = np.asarray(fs.qy_anti @ w).ravel()
            scale = float(np.max(np.abs(phi)))
            phi = phi / scale
            left = np.asarray(fs.qe_anti @ psi).ravel()
            f_x, f_lam, _ = fam.jacobian(x, ell, v)
            lu = factorised(sp.csc_matrix(f_x))
            y_lam = fs.lift(-lu.solve(np.asarray(f_lam)))
            y = fs.lift(x)

            def whole(yy):
                return fs.sysm.residual(yy, yy, 0.0)[0]

            def solve_sym(r, lu=lu):
                return fs.lift(lu.solve(np.asarray(fs.qe_t @ r).ravel()))

            c1 = pitchfork_coefficient(whole, y, phi, left, y_lam, solve_sym, step=1e-3)
            c2 = pitchfork_coefficient(whole, y, phi, left, y_lam, solve_sym, step=2e-3)
            out[k] = c1
            err[k] = abs(c2 - c1) / 3.0 + 1e-12 * abs(c1)  # the h² term of the differences
        except CALLBACK_ERRORS:
            continue
    return out, err


def _same_type(bp: _Piece, kind: str, info: dict, name: str) -> _Piece:
    """The branch-point curve as the boundary ``name`` where the branch point has the
    type it has at the start (the sign of the pitchfork coefficient there): cut at the
    first grid volume on each side where the sign differs (past it the tracing stops and
    the per-v location takes over)."""
    c = bp.meta.get("pitchfork", np.full(bp.v.size, np.nan))
    err = bp.meta.get("pitchfork_error", np.zeros(bp.v.size))
    want = 1.0 if kind == "supercritical" else -1.0
    # the other type only where c has the other sign by more than three times its error
    # and by more than 1e-3 of its largest size on the curve (below that the pitchfork is
    # degenerate to within what the per-v functions resolve: at N = 120 c falls from 3.1
    # at v = 0.7 to -4e-4 at v = 0.95, where vesicle.filaments.phase_boundaries finds the one-tube
    # branch
    # supercritical at its amplitude 0.02; reported in pitchfork_coefficient, not cut)
    size = float(np.nanmax(np.abs(c))) if np.any(np.isfinite(c)) else 0.0
    bad = np.flatnonzero(np.isfinite(c) & (want * c < -np.maximum(3.0 * err, 1e-3 * size)))
    if not bad.size:
        return bp
    i0 = int(np.argmin(np.abs(bp.v - float(info["start"]["v"]))))
    lo = max([i for i in bad if i < i0], default=-1) + 1
    hi = min([i for i in bad if i > i0], default=bp.v.size)
    cut = _Piece(
        v=bp.v[lo:hi],
        location=bp.location[lo:hi],
        states=bp.states[lo:hi],
        on_grid=bp.on_grid[lo:hi],
        lower_end=bp.lower_end
        if lo == 0
        else f"the branch point changes type near "
        f"v={bp.v[lo - 1]:.6g} (pitchfork coefficient {c[lo - 1]:.3g})",
        upper_end=bp.upper_end
        if hi == bp.v.size
        else f"the branch point changes type near "
        f"v={bp.v[hi]:.6g} (pitchfork coefficient {c[hi]:.3g})",
        label=bp.label,
        meta=dict(bp.meta),
    )
    info.setdefault(name, {})["type_change"] = "yes"
    return cut


def _within_type(piece: _Piece, bp: _Piece, kind: str, info: dict, name: str) -> _Piece:
    """``piece`` kept over the v range where the branch point has its start type."""
    cut = _same_type(bp, kind, info, name)
    if cut is bp:
        return piece
    lo, hi = float(cut.v.min()), float(cut.v.max())
    keep = (piece.v >= lo) & (piece.v <= hi)
    out = _Piece(
        v=piece.v[keep],
        location=piece.location[keep],
        states=[st for st, k in zip(piece.states, keep) if k],
        on_grid=piece.on_grid[keep],
        lower_end=cut.lower_end,
        upper_end=cut.upper_end,
        label=piece.label,
        meta=dict(piece.meta),
    )
    return out


def _rod_curves(v0, v_min, v_max, grid, files: _BranchFiles, max_wall) -> tuple[dict, dict]:
    from vesicle.filaments.rod import continuation as rod
    from vesicle.model.gauge import POINT_LOAD

    n, tol = files.n, files.tol
    t0 = time.perf_counter()
    ds0 = _usable(files.get(v0), v0, "rod")
    start = special_points.rod_points(ds0)
    at_v, c0 = files.at(v0)
    t_start = time.perf_counter() - t0
    problem = rod.rod_problem(at_v, None, c0=c0, gauge=POINT_LOAD)

    def family(sector: str = "symmetric") -> _VolumeFamily:
        fs = rod._RodSystem(problem, n, tol, POINT_LOAD, sector)
        fs.deadline = time.perf_counter() + max_wall
        return _VolumeFamily(fs, files.second)

    pieces: dict[str, list[_Piece]] = {}
    info: dict[str, dict] = {"start": {"v": v0, "wall_time": t_start, "per_v": start}}
    kind = start["branch_point_type"]

    def traced(name, i, ext_for, method, sector="symmetric"):
        fam = family(sector)
        ext = ext_for(fam)
        x0 = _x_of(fam.fs, ds0, i)
        ell0 = float(ds0["ell"].values[i])
        curve = _Curve(ext, [fam], [x0.size])
        piece, _, _ = curve.both(np.append(x0, ell0), v0, v_min, v_max, grid, name)
        pieces[name] = [piece]
        info[name] = {"method": method, "start_location": ell0}
        piece.meta["system"] = (fam, ext)
        return piece

    def fold_of(sector, central=False):
        # an antisymmetric block is crossed transversally by the symmetric branch (F_x
        # regular): its tolerance is a bound on the error in ℓ; a fold's a distance
        scale = "branch" if sector == "antisymmetric" else "gradient"
        return lambda fam: MinimallyAugmented(
            fam.family, fam.block(sector, central), g_tol=G_TOL, scale=scale
        )

    i = _stored(ds0, "symmetric", "zero", start["ell_free"], ("force",))
    if i is not None:
        traced(
            "ell_free",
            i,
            lambda fam: Conditioned(fam.family, fam.force_condition()),
            "zero of the rod force (free shapes, f = 0)",
        )
    i = _stored(ds0, "symmetric", "zero", start["ell_branch_point"], ("growth_antisymmetric",))
    bp = None
    if i is not None:
        bp = traced(
            "ell_branch_point",
            i,
            fold_of("antisymmetric"),
            "branch point: minimally augmented antisymmetric block of the Jacobian",
        )
    i = _stored(ds0, "symmetric", "zero", start["ell_protrusion"], ("protrusion",))
    if i is not None:
        fam = family()
        x0 = _x_of(fam.fs, ds0, i)
        ell0 = float(ds0["ell"].values[i])
        ps, meta = _protrusion(family, x0, ell0, v0, v_min, v_max, grid)
        pieces["ell_protrusion"] = ps
        info["ell_protrusion"] = {
            "method": "zero of C2 at the node of the smallest C2 of the lobe, per piece "
            "(a new piece where another node's C2 turns negative)",
            "start_location": ell0,
            **meta,
        }
    if bp is not None:
        fam, ext = bp.meta["system"]
        t1 = time.perf_counter()
        bp.meta["pitchfork"], bp.meta["pitchfork_error"] = _criticality(fam, ext, bp)
        bp.meta["wall_time"] += time.perf_counter() - t1
    if kind == "supercritical":
        if bp is not None:
            pieces["ell_energy_crossing"] = [_same_type(bp, kind, info, "ell_energy_crossing")]
            info["ell_energy_crossing"] = {
                "method": "branch point (supercritical at the start: the energies meet "
                "there; " + str(start["energy_crossing_method"]) + ")",
                "start_location": start["ell_energy_crossing"],
            }
        names = ("growth_antisymmetric", "growth_symmetric")
        i = _stored(ds0, "symmetric", "zero", start["ell_metastable_end"], names)
        if i is not None:
            name = str(ds0["name"].values[i])
            sector = "antisymmetric" if name == "growth_antisymmetric" else "symmetric"
            end_piece = traced(
                "ell_metastable_end",
                i,
                fold_of(sector),
                f"rising zero of the {sector} growth rate (supercritical at the start): "
                f"minimally augmented {sector} block",
            )
            if bp is not None:
                pieces["ell_metastable_end"] = [
                    _within_type(end_piece, bp, kind, info, "ell_metastable_end")
                ]
    elif kind == "subcritical":
        i = _stored(ds0, "one_tube", "fold", start["ell_metastable_end"])
        if i is not None:
            traced(
                "ell_metastable_end",
                i,
                fold_of("symmetric"),
                "fold of the one-tube branch (subcritical at the start): minimally "
                "augmented F_x of the whole space",
                sector="full",
            )
        ell = start["ell_energy_crossing"]
        ia = _stored(ds0, "symmetric", "crossing", ell)
        ib = _stored(ds0, "one_tube", "crossing", ell)
        if ia is not None and ib is not None:
            fa, fb = family(), family("full")
            xa, xb = _x_of(fa.fs, ds0, ia), _x_of(fb.fs, ds0, ib)
            ext = Crossing(
                fa.family,
                fb.family,
                fa.energy_scalar(),
                fb.energy_scalar(),
                xa.size,
                tol=ENERGY_TOL,
            )
            curve = _Curve(ext, [fa, fb], [xa.size, xb.size])
            piece, _, _ = curve.both(
                np.concatenate((xa, xb, [ell])), v0, v_min, v_max, grid, "energy crossing"
            )
            pieces["ell_energy_crossing"] = [piece]
            info["ell_energy_crossing"] = {
                "method": "energy crossing of the symmetric and one-tube states",
                "start_location": ell,
            }
    for name, _ in BOUNDARIES["rod"]:
        info.setdefault(name, {"method": "", "note": f"not found at the start v={v0:g}"})
    info["branch_point_type_at_start"] = kind
    return pieces, info


# ----------------------------------------------------------------------------------------
# the Dataset
# ----------------------------------------------------------------------------------------
def _scalars(states) -> tuple[float, float, float]:
    if not states:
        return math.nan, math.nan, math.nan
    fam, x = states[0]
    geo = fam.geometry(x)
    return geo.energy(fam.fs.problem.c0), fam.force(x), geo.pole_distance


def _own(pieces: dict, name: str) -> list[_Piece]:
    """The pieces of a boundary traced for it (not shared with one listed before it)."""
    seen = set()
    for other, ps in pieces.items():
        if other == name:
            break
        seen.update(id(p) for p in ps)
    return [p for p in pieces.get(name, []) if id(p) not in seen]


#: the per-point columns of a curve
_COLUMNS = (
    "v",
    "location",
    "energy",
    "force",
    "pole_distance",
    "on_grid",
    "piece",
    "pitchfork_coefficient",
    "pitchfork_error",
    "per_v_location",
)


def _dataset(family, pieces, info, grid, n, tol, v_range, wall, files) -> xr.Dataset:
    names = [b for b, _ in BOUNDARIES[family]]
    long_names = dict(BOUNDARIES[family])
    rows = []
    for name in names:
        cols = {k: [] for k in _COLUMNS}
        for k, p in enumerate(pieces.get(name, [])):
            nan = np.full(p.v.size, np.nan)
            cs = p.meta.get("pitchfork", nan) if name == "ell_branch_point" else nan
            es = p.meta.get("pitchfork_error", nan) if name == "ell_branch_point" else nan
            ref = p.meta.get("per_v", nan)
            for v, loc, st, g, c, ce, r in zip(p.v, p.location, p.states, p.on_grid, cs, es, ref):
                e, f, pd = _scalars(st)
                for key, val in zip(cols, (v, loc, e, f, pd, g, k, c, ce, r)):
                    cols[key].append(val)
        rows.append(cols)
    npt = max([len(r["v"]) for r in rows] + [1])

    def pad(key, fill=np.nan, dtype=float):
        out = np.full((len(names), npt), fill, dtype=dtype)
        for i, r in enumerate(rows):
            out[i, : len(r[key])] = r[key]
        return out

    def per(key, default=""):
        return np.array([str(info.get(nm, {}).get(key, default)) for nm in names], dtype=object)

    def ends(which):
        out = []
        for nm in names:
            ps = pieces.get(nm, [])
            if not ps:
                out.append(info.get(nm, {}).get("note", "not traced"))
                continue
            p = ps[0] if which == "lower" else ps[-1]
            out.append(p.lower_end if which == "lower" else p.upper_end)
        return np.array(out, dtype=object)

    def end_v(which):
        out = []
        for r in rows:
            v = np.asarray(r["v"])
            out.append(float(v.min() if which == "lower" else v.max()) if v.size else np.nan)
        return np.array(out)

    start_loc = np.array([float(info.get(nm, {}).get("start_location") or np.nan) for nm in names])
    v0 = float(info["start"]["v"])
    traced_at_start = np.full(len(names), np.nan)
    for i, r in enumerate(rows):
        v = np.asarray(r["v"])
        hit = np.flatnonzero(np.abs(v - v0) < 1e-13)
        if hit.size:
            traced_at_start[i] = r["location"][hit[0]]
    labels = np.array(
        ["; ".join(f"{k}: {p.label}" for k, p in enumerate(pieces.get(nm, []))) for nm in names],
        dtype=object,
    )
    dims = ("boundary", "point")
    bd = ("boundary",)
    figure = FAMILY_REGISTRY[family].figure
    walls = [sum(p.meta.get("wall_time", 0.0) for p in _own(pieces, nm)) for nm in names]
    ds = xr.Dataset(
        {
            "v": var("v", pad("v"), dims),
            "location": var("location", pad("location"), dims),
            "energy": var("energy", pad("energy"), dims),
            "force": var("force", pad("force"), dims, comment="the filament's multiplier"),
            "pole_distance": var("pole_distance", pad("pole_distance"), dims),
            "on_grid": var("on_grid", pad("on_grid", 0, np.int8), dims),
            "piece": var("piece", pad("piece", -1, np.int8), dims),
            "pitchfork_coefficient": var(
                "pitchfork_coefficient",
                pad("pitchfork_coefficient"),
                dims,
                comment="at the grid points of the branch-point curve, NaN elsewhere",
            ),
            "pitchfork_error": var("pitchfork_error", pad("pitchfork_error"), dims),
            "per_v_location": var("per_v_location", pad("per_v_location"), dims),
            "curve_points": var(
                "curve_points", np.array([len(r["v"]) for r in rows], np.int32), bd
            ),
            "wall_time": var(
                "wall_time",
                np.array(walls),
                bd,
                comment="of tracing the boundary's curve (its own pieces; the start's branch "
                "file not included)",
            ),
            "boundary_long_name": var(
                "boundary_long_name",
                np.array([long_names[nm] for nm in names], dtype=object),
                bd,
            ),
            "curve_method": var("curve_method", per("method"), bd),
            "curve_pieces": var("curve_pieces", labels, bd),
            "start_v": var("start_v", np.full(len(names), v0), bd),
            "start_location": var("start_location", start_loc, bd),
            "start_traced": var("start_traced", traced_at_start, bd),
            "lower_end_v": var("lower_end_v", end_v("lower"), bd),
            "upper_end_v": var("upper_end_v", end_v("upper"), bd),
            "lower_end_reason": var("lower_end_reason", ends("lower"), bd),
            "upper_end_reason": var("upper_end_reason", ends("upper"), bd),
            "curve_fallback": var("curve_fallback", per("fallback", "none"), bd),
        },
        coords={
            "boundary": var(
                "boundary", np.array(names, dtype=object), bd, comment=f"Fig. {figure}"
            ),
            "point": var(
                "point", np.arange(npt), ("point",), comment="index along a boundary's curve"
            ),
        },
    )
    extra = {k: v for k, v in info.items() if not isinstance(v, dict) and k != "c0"}
    ds.attrs.update(
        provenance(
            family=family,
            kind="boundary_curves",
            method="two-parameter continuation in v (vesicle.pipeline.traced_boundaries)",
            N=int(n),
            tol=float(tol),
            c0=float(info.get("c0", 0.0)),
            v_min=float(v_range[0]),
            v_max=float(v_range[1]),
            v_start=v0,
            grid=[float(g) for g in grid],
            start_wall_time=float(
                info["start"]["wall_time"] + info.get("start_contact", {}).get("wall_time", 0.0)
            ),
            branch_files_computed=[float(v) for v in files.computed],
            branch_files_wall_time=float(files.wall_time),
            wall_time_total=float(wall),
            **extra,
        )
    )
    return ds


@limited
def traced_boundaries(
    family: str,
    v_range: tuple[float, float] = (0.5, 0.95),
    n: int = 120,
    tol: float = 1e-8,
    *,
    v_start: float = V_START,
    grid: Sequence[float] | None = None,
    max_wall: float = 1800.0,
    branches: Mapping[float, xr.Dataset] | None = None,
    c0: float | None = None,
) -> xr.Dataset:
    """The boundary curves of the ``family`` diagram (``rod``: Fig. 2b in (v, ℓ);
    ``ring``: Fig. 3c in (v, r)) over ``v_range`` at N = ``n`` intervals (module
    docstring), each started at ``v_start`` (moved into the range if outside it) from its
    special point in the family's branch file there and traced in v, every ``grid``
    volume in the range solved exactly (default :data:`PAPER_GRID`).

    ``branches``: branch files by v (of :mod:`vesicle.filaments.rod.branches` or
    :mod:`vesicle.filaments.ring.branches` at this N and ``tol``): the start's, the ring's contact
    start's (:data:`V_CONTACT_START`) and those of the grid volumes where a curve falls
    back on per-v location; a v not given is computed here (:func:`branch_file_at`).
    ``max_wall``: wall-time budget of each curve's systems, seconds.  ``c0``: the
    spontaneous curvature of every branch file and curve (None: that of the given branch
    files, which must share one; 0 if none is given).
    """
    family = check_choice("family", family, FAMILIES)
    v_min, v_max = (float(a) for a in v_range)
    check_range("v_min", v_min, 0.0, 1.0, lo_open=True)
    check_range("v_max", v_max, 0.0, 1.0, lo_open=True)
    if not v_min < v_max:
        raise ParameterError("v_max", v_max, f"must exceed v_min = {v_min:g}")
    check_range("max_wall", max_wall, 0.0, None, lo_open=True)
    v0 = _key(min(max(float(v_start), v_min), v_max))
    grid = PAPER_GRID if grid is None else tuple(_key(g) for g in grid)
    t0 = time.perf_counter()
    if c0 is not None:
        c0 = check_range("c0", c0, -C0_MAX, C0_MAX)
    files = _BranchFiles(family, n, tol, float(max_wall), branches, c0=c0)
    fn = _rod_curves if family == "rod" else _ring_curves
    pieces, info = fn(v0, v_min, v_max, grid, files, float(max_wall))
    info["c0"] = float(files.get(v0).attrs.get("c0", 0.0))
    _cross_check(family, pieces, info, grid, files)
    _fall_back(family, pieces, info, grid, (v_min, v_max), files)
    wall = time.perf_counter() - t0
    return _dataset(family, pieces, info, grid, n, tol, (v_min, v_max), wall, files)


#: the variables of a curves Dataset named after v, and their names traced in c0
_C0_NAMES = {
    "v": "c0",
    "start_v": "start_c0",
    "lower_end_v": "lower_end_c0",
    "upper_end_v": "upper_end_c0",
    "per_v_location": "per_c0_location",
}


@limited
def traced_in_c0(
    family: str,
    v: float = V_START,
    c0_range: tuple[float, float] = (-1.0, 2.0),
    n: int = 120,
    tol: float = 1e-8,
    *,
    c0_start: float = 0.0,
    grid: Sequence[float] | None = None,
    max_wall: float = 1800.0,
    branches: Mapping[float, xr.Dataset] | None = None,
) -> xr.Dataset:
    """The boundaries of the ``family`` diagram at one reduced volume ``v`` as curves in
    the spontaneous curvature c0 (Eq. 1) over ``c0_range``: the (c0, ℓ) diagram of the rod,
    the (c0, r) one of the ring.  The same tracing as :func:`traced_boundaries` with c0 as
    the second parameter (:class:`_VolumeFamily` ``second="c0"``): each boundary started
    from its special point in the branch file at ``c0_start`` (moved into the range) and
    every ``grid`` c0 in the range (default: the ends) solved exactly and checked against
    its branch file where it is at hand.  The ring's oblate end is traced as the end the
    start has (its fold; the pole-contact piece of the curves in v is not started).

    ``branches``: branch files at ``v`` by c0 (:func:`read_branch_files` with
    ``by="c0"``); a c0 not given is computed here.  The Dataset is that of
    :func:`traced_boundaries` with the variables named after v named after c0 (``c0``,
    ``start_c0``, ``lower_end_c0``, ``upper_end_c0``, ``per_c0_location``) and the
    attributes ``parameter`` = ``c0``, ``v``, ``c0_min``, ``c0_max``, ``c0_start``.
    """
    family = check_choice("family", family, FAMILIES)
    v = check_range("v", v, 0.0, 1.0, lo_open=True)
    lo, hi = (check_range(k, x, -C0_MAX, C0_MAX) for k, x in zip(("c0_min", "c0_max"), c0_range))
    if not lo < hi:
        raise ParameterError("c0_max", hi, f"must exceed c0_min = {lo:g}")
    check_range("max_wall", max_wall, 0.0, None, lo_open=True)
    mu0 = _key(min(max(float(c0_start), lo), hi))
    grid = (lo, hi) if grid is None else tuple(_key(g) for g in grid)
    t0 = time.perf_counter()
    files = _BranchFiles(family, n, tol, float(max_wall), branches, second="c0", v=v)
    fn = _rod_curves if family == "rod" else _ring_curves
    pieces, info = fn(mu0, lo, hi, grid, files, float(max_wall))
    _cross_check(family, pieces, info, grid, files)
    _fall_back(family, pieces, info, grid, (lo, hi), files)
    wall = time.perf_counter() - t0
    ds = _dataset(family, pieces, info, grid, n, tol, (lo, hi), wall, files)
    return _as_c0_curves(ds, v, (lo, hi), mu0)


def _as_c0_curves(ds: xr.Dataset, v: float, c0_range, c0_start) -> xr.Dataset:
    """A curves Dataset of :func:`_dataset` traced in c0: its v-named variables renamed
    (:data:`_C0_NAMES`, with their units and long names) and its attributes said in c0."""
    ds = ds.rename({k: name for k, name in _C0_NAMES.items() if k in ds})

    # the reasons and notes the tracing writes name its second parameter as v
    def in_c0(text: str) -> str:
        for pattern, new in (
            (r"\bv( ?)=", r"c0\1="),
            (r"\bin v\b", "in c0"),
            (r"per-v\b", "per-c0"),
        ):
            text = re.sub(pattern, new, text)
        return text

    for name in (
        "lower_end_reason",
        "upper_end_reason",
        "curve_fallback",
        "curve_method",
        "curve_pieces",
    ):
        text = [in_c0(str(x)) for x in ds[name].values]
        ds[name] = ds[name].copy(data=np.array(text, dtype=object))
    for name in _C0_NAMES.values():
        if name in ds:
            ds[name].attrs.update(var(name, ds[name].values, ds[name].dims).attrs)
    a = ds.attrs
    for key in ("v_min", "v_max", "v_start", "c0"):
        a.pop(key, None)
    a.update(
        parameter="c0",
        v=float(v),
        c0_min=float(c0_range[0]),
        c0_max=float(c0_range[1]),
        c0_start=float(c0_start),
        method="two-parameter continuation in c0 at one v (vesicle.pipeline.traced_boundaries)",
    )
    return ds


#: a traced value and the per-v one that differ by more than this (R0) are two special
#: points (the per-v definition has moved to another zero); closer, the same one (the
#: noise of the rod's metastable end at N = 120 is 1e-5)
AGREE_TOL = 1e-4


def _cross_check(family, pieces, info, grid, files: _BranchFiles) -> None:
    """At every grid volume of a curve whose branch file is at hand (given, or computed
    for the start), the traced value against the boundary's per-v value there
    (:mod:`vesicle.filaments.special_points`): each point gets ``per_v`` (NaN where there is no
    file), and where they differ by more than :data:`AGREE_TOL` (or the file has no such
    boundary) the per-v definition has left the zero the curve follows (a stability range
    that opens elsewhere, an end that jumps): the curve is cut at the last agreeing grid
    volume on that side of the start, and the fallback (:func:`_fall_back`) reads the
    grid volumes past it."""
    v0 = float(info["start"]["v"])
    for name, _ in BOUNDARIES[family]:
        ps = pieces.get(name)
        if not ps:
            continue
        cut_lo, cut_hi = -math.inf, math.inf  # the first disagreeing grid v each side
        why_lo = why_hi = ""
        checked = []
        for p in ps:
            per_v = np.full(p.v.size, np.nan)
            for k, (v, x, on) in enumerate(zip(p.v, p.location, p.on_grid)):
                if not on or _key(v) not in files.files:
                    continue
                got = files.points(v)
                if "error" in got:
                    continue
                ref = got.get(name)
                if ref is not None:
                    per_v[k] = float(ref)
                if ref is None or abs(float(ref) - x) > AGREE_TOL:
                    what = "none" if ref is None else f"{float(ref):.10g}"
                    why = (
                        f"per-v boundary at v={v:.6g} is {what}, the traced zero {x:.10g}: "
                        "the per-v definition has moved to another special point"
                    )
                    if v > v0 and v < cut_hi:
                        cut_hi, why_hi = v, why
                    elif v < v0 and v > cut_lo:
                        cut_lo, why_lo = v, why
            checked.append(per_v)
        for p, per_v in zip(ps, checked):
            p.meta.setdefault("per_v", per_v)
        if math.isinf(cut_lo) and math.isinf(cut_hi):
            continue
        # keep the points up to the last agreeing grid volume on each side
        grid_ok = sorted({_key(v) for p in ps for v, on in zip(p.v, p.on_grid) if on})
        hi = max([g for g in grid_ok if g < cut_hi] + [v0])
        lo = min([g for g in grid_ok if g > cut_lo] + [v0])
        kept = [(p, (p.v >= lo - 1e-12) & (p.v <= hi + 1e-12)) for p in ps]
        kept = [(p, keep) for p, keep in kept if keep.any()]
        out = []
        for k, (p, keep) in enumerate(kept):
            ends = {}
            if k == 0 and not math.isinf(cut_lo):
                ends["lower_end"] = f"cut at v={lo:.6g}: the {why_lo}"
            if k == len(kept) - 1 and not math.isinf(cut_hi):
                ends["upper_end"] = f"cut at v={hi:.6g}: the {why_hi}"
            out.append(p if keep.all() and not ends else _subset(p, keep, **ends))
        pieces[name] = out


def failed_curves(
    family: str,
    v_range: tuple[float, float],
    n: int,
    tol: float,
    message: str,
    *,
    v_start: float = V_START,
    grid: Sequence[float] = (),
) -> xr.Dataset:
    """The Dataset of a tracing that produced nothing: every boundary without points, its
    end reasons and the ``message`` attribute saying why (``failed`` = 1)."""
    family = check_choice("family", family, FAMILIES)
    info = {"start": {"v": float(v_start), "wall_time": 0.0}}
    info.update({name: {"note": message} for name, _ in BOUNDARIES[family]})
    files = _BranchFiles(family, n, tol, 1.0, None)
    ds = _dataset(family, {}, info, tuple(grid), n, tol, v_range, 0.0, files)
    ds.attrs.update(failed=1, message=str(message))
    return ds


def failed_c0_curves(
    family: str,
    v: float,
    c0_range: tuple[float, float],
    n: int,
    tol: float,
    message: str,
    *,
    c0_start: float = 0.0,
    grid: Sequence[float] = (),
) -> xr.Dataset:
    """The Dataset of a tracing in c0 (:func:`traced_in_c0`) that produced nothing, as
    :func:`failed_curves`."""
    ds = failed_curves(family, (V_START, V_START), n, tol, message, v_start=c0_start, grid=grid)
    return _as_c0_curves(ds, v, c0_range, c0_start)


def _designed_end(reason: str) -> bool:
    """An end that is the boundary's own (the range, the contact's fold in v), not a
    failure of the tracing."""
    return reason.startswith("end of the range") or "fold in v" in reason or "joins" in reason


def _fall_back(family, pieces, info, grid, v_range, files: _BranchFiles) -> None:
    """Where a curve ends inside the range for a reason that is not its own (a failed
    corrector, a shape check, the pieces of ``ell_protrusion`` used up), the grid volumes
    past its end are read per v from their branch files (the special points of
    :mod:`vesicle.filaments.special_points`) and added as a piece of their own;
    ``curve_fallback`` in the Dataset lists them."""
    for name, _ in BOUNDARIES[family]:
        ps = pieces.get(name)
        if not ps or "lower_cut" in info.get(name, {}):
            continue
        lo = min(float(p.v.min()) for p in ps if p.v.size)
        hi = max(float(p.v.max()) for p in ps if p.v.size)
        todo = []
        if not _designed_end(ps[0].lower_end):
            todo += [g for g in grid if v_range[0] <= g < lo - 1e-9]
        if not _designed_end(ps[-1].upper_end):
            todo += [g for g in grid if hi + 1e-9 < g <= v_range[1]]
        if not todo:
            continue
        got = []
        for g in todo:
            x = files.points(g).get(name)
            if x is not None:
                got.append((g, float(x)))
        info[name]["fallback"] = (
            "per-v location at v = "
            + ", ".join(f"{g:g}" for g in todo)
            + f" (the curve ends: {ps[0].lower_end if todo[0] < lo else ps[-1].upper_end})"
        )
        if got:
            v = np.array([a for a, _ in got])
            piece = _Piece(
                v=v,
                location=np.array([b for _, b in got]),
                states=[[] for _ in got],
                on_grid=np.ones(v.size, bool),
                lower_end="per-v location",
                upper_end="per-v location",
                label="per-v location (the tracing ended)",
            )
            pieces[name] = sorted([*ps, piece], key=lambda p: float(p.v.min()))


def to_json(ds: xr.Dataset) -> dict:
    """``{boundary: {"v": [...], "location": [...], ...}, ..., "metadata": {...}}`` of a
    :func:`traced_boundaries` Dataset (``vesicle curves --json``)."""
    out = {}
    for i, name in enumerate(ds["boundary"].values):
        k = int(ds["curve_points"].values[i])
        row = {
            "v": [float(a) for a in ds["v"].values[i, :k]],
            "location": [float(a) for a in ds["location"].values[i, :k]],
            "on_grid": [int(a) for a in ds["on_grid"].values[i, :k]],
            "piece": [int(a) for a in ds["piece"].values[i, :k]],
        }
        c = ds["pitchfork_coefficient"].values[i, :k]
        if np.any(np.isfinite(c)):
            row["pitchfork_coefficient"] = [float(a) if math.isfinite(a) else None for a in c]
        for key, src in (
            ("method", "curve_method"),
            ("pieces", "curve_pieces"),
            ("lower_end_reason", "lower_end_reason"),
            ("upper_end_reason", "upper_end_reason"),
            ("fallback", "curve_fallback"),
        ):
            row[key] = str(ds[src].values[i])
        for key in ("start_v", "start_location", "start_traced", "lower_end_v", "upper_end_v"):
            val = float(ds[key].values[i])
            row[key] = val if math.isfinite(val) else None
        out[str(name)] = row
    out["metadata"] = dict(ds.attrs.items())
    return out
