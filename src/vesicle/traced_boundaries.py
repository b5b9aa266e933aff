r"""The phase boundaries of Figs. 2b and 3c as curves in v, by two-parameter continuation.

Each boundary is started from one point located at a start volume v₀ by the per-v
functions (:func:`vesicle.boundaries.ring_boundaries`, :func:`vesicle.boundaries.rod_boundaries`:
whole branches continued in r or ℓ, the special points located on them) and then traced
in v by :mod:`vesicle.two_parameter` on the filament systems of
:class:`vesicle.mirror.FilamentSystem` (the ring's ``_RingSystem``, the rod's
``_RodSystem``) with the reduced volume as the second parameter: the volume row
V/(v V_sphere) − 1 is the only one that depends on v, so ∂F/∂v = −V/(v² V_sphere) in that
row is exact (:meth:`~vesicle.mirror.FilamentSystem.volume_derivative`), and so is the
parameter derivative of the Jacobian (the volume row of J u, times −1/v).

What each boundary is, as a regular curve
    fold (``prolate_fold``, ``oblate_fold``)
        the mirror-symmetric Jacobian F_x singular: the minimally augmented system
        [F; g] with A = F_x (:class:`~vesicle.two_parameter.MinimallyAugmented`).
    symmetry-breaking branch point (``ell_branch_point``; ``ell_metastable_end`` where the
    branch point is supercritical)
        the mirror-antisymmetric block of the whole Jacobian singular at a symmetric state
        (a zero antisymmetric growth rate of −J y = μ B y: the block is singular exactly
        there): [F; g] with A = Q_e,antiᵀ J(Q_y x) Q_y,anti, g's gradient from the
        directional difference of J along the antisymmetric null vector (off the sector).
    zero of a force (``prolate_force_zero``, ``oblate_force_zero``, ``ell_free``)
        the filament's multiplier f = 0: a curve of free shapes with ρ_{N/2} = r (ring) or
        z_N − z_0 = ℓ (rod) (:class:`~vesicle.two_parameter.Conditioned`).
    energy crossing (``r_c``)
        a prolate and an oblate state at the same r with equal energies
        (:class:`~vesicle.two_parameter.Crossing`; the energy gradients by central
        differences of a batch of contours).  ``ell_energy_crossing`` is the branch point
        where the branch point is supercritical (the one-tube energy is below the
        symmetric one on the whole one-tube branch: the energies meet at the branch point,
        ``vesicle.boundaries.rod_boundaries``), so it is the branch-point curve there.

What is not a regular special point, and how it is traced
    ``oblate_end``
        the oblate's first pass ends at its fold or where the poles touch, whichever comes
        first.  The fold curve is followed toward small v until its state reaches pole
        contact; from there the end is the curve of z_N = z_0 on the oblate (a
        condition), down to the lower end of the range.  Two pieces, joined at the point
        where the fold touches; ``piece`` says which.
    ``ell_protrusion``
        the zero of min C2 over the nodes 3..(the widest parallel of the lobe)
        (:func:`vesicle.rod.protrusion_measure`): a minimum over nodes, smooth only while
        the same node holds it.  Traced per piece as the zero of C2 at that node, each
        piece ending where another node's C2 in the range turns negative (a test
        function); the next piece starts there with that node.  The curve has a kink at
        each switch.
    ``ell_metastable_end``
        a fold of the one-tube branch where the branch point is subcritical, a rising
        zero of the antisymmetric growth rate (a branch point of the symmetric branch)
        where it is supercritical.  Traced as the latter from the start v₀, where the
        per-v function says which; a v at which the criticality changes is not crossed by
        the tracing (the per-v functions there are the fallback: ``fallback`` says where).
    Curves that end inside the range (a branch that stops existing, pole contact, a
    shape check failing) end there; the reason is in ``lower_end_reason`` and
    ``upper_end_reason``.

The Dataset has dims (boundary, point): ``v``, ``location`` (r or ℓ), ``energy``,
``force``, ``pole_distance``, ``on_grid`` (1 where the point was solved at exactly a
grid volume, the targets of the continuation), ``piece``; per boundary ``method``,
``start_v``, ``start_location`` (the per-v located value the curve was started from),
``start_traced`` (the curve's value there), the ends and their reasons, and ``fallback``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import xarray as xr

from . import boundaries
from .continuation import CALLBACK_ERRORS, Branch, Settings, continue_branch
from .errors import ParameterError, check_choice, check_range
from .geometry import Geometry
from .io import provenance, var
from .two_parameter import (
    Condition,
    Conditioned,
    Crossing,
    Family,
    JacobianBlock,
    MinimallyAugmented,
    pitchfork_coefficient,
    trace,
)
from .units import FORCE_UNIT

__all__ = [
    "BOUNDARIES",
    "FAMILIES",
    "PAPER_GRID",
    "to_json",
    "traced_boundaries",
]

#: the two diagrams
FAMILIES = ("rod", "ring")

#: the v of config/paper.yaml's sweeps: 0.5, 0.525, ..., 0.95
PAPER_GRID = tuple(round(0.5 + 0.025 * k, 10) for k in range(19))

#: the boundaries of each diagram and what they are
BOUNDARIES = {
    "ring": (
        ("r_c", "prolate and oblate energies equal (first-order transition r_c)"),
        ("prolate_fold", "fold of the prolate branch (largest r of a prolate)"),
        ("prolate_force_zero", "zero of the ring force on the prolate past its free shape"),
        ("oblate_end", "smallest r of the oblate branch (its fold or pole contact)"),
        ("oblate_fold", "fold of the oblate branch toward small r"),
        ("oblate_force_zero", "zero of the ring force on the oblate below its free shape"),
    ),
    "rod": (
        ("ell_free", "free prolate length: the rod starts to push (f = 0)"),
        ("ell_protrusion", "critical length l_c: the poles protrude (symmetric shape)"),
        ("ell_branch_point", "symmetry-breaking branch point of the symmetric shape"),
        ("ell_energy_crossing", "asymmetric and symmetric energies equal"),
        ("ell_metastable_end", "end of the metastable symmetric shape"),
    ),
}

#: the reduced volume the curves are started from
V_START = 0.7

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
    """A :class:`vesicle.mirror.FilamentSystem` as a :class:`~vesicle.two_parameter.Family`
    in (λ, v), with a small cache of whole-space Jacobians shared with its blocks."""

    def __init__(self, fs):
        self.fs = fs
        self._jac: dict = {}
        n_nodes = fs.lay.n_rho + fs.lay.n_z
        self.n_nodes = n_nodes
        self.family = Family(self.residual, self.jacobian, fs.norm)

    def whole_jacobian(self, y: np.ndarray, lam: float, v: float) -> sp.csc_matrix:
        self.fs.set_volume(v)
        key = (float(v), y.tobytes())
        if key not in self._jac:
            if len(self._jac) >= 3:
                self._jac.pop(next(iter(self._jac)))
            self._jac[key] = self.fs.jacobian_at(y)
        return self._jac[key]

    def residual(self, x: np.ndarray, lam: float, v: float) -> np.ndarray:
        self.fs.set_volume(v)
        return self.fs.residual(x, lam)

    def jacobian(self, x: np.ndarray, lam: float, v: float):
        fs = self.fs
        jac = self.whole_jacobian(fs.lift(x), lam, v)
        f_x = sp.csc_matrix(fs.qe_t @ jac @ fs.qy)
        return f_x, fs.f_lam, fs.volume_derivative(x, lam)

    def parameter_derivative(self, y, lam, v, u):
        """(J_λ u, J_v u) exactly: J does not depend on λ, and only its volume row on v
        (∇V/(v V_sphere): its derivative is that row over −v)."""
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
        "chord_targets": True,
    }
    base.update(kw)
    return Settings(**base)


def _points(branch: Branch, v_range=None, grid=()) -> list[tuple[float, np.ndarray, bool]]:
    """(v, z, on_grid) of the regular points and the targets of a traced run, in the order
    of the arclength (the points past the ends of ``v_range`` dropped; ``on_grid``: a
    target at a volume of ``grid``)."""
    pts = [(float(s), float(v), z, False) for s, v, z in zip(branch.s, branch.lam, branch.x)]
    for q in branch.special:
        if q.kind in ("target", "bound") and q.status == "located":
            hit = q.kind == "target" and any(abs(q.lam - g) < 1e-10 for g in grid)
            pts.append((float(q.point.s), float(q.lam), q.x, hit))
    if v_range is not None:  # the targets are solved at their v to round-off
        pts = [p for p in pts if v_range[0] - 1e-10 <= p[1] <= v_range[1] + 1e-10]
    pts.sort(key=lambda p: p[0])
    out = []
    for _, v, z, grid in pts:
        if out and abs(out[-1][0] - v) < 1e-13 and np.array_equal(out[-1][1], z):
            out[-1] = (v, z, out[-1][2] or grid)
            continue
        out.append((v, z, grid))
    return out


def _end_reason(branch: Branch) -> str:
    if branch.status == "bound":
        return f"end of the range, v={branch.lam[-1]:.6g}"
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
        st = _settings(
            self.weights(), v_min, v_max, grid, direction=direction, stop_at=tuple(stop_at), **kw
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
        same = low and up and low[-1][0] == up[0][0] and np.array_equal(low[-1][1], up[0][1])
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
# the ring (Fig. 3c)
# ----------------------------------------------------------------------------------------
def _ring_state(fam: _VolumeFamily, ds: xr.Dataset, i: int) -> np.ndarray:
    lam = {
        "sigma": float(ds["sigma"].values[i]),
        "pressure": float(ds["pressure"].values[i]),
        "ring_force": FORCE_UNIT * float(ds["force"].values[i]),
        "drift": 0.0,
    }
    return fam.fs.pack(ds["rho"].values[i], ds["z"].values[i], lam)


def _nearest(ds: xr.Dataset, r: float, side: str) -> int:
    """The point of the first pass (segment 0) on ``side`` of the force-free shape nearest
    to r."""
    a = ds["arclength"].values
    sel = (ds["segment"].values == 0) & ((a > 0) if side == "upper" else (a < 0))
    idx = np.flatnonzero(sel)
    return int(idx[np.argmin(np.abs(ds["r"].values[idx] - r))])


#: the reduced volume the oblate's pole-contact end is started from (below the v where
#: the first pass of the oblate begins to be cut by pole contact)
V_CONTACT_START = 0.6

#: how far past the force-free shape the start runs go on the side not needed
_SHORT_SIDE = 0.02


def _ring_start(v, init, n, tol, max_wall, side):
    """The whole branch of ``init`` at v (:func:`vesicle.ring.ring_branch_full`, first
    passes only), its other side cut short: only ``side`` of the force-free shape holds
    boundaries."""
    from . import ring

    r0 = ring.free_shape(v, init, n, tol=tol).geometry.equator_radius
    kw = {"r_lo": r0 - _SHORT_SIDE} if side == "upper" else {"r_hi": r0 + _SHORT_SIDE}
    return ring.ring_branch_full(v, init, n, tol=tol, folds=0, max_wall=max_wall, **kw)


def _ring_curves(v0, v_min, v_max, grid, n, tol, max_wall) -> tuple[dict, dict]:
    from . import ring

    t0 = time.perf_counter()
    branches = {
        "prolate": _ring_start(v0, "prolate", n, tol, max_wall, "upper"),
        "oblate": _ring_start(v0, "oblate", n, tol, max_wall, "lower"),
    }
    start = boundaries.ring_boundaries(v0, n, tol=tol, branches=branches)
    t_start = time.perf_counter() - t0
    pro, obl = branches["prolate"], branches["oblate"]

    def family():
        fs = ring._RingSystem(v0, n, tol, ring.RING_GAUGE)
        fs.deadline = time.perf_counter() + max_wall
        return _VolumeFamily(fs)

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
    v_cut, contact = None, None
    vc = V_CONTACT_START
    if vc < v0:  # (below v_min too: v_cut may lie inside the range all the same)
        t1 = time.perf_counter()
        ds_c = _ring_start(vc, "oblate", n, tol, max_wall, "lower")
        at = boundaries.branch_report(vc, "oblate", n, tol=tol, ds=ds_c)
        info["start_contact"] = {"v": vc, "wall_time": time.perf_counter() - t1}
        if at["lower_fold"] is None and str(at["lower_end_reason"]).startswith("pole contact"):
            fam = family()
            x_c = _ring_state(fam, ds_c, 0)
            r_end = float(ds_c["r"].values[0])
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
                info["oblate_end"] = {"contact_start_location": float(at["lower_end"])}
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
    for name, ds, side, lo in (
        ("prolate_fold", pro, "upper", v_min),
        ("oblate_fold", obl, "lower", low_oblate),
    ):
        r0 = start[name]
        if r0 is None:
            info[name] = {"method": "fold", "note": f"no {name} at the start v={v0:g}"}
            continue
        fam = family()
        ext = MinimallyAugmented(fam.family, fam.block("symmetric"), g_tol=G_TOL)
        x0 = _ring_state(fam, ds, _nearest(ds, r0, side))
        curve = _Curve(ext, [fam], [x0.size])
        piece, _, _ = curve.both(np.append(x0, r0), v0, lo, v_max, grid, "fold")
        extra = cut_note if name == "oblate_fold" else {}
        record(name, piece, "fold: minimally augmented F_x (symmetric sector)", r0, **extra)
    # force zeros: curves of free shapes
    for name, ds, side, lo in (
        ("prolate_force_zero", pro, "upper", v_min),
        ("oblate_force_zero", obl, "lower", low_oblate),
    ):
        r0 = start[name]
        if r0 is None:
            info[name] = {"method": "force zero", "note": f"no {name} at the start v={v0:g}"}
            continue
        fam = family()
        ext = Conditioned(fam.family, fam.force_condition())
        x0 = _ring_state(fam, ds, _nearest(ds, r0, side))
        piece, _, _ = _Curve(ext, [fam], [x0.size]).both(
            np.append(x0, r0), v0, lo, v_max, grid, "force zero"
        )
        extra = cut_note if name == "oblate_force_zero" else {}
        record(name, piece, "zero of the ring force (free shapes, f = 0)", r0, **extra)
    # the energy crossing
    r0 = start["r_c"]
    if r0 is not None:
        fa, fb = family(), family()
        xa = fa.fs.x_of(ring.solve_on_branch(pro, r0, 0))
        xb = fb.fs.x_of(ring.solve_on_branch(obl, r0, 0))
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
def _special(branch: Branch, kind: str, names: Sequence[str], lam: float):
    """The special point of ``kind`` (a test of ``names``) at exactly λ = ``lam``."""
    for q in branch.special:
        if q.kind == kind and (kind != "zero" or q.name in names) and q.lam == lam:
            return q
    return None


def _lobe_min_node(geo: Geometry, exclude: int | None = None) -> tuple[int, float]:
    """The node 3..i (i the widest parallel of the lobe at pole 0) of the smallest C2, and
    that C2 (:func:`vesicle.rod.protrusion_measure` on one side; ``exclude`` left out)."""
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
            if b.status != "stopped":
                break
            stop = b.special[-1]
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


def _drop_first(p: _Piece) -> _Piece:
    return _Piece(
        v=p.v[1:],
        location=p.location[1:],
        states=p.states[1:],
        on_grid=p.on_grid[1:],
        lower_end=p.lower_end,
        upper_end=p.upper_end,
        label=p.label,
        meta=p.meta,
    )


def _rod_curves(v0, v_min, v_max, grid, n, tol, max_wall) -> tuple[dict, dict]:
    from . import rod
    from .dynamics import Problem

    t0 = time.perf_counter()
    runs: dict = {}
    start = boundaries.rod_boundaries(v0, n, tol=tol, max_wall=max_wall, runs=runs)
    t_start = time.perf_counter() - t0
    sym_sys, sym = runs["symmetric"]
    gauge = sym_sys.gauge

    def family(sector: str = "symmetric") -> _VolumeFamily:
        fs = rod._RodSystem(Problem(mode="area_volume", v=v0, gauge=gauge), n, tol, gauge, sector)
        fs.deadline = time.perf_counter() + max_wall
        return _VolumeFamily(fs)

    pieces: dict[str, list[_Piece]] = {}
    info: dict[str, dict] = {"start": {"v": v0, "wall_time": t_start, "per_v": start}}
    kind = start["branch_point_type"]

    def traced(name, q, ext_for, method, sector="symmetric"):
        fam = family(sector)
        ext = ext_for(fam)
        x0 = q.x
        curve = _Curve(ext, [fam], [x0.size])
        piece, _, _ = curve.both(np.append(x0, q.lam), v0, v_min, v_max, grid, name)
        pieces[name] = [piece]
        info[name] = {"method": method, "start_location": float(q.lam)}
        piece.meta["system"] = (fam, ext)
        return piece

    def fold_of(sector, central=False):
        # an antisymmetric block is crossed transversally by the symmetric branch (F_x
        # regular): its tolerance is a bound on the error in ℓ; a fold's a distance
        scale = "branch" if sector == "antisymmetric" else "gradient"
        return lambda fam: MinimallyAugmented(
            fam.family, fam.block(sector, central), g_tol=G_TOL, scale=scale
        )

    q = _special(sym, "zero", ("force",), start["ell_free"])
    if q is not None:
        traced(
            "ell_free",
            q,
            lambda fam: Conditioned(fam.family, fam.force_condition()),
            "zero of the rod force (free shapes, f = 0)",
        )
    q = _special(sym, "zero", ("growth_antisymmetric",), start["ell_branch_point"])
    bp = None
    if q is not None:
        bp = traced(
            "ell_branch_point",
            q,
            fold_of("antisymmetric"),
            "branch point: minimally augmented antisymmetric block of the Jacobian",
        )
    q = _special(sym, "zero", ("protrusion",), start["ell_protrusion"])
    if q is not None:
        ps, meta = _protrusion(family, q.x, float(q.lam), v0, v_min, v_max, grid)
        pieces["ell_protrusion"] = ps
        info["ell_protrusion"] = {
            "method": "zero of C2 at the node of the smallest C2 of the lobe, per piece "
            "(a new piece where another node's C2 turns negative)",
            "start_location": float(q.lam),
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
        end = start["ell_metastable_end"]
        q = (
            None
            if end is None
            else _special(sym, "zero", ("growth_antisymmetric", "growth_symmetric"), end)
        )
        if q is not None:
            sector = "antisymmetric" if q.name == "growth_antisymmetric" else "symmetric"
            end_piece = traced(
                "ell_metastable_end",
                q,
                fold_of(sector),
                f"rising zero of the {sector} growth rate (supercritical at the start): "
                f"minimally augmented {sector} block",
            )
            if bp is not None:
                pieces["ell_metastable_end"] = [
                    _within_type(end_piece, bp, kind, info, "ell_metastable_end")
                ]
    elif kind == "subcritical" and "one_tube" in runs:
        full_sys, one = runs["one_tube"]
        q = _special(one, "fold", (), start["ell_metastable_end"])
        if q is not None:
            traced(
                "ell_metastable_end",
                q,
                fold_of("symmetric"),
                "fold of the one-tube branch (subcritical at the start): minimally "
                "augmented F_x of the whole space",
                sector="full",
            )
        ell = start["ell_energy_crossing"]
        if ell is not None:
            fa, fb = family(), family("full")
            i = int(np.argmin(np.abs(sym.lam - ell)))
            j = int(np.argmin(np.abs(one.lam - ell)))
            xa = sym_sys.solve_at(sym.x[i], ell)
            xb = full_sys.solve_at(one.x[j], ell)
            if xa is not None and xb is not None:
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


def _criticality(fam: _VolumeFamily, ext: MinimallyAugmented, piece: _Piece) -> np.ndarray:
    """c of ℓ − ℓ_bp = c a² (:func:`vesicle.two_parameter.pitchfork_coefficient`, a the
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
            lu = spla.splu(sp.csc_matrix(f_x))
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
    # at v = 0.7 to -4e-4 at v = 0.95, where vesicle.boundaries finds the one-tube branch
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


def _dataset(family, pieces, info, grid, n, tol, v_range, wall) -> xr.Dataset:
    names = [b for b, _ in BOUNDARIES[family]]
    long_names = dict(BOUNDARIES[family])
    rows = []
    for name in names:
        ps = pieces.get(name, [])
        cols = {
            k: []
            for k in (
                "v",
                "location",
                "energy",
                "force",
                "pole_distance",
                "on_grid",
                "piece",
                "pitchfork",
                "pitchfork_error",
            )
        }
        for k, p in enumerate(ps):
            nan = np.full(p.v.size, np.nan)
            cs = p.meta.get("pitchfork", nan) if name == "ell_branch_point" else nan
            es = p.meta.get("pitchfork_error", nan) if name == "ell_branch_point" else nan
            for v, loc, st, g, c, ce in zip(p.v, p.location, p.states, p.on_grid, cs, es):
                e, f, pd = _scalars(st)
                for key, val in zip(cols, (v, loc, e, f, pd, g, k, c, ce)):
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
    what = "rod length ell" if family == "rod" else "ring radius r"
    dims = ("boundary", "point")
    bd = ("boundary",)
    ds = xr.Dataset(
        {
            "v": var(pad("v"), dims, "reduced_volume", "reduced volume v = V/(4 pi R0^3/3)"),
            "location": var(pad("location"), dims, "length", f"{what} of the boundary at v"),
            "energy": var(pad("energy"), dims, "energy", "bending energy (Eq. 1) of the state"),
            "force": var(pad("force"), dims, "force", "filament force f = F R0/(4 pi kappa)"),
            "pole_distance": var(pad("pole_distance"), dims, "length", "z_N - z_0"),
            "on_grid": var(
                pad("on_grid", 0, np.int8),
                dims,
                "1",
                "1: solved at exactly a grid volume (a target of the continuation)",
            ),
            "pitchfork_coefficient": var(
                pad("pitchfork"),
                dims,
                "1",
                "c of ell - ell_bp = c a^2 on the one-tube branch (a: amplitude of the "
                "antisymmetric null vector, largest entry 1): > 0 supercritical; at the grid "
                "points of the branch-point curve, NaN elsewhere",
            ),
            "pitchfork_error": var(
                pad("pitchfork_error"),
                dims,
                "1",
                "error of pitchfork_coefficient (its differences with twice the step)",
            ),
            "piece": var(
                pad("piece", -1, np.int8),
                dims,
                "1",
                "index of the piece of the boundary (-1: no point)",
            ),
            "points": var(
                np.array([len(r["v"]) for r in rows], np.int32), bd, "1", "points of the curve"
            ),
            "wall_time": var(
                np.array(
                    [sum(p.meta.get("wall_time", 0.0) for p in _own(pieces, nm)) for nm in names]
                ),
                bd,
                "seconds",
                "wall time of tracing the curve (its own pieces; the start not included)",
            ),
            "long_name_of_boundary": var(
                np.array([long_names[nm] for nm in names], dtype=object),
                bd,
                "1",
                "what each boundary is",
            ),
            "method": var(per("method"), bd, "1", "how the boundary is traced"),
            "pieces": var(labels, bd, "1", "the pieces of the curve and what each is"),
            "start_v": var(np.full(len(names), v0), bd, "reduced_volume", "v of the start"),
            "start_location": var(
                start_loc, bd, "length", "per-v located value at the start volume"
            ),
            "start_traced": var(
                traced_at_start, bd, "length", "the traced curve's value at the start volume"
            ),
            "lower_end_v": var(end_v("lower"), bd, "reduced_volume", "smallest v traced"),
            "upper_end_v": var(end_v("upper"), bd, "reduced_volume", "largest v traced"),
            "lower_end_reason": var(ends("lower"), bd, "1", "why the curve ends toward small v"),
            "upper_end_reason": var(ends("upper"), bd, "1", "why the curve ends toward large v"),
            "fallback": var(
                per("fallback", "none"),
                bd,
                "1",
                "where per-v location stands in for the tracing (none: traced throughout)",
            ),
        },
        coords={
            "boundary": var(
                np.array(names, dtype=object),
                bd,
                "1",
                f"boundary of the {family} diagram (Fig. {'2b' if family == 'rod' else '3c'})",
            ),
            "point": var(np.arange(npt), ("point",), "1", "index along the curve"),
        },
    )
    extra = {k: v for k, v in info.items() if not isinstance(v, dict)}
    ds.attrs.update(
        provenance(
            family=family,
            method="two-parameter continuation in v (vesicle.traced_boundaries)",
            N=int(n),
            tol=float(tol),
            v_min=float(v_range[0]),
            v_max=float(v_range[1]),
            v_start=v0,
            grid=[float(g) for g in grid],
            start_wall_time=float(
                info["start"]["wall_time"] + info.get("start_contact", {}).get("wall_time", 0.0)
            ),
            wall_time_total=float(wall),
            **extra,
        )
    )
    return ds


def traced_boundaries(
    family: str,
    v_range: tuple[float, float] = (0.5, 0.95),
    n: int = 120,
    tol: float = 1e-8,
    *,
    v_start: float = V_START,
    grid: Sequence[float] | None = None,
    max_wall: float = 1800.0,
) -> xr.Dataset:
    """The boundary curves of the ``family`` diagram (``rod``: Fig. 2b in (v, ℓ);
    ``ring``: Fig. 3c in (v, r)) over ``v_range`` at N = ``n`` intervals (module
    docstring), each started at ``v_start`` from the point located there by the per-v
    function and traced in v, every ``grid`` volume in the range solved exactly (default
    :data:`PAPER_GRID`)."""
    family = check_choice("family", family, FAMILIES)
    v_min, v_max = (float(a) for a in v_range)
    check_range("v_min", v_min, 0.0, 1.0, lo_open=True)
    check_range("v_max", v_max, 0.0, 1.0, lo_open=True)
    if not v_min < v_max:
        raise ParameterError("v_max", v_max, f"must exceed v_min = {v_min:g}")
    v0 = float(v_start)
    if not v_min <= v0 <= v_max:
        v0 = min(max(v0, v_min), v_max)
    grid = PAPER_GRID if grid is None else tuple(float(g) for g in grid)
    t0 = time.perf_counter()
    fn = _rod_curves if family == "rod" else _ring_curves
    pieces, info = fn(v0, v_min, v_max, grid, int(n), float(tol), float(max_wall))
    _fall_back(family, pieces, info, grid, (v_min, v_max), int(n), float(tol), float(max_wall))
    return _dataset(family, pieces, info, grid, n, tol, (v_min, v_max), time.perf_counter() - t0)


def _designed_end(reason: str) -> bool:
    """An end that is the boundary's own (the range, the contact's fold in v), not a
    failure of the tracing."""
    return reason.startswith("end of the range") or "fold in v" in reason or "joins" in reason


def _fall_back(family, pieces, info, grid, v_range, n, tol, max_wall) -> None:
    """Where a curve ends inside the range for a reason that is not its own (a failed
    corrector, a shape check, the pieces of ``ell_protrusion`` used up), the grid volumes
    past its end are located per v (the family's function of :mod:`vesicle.boundaries`)
    and added as a piece of their own; ``fallback`` in the Dataset lists them."""
    fn = boundaries.rod_boundaries if family == "rod" else boundaries.ring_boundaries
    answers: dict[float, dict | None] = {}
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
            if g not in answers:
                try:
                    answers[g] = fn(g, n, tol=tol, max_wall=max_wall)
                except (ArithmeticError, ParameterError, ValueError) as exc:
                    answers[g] = {"error": f"{type(exc).__name__}: {exc}"}
            x = answers[g].get(name)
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
        k = int(ds["points"].values[i])
        row = {
            "v": [float(a) for a in ds["v"].values[i, :k]],
            "location": [float(a) for a in ds["location"].values[i, :k]],
            "on_grid": [int(a) for a in ds["on_grid"].values[i, :k]],
            "piece": [int(a) for a in ds["piece"].values[i, :k]],
        }
        c = ds["pitchfork_coefficient"].values[i, :k]
        if np.any(np.isfinite(c)):
            row["pitchfork_coefficient"] = [float(a) if math.isfinite(a) else None for a in c]
        for key in ("method", "pieces", "lower_end_reason", "upper_end_reason", "fallback"):
            row[key] = str(ds[key].values[i])
        for key in ("start_v", "start_location", "start_traced", "lower_end_v", "upper_end_v"):
            val = float(ds[key].values[i])
            row[key] = val if math.isfinite(val) else None
        out[str(name)] = row
    meta = dict(ds.attrs.items())
    out["metadata"] = meta
    return out
