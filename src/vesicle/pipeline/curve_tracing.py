r"""One traced curve: a boundary's extended system continued in its second parameter.

:class:`_Curve` traces one extended system of :mod:`vesicle.numerics.two_parameter` (a
minimally augmented system for a fold or a branch point, a condition, an energy crossing of
Eq. 1) in both directions of the second parameter μ (v, or c0) from a start, with the step
control of :mod:`vesicle.numerics.continuation` (:func:`_settings`): every grid value of μ in
the range is a target, solved at exactly it; a curve that turns back in μ (a fold in μ)
stops there, since a boundary has one value per μ.  The points of the two runs from one
start make a :class:`_Piece` (ordered in μ along the curve, with the reasons of its ends).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from vesicle.numerics.continuation import Branch, Settings, continue_branch
from vesicle.numerics.two_parameter import MinimallyAugmented, trace
from vesicle.pipeline.second_parameter import _VolumeFamily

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
