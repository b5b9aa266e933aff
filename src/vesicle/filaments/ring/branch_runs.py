"""One side of a ring branch (Sec. 4): the branch through a state followed in one
direction of r by pseudo-arclength continuation (:mod:`vesicle.numerics.continuation` on
:class:`vesicle.filaments.ring.system._RingSystem`), through a given number of folds,
restarted at each with its tangent, and merged into one :class:`_Side` (docs/ring.md,
"What is computed").  A full branch passes :data:`FULL_FOLDS` fold on each side of its
force-free shape and is followed down to :data:`R_SMALLEST`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from vesicle.filaments.ring.system import MAX_POINTS, _RingSystem
from vesicle.numerics.continuation import SpecialPoint, continue_branch

__all__ = ["FULL_FOLDS", "R_SMALLEST"]

#: how the branches are followed, for the provenance attributes
_CONTINUATION_NOTE = (
    "pseudo-arclength continuation in r (vesicle.numerics.continuation) of the steady equations of "
    "FastSystem at inv_dt = 0 restricted to mirror-symmetric states; arclength weight "
    "1/sqrt(N) on the node coordinates, 0 on the multipliers, 1 on r; folds located where "
    "dr/ds = 0, test-function zeros by the Illinois method, grid radii solved exactly"
)


#: folds a full branch passes on each side of its force-free shape before it stops at the
#: next one
FULL_FOLDS = 1

#: smallest ring radius a full branch is followed to (the ring closes as r → 0)
R_SMALLEST = 0.02


@dataclass
class _Side:
    """One direction of a branch from its force-free shape, through ``folds`` folds.

    Points are in the order met, the force-free shape first; ``folds`` per point counts
    the folds passed to reach it; ``tangent`` holds the unit tangents and ``tests`` the
    test-function values of the points.  ``special`` holds (SpecialPoint, index of the
    point before it, folds passed).  ``end_r``/``end_reason``: where and why it ended.
    """

    direction: int
    r: np.ndarray
    s: np.ndarray
    tangent_r: np.ndarray
    newton: np.ndarray
    x: np.ndarray
    folds: np.ndarray
    reduced: dict[str, np.ndarray]
    special: list[tuple[SpecialPoint, int, int]]
    status: str
    end_r: float
    end_reason: str
    tangent: np.ndarray | None = None
    tests: dict[str, np.ndarray] | None = None
    special_s: list[float] | None = None


def _follow(
    sysr: _RingSystem,
    x0: np.ndarray,
    r0: float,
    direction: int,
    *,
    folds: int = 0,
    targets: Sequence[float] = (),
    lam_min: float = -math.inf,
    lam_max: float = math.inf,
    tests: dict | None = None,
    max_points: int | None = None,
) -> _Side:
    """Follow the branch through (x0, r0) in the ``direction`` of r, through ``folds``
    folds; the run stops at the next fold, at a bound, or where it cannot go on.

    Each fold is located (and the run stopped there) by the engine; the run is then
    restarted from the fold with its tangent, one step without fold detection (the fold
    itself is not found twice) and on from there.
    """
    base = sysr.settings(
        direction=direction,
        targets=tuple(float(t) for t in targets),
        lam_min=lam_min,
        lam_max=lam_max,
        stop_at=("fold",),
        max_steps=MAX_POINTS if max_points is None else int(max_points),
    )
    kw = {"tests": tests, "check": sysr.check, "reduce": sysr.reduce}
    runs = []
    passed = 0
    b = continue_branch(sysr.system, x0, r0, base, **kw)
    runs.append((b, passed))
    left = base.max_steps - max(b.lam.size - 1, 0)
    while b.status == "stopped" and b.special and b.special[-1].kind == "fold" and passed < folds:
        if left <= 1:
            break
        fold = b.last
        passed += 1
        bridge = continue_branch(
            sysr.system,
            fold.x,
            fold.lam,
            replace(base, detect_folds=False, max_steps=1, stop_at=()),
            tangent=fold.tangent,
            **kw,
        )
        _zeros_at_fold(b, bridge)
        runs.append((bridge, passed))
        if bridge.status != "max_steps" or bridge.last is None:
            b = bridge
            break
        b = continue_branch(
            sysr.system,
            bridge.last.x,
            bridge.last.lam,
            replace(base, max_steps=left - 1),
            tangent=bridge.last.tangent,
            **kw,
        )
        runs.append((b, passed))
        left -= max(b.lam.size - 1, 0) + 1
    return _merge_runs(sysr, runs, direction, b)


def _zeros_at_fold(run, bridge) -> None:
    """A test function that changes sign across a fold without a zero recorded there: its
    zero was located past the fold point, in the step the run stopped in, and dropped.
    It is added at the fold (``located`` if the value there is small against the two
    sides: the symmetric growth rate, which vanishes at the fold itself)."""
    if run.lam.size < 2 or bridge.lam.size < 2:
        return
    fold = run.special[-1]
    for name, values in run.tests.items():
        before, after = values[-2], bridge.tests[name][1]
        last_step = run.lam.size - 2  # the regular point before the fold
        zeros = [q for q in run.special if q.index >= last_step] + bridge.special
        zeros = [q for q in zeros if q.kind == "zero" and q.name == name]
        if not (before * after < 0.0) or len(zeros) % 2:
            continue
        small = abs(fold.tests[name]) <= 1e-3 * max(abs(before), abs(after))
        bridge.special.insert(
            0,
            SpecialPoint("zero", "located" if small else "not_located", fold.point, 0, name),
        )


def _merge_runs(sysr: _RingSystem, runs, direction: int, last) -> _Side:
    """One :class:`_Side` from consecutive runs, each starting where the previous ended
    (its first point, a repeat, is dropped)."""
    cols = {k: [] for k in ("r", "s", "tangent_r", "newton", "folds")}
    xs, ts, reduced, tests, special, special_s = [], [], {}, {}, [], []
    offset = 0.0
    count = 0
    for b, passed in runs:
        if b.lam.size == 0:
            continue
        first = 0 if count == 0 else 1
        idx0 = count - first  # merged index of this run's point 0
        cols["r"].append(b.lam[first:])
        cols["s"].append(offset + b.s[first:])
        cols["tangent_r"].append(b.tangent_lam[first:])
        cols["newton"].append(b.newton[first:])
        cols["folds"].append(np.full(b.lam.size - first, passed, dtype=int))
        xs.append(b.x[first:])
        ts.append(b.tangent[first:])
        for key, val in b.reduced.items():
            reduced.setdefault(key, []).append(val[first:])
        for key, val in b.tests.items():
            tests.setdefault(key, []).append(val[first:])
        special += [(q, idx0 + q.index, passed) for q in b.special]
        special_s += [offset + float(q.point.s) for q in b.special]
        offset += float(b.s[-1])
        count += b.lam.size - first
    if count == 0:
        empty = np.zeros(0)
        return _Side(
            direction=direction,
            r=empty,
            s=empty,
            tangent_r=empty,
            newton=np.zeros(0, dtype=int),
            x=np.zeros((0, sysr.qy.shape[1])),
            folds=np.zeros(0, dtype=int),
            reduced={},
            special=[],
            status="start_failed",
            end_r=math.nan,
            end_reason=last.message,
        )
    r = np.concatenate(cols["r"])
    return _Side(
        direction=direction,
        r=r,
        s=np.concatenate(cols["s"]),
        tangent_r=np.concatenate(cols["tangent_r"]),
        newton=np.concatenate(cols["newton"]),
        x=np.concatenate(xs),
        folds=np.concatenate(cols["folds"]),
        reduced={k: np.concatenate(v) for k, v in reduced.items()},
        special=special,
        status=last.status,
        end_r=float(r[-1]),
        end_reason=_end_reason(sysr, last),
        tangent=np.concatenate(ts),
        tests={k: np.concatenate(v) for k, v in tests.items()},
        special_s=special_s,
    )


def _end_reason(sysr: _RingSystem, b) -> str:
    """Why a run ended, in words."""
    if sysr.expired:
        return "wall-time budget reached"
    if b.status == "stopped":
        q = b.special[-1]
        what = "fold (the branch turns back)" if q.kind == "fold" else q.kind
        return f"{what} at r={q.lam:.10g}"
    if b.status == "bound":
        return "grid end reached"
    if b.status == "step_too_small":
        why = b.message.split(": ", 1)[-1]
        return f"branch ends near r={b.lam[-1]:.10g}: {why}"
    return b.message
