"""The mirror-asymmetric ring branches (Sec. 4): the branches that leave the symmetric
ring branches at their antisymmetric branch points, as rows of a ring branch file.

Along a symmetric branch of :func:`vesicle.filaments.ring.branches.compute` the largest
antisymmetric growth rate of the ring's model crosses zero at a located point r*; there
the symmetric state is lifted into the whole space
(:meth:`vesicle.filaments.system.FilamentSystem.lift_point`), left along the antisymmetric
null vector (:func:`vesicle.numerics.continuation.switch_branch`) and the new branch is
followed in r through its folds, with the second variation of the whole space at every
point (:func:`vesicle.solvers.second_variation.second_variation`) and the zeros of the
largest growth rate and of the ring force located.  A branch ends where it comes back to
the mirror-symmetric states: a zero of the centroid height above the ring's plane at an
asymmetry below :data:`BACK` of its first point's (docs/ring.md, "Asymmetric states").
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import replace

import numpy as np
import xarray as xr

from vesicle.errors import check_choice
from vesicle.filaments import branch_file
from vesicle.filaments.ring.asymmetric_file import SCALARS, SOURCE
from vesicle.filaments.ring.asymmetric_measures import measures
from vesicle.filaments.ring.branch_states import _system
from vesicle.filaments.ring.state_measures import BRANCHES, branch_code
from vesicle.filaments.ring.system import _RingSystem
from vesicle.filaments.rod import asymmetry as mirror_asymmetry
from vesicle.filaments.system import STABILITY_CACHE
from vesicle.model import ring_models
from vesicle.model.gauge import Gauge
from vesicle.model.geometry import Geometry
from vesicle.model.units import FORCE_UNIT
from vesicle.numerics.continuation import (
    CALLBACK_ERRORS,
    Branch,
    continue_branch,
    null_vector,
    switch_branch,
)
from vesicle.solvers.integrators import Result
from vesicle.solvers.second_variation import second_variation

__all__ = [
    "MAX_POINTS",
    "SCALARS",
    "SOURCE",
    "SWITCH_AMPLITUDE",
    "asymmetric_rows",
    "branch_attrs",
]

#: W-distance of the first point of a switched branch from its branch point
SWITCH_AMPLITUDE = 0.02

#: continuation points of one asymmetric branch, at most
MAX_POINTS = 400

#: a branch has come back to the mirror-symmetric states where its centroid crosses the
#: ring's plane with an asymmetry below this fraction of its first point's
BACK = 0.5

#: zeros of the centroid height at asymmetric states passed, at most, on one branch
PASSES = 4


#: corrector iterations the step control of an asymmetric branch aims at
ASYMMETRIC_NEWTON = 5


class _AsymmetricSystem(_RingSystem):
    """The whole-space ring system, whose points also store :func:`measures` and whose
    stability is the second variation's (:func:`vesicle.solvers.second_variation.second_variation`:
    on an asymmetric state it is the linearised dynamics', whose pencil would need the
    tie's dense derivative, :meth:`vesicle.model.ring_models.RingRows.tie_derivative`).

    A sliding ring's row is its tangential balance −F t_ρ(m) = 0
    (:meth:`vesicle.model.ring_models.RingRows.balanced`), not t_ρ(m) = 0: its antisymmetric
    branch points are the force-free states of the symmetric branches, where its
    position has no stiffness, and the branch that leaves one is the force-free shape
    with the ring on a parallel off the equator (F = 0, the energy the force-free one's),
    which the row t_ρ(m) = 0 excludes (there the steady equations are regular: no
    branch to switch onto)."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        if self.ring_model == "sliding":
            self.sysm.ring.balanced()

    def stability(self, x: np.ndarray, lam: float, parities: tuple[int, ...] = (0,)):
        """The second variation of the whole space at x, λ (``parities`` is not used: a
        state without mirror symmetry has one sector), cached."""
        key = np.append(x, lam).tobytes()
        if key not in self._stab:
            try:
                jac = self.full_jacobian(x, lam)  # the point's, already computed
                st = second_variation(self.result(x, lam), sectors=False, jac=jac)
            except CALLBACK_ERRORS:
                st = None
            if len(self._stab) >= STABILITY_CACHE:
                self._stab.pop(next(iter(self._stab)))
            self._stab[key] = st
        return self._stab[key]

    def scalars(self, geo: Geometry, lam: dict) -> dict[str, float]:
        out = super().scalars(geo, lam)
        out.update(measures(geo))
        out["ring_slip"] = float(lam.get(ring_models.SLIP, 0.0))
        return out


def _branch_points(ds: xr.Dataset, source: str) -> list[tuple[float, int, int]]:
    """(r, segment, stored index) of the located zeros of the antisymmetric growth rate
    on the branch ``source`` of a ring branch file."""
    out = []
    for i in branch_file.select(ds, source, "zero", "growth_antisymmetric"):
        if str(ds["locate_status"].values[i]) == "located":
            out.append((float(ds["r"].values[i]), int(ds["segment"].values[i]), int(i)))
    return out


def _centroid_test(full, offset: float = 0.0):
    """The test ``symmetric``: the centroid height above the ring's plane
    (:func:`measures`) less ``offset``.  It is odd under the mirror, so it changes sign
    where a branch passes a symmetric state (the asymmetry, even, would only touch zero
    there, between two continuation points); it may also where an asymmetric state has
    its centroid in the ring's plane, which :func:`_follow` passes."""

    def fn(p) -> float:
        rho, z, _ = full.unpack(p.x)
        return measures(Geometry(rho, z))["centroid_height"] - offset

    return fn


def _asymmetry_of(full, x: np.ndarray) -> float:
    rho, z, _ = full.unpack(x)
    return mirror_asymmetry(Geometry(rho, z))


def _joined(parts: list) -> Branch:
    """Runs of one branch, each restarted where the previous stopped, as one branch (the
    arclength continued; the stops between them left out)."""
    if len(parts) == 1:
        return parts[0]
    offsets, total = [], 0.0
    for k, b in enumerate(parts):
        offsets.append(total)
        if k + 1 < len(parts):
            total += float(b.special[-1].point.s)
    keys = sorted({key for b in parts for key in b.reduced})
    tests = sorted({key for b in parts for key in b.tests})

    def cat(get):
        return np.concatenate([np.asarray(get(b)) for b in parts])

    special = []
    for k, (b, off) in enumerate(zip(parts, offsets)):
        mine = b.special[:-1] if k + 1 < len(parts) else b.special
        special += [replace(q, point=replace(q.point, s=q.point.s + off)) for q in mine]
    last = parts[-1]
    return Branch(
        lam=cat(lambda b: b.lam),
        s=np.concatenate([b.s + off for b, off in zip(parts, offsets)]),
        tangent_lam=cat(lambda b: b.tangent_lam),
        newton=cat(lambda b: b.newton),
        orientation=cat(lambda b: b.orientation),
        x=np.concatenate([b.x for b in parts]),
        reduced={
            key: cat(lambda b, key=key: b.reduced.get(key, np.full(b.lam.size, np.nan)))
            for key in keys
        },
        tests={
            key: cat(lambda b, key=key: b.tests.get(key, np.full(b.lam.size, np.nan)))
            for key in tests
        },
        special=special,
        status=last.status,
        message=last.message,
        rejected=sum(b.rejected for b in parts),
        last=last.last,
        tangent=np.concatenate([b.tangent for b in parts]) if last.tangent is not None else None,
    )


def _follow(sym, full, res: Result, r_bp: float, lo: float, hi: float, max_points: int, targets=()):
    """The switched branch at the branch point ``res`` (r = r_bp), with a state solved at
    every ring radius of ``targets`` it crosses."""
    p_sym = sym.point_at(sym.x_of(res), r_bp)
    if p_sym is None:
        return None, "the symmetric state at the branch point did not converge"
    p = full.lift_point(sym, p_sym)
    phi = null_vector(p.jac, full.qy_anti, full.qe_anti)
    # the step control aims at ASYMMETRIC_NEWTON corrector iterations: the Newton
    # Jacobian carries the tie's exact derivative (vesicle.model.ring_models.RingRows), and
    # the corrector converges in two or three
    settings = replace(
        full.settings(
            lam_min=lo,
            lam_max=hi,
            detect_folds=True,
            detect_branch_points=False,
            max_steps=max_points,
        ),
        targets=tuple(float(t) for t in targets),
        target_newton=ASYMMETRIC_NEWTON,
        max_newton=2 * ASYMMETRIC_NEWTON,
    )
    settings = replace(settings, stop_at=("symmetric",))

    def tests(offset=0.0):
        out = {
            "growth": full.rate_test("growth_rate"),
            "force": full.tests()["force"],
            "symmetric": _centroid_test(full, offset),
        }
        if full.ring_model == "sliding":
            del out["force"]  # zero on the whole branch (the force-free shape)
        return out

    branch = switch_branch(
        full.system,
        p,
        settings,
        amplitude=SWITCH_AMPLITUDE,
        phi=phi,
        tests=tests(),
        check=full.check,
        reduce=full.reduce,
    )
    if branch.lam.size == 0:
        return branch, ""
    # the centroid crosses the ring's plane: back at the symmetric states if the
    # asymmetry there is below BACK times the first point's; else go on past it
    first = _asymmetry_of(full, branch.x[0])
    parts = [branch]
    for _ in range(PASSES):
        b = parts[-1]
        stop = b.special[-1] if b.status == "stopped" and b.special else None
        if stop is None or stop.name != "symmetric":
            break
        q = stop.point
        left = max_points - sum(part.lam.size for part in parts)
        if _asymmetry_of(full, q.x) < BACK * first or left <= 0:
            break
        offset = _centroid_test(full)(q)
        more = continue_branch(
            full.system,
            q.x,
            q.lam,
            replace(settings, max_steps=left),
            tangent=q.tangent,
            tests=tests(offset),
            check=full.check,
            reduce=full.reduce,
        )
        if more.lam.size == 0:
            break
        parts.append(more)
    return _joined(parts), ""


def _asymmetric_row(full, kind, x, r, reduced, k, parent, r_bp, **extra) -> branch_file.Row:
    """One state of the asymmetric branch ``k`` (leaving the symmetric branch ``parent``
    at r = ``r_bp``) as a row of a ring branch file (:mod:`vesicle.filaments.branch_file`)."""
    rho, z, lam = full.unpack(x)
    geo = Geometry(rho, z)
    scalars = dict.fromkeys(SCALARS, math.nan)
    scalars.update(
        energy=geo.energy(full.problem.c0),
        force=float(lam.get("ring_force", 0.0)) / FORCE_UNIT,
        ring_slip=float(lam.get(ring_models.SLIP, 0.0)),
        sigma=float(lam.get("sigma", math.nan)),
        pressure=float(lam.get("pressure", math.nan)),
        pole_distance=geo.pole_distance,
        growth_rate=float(reduced.get("growth_rate", math.nan)),
        branch_point_r=float(r_bp),
    )
    scalars.update({key: val for key, val in measures(geo).items() if key in SCALARS})
    stable = reduced.get("stable", math.nan)
    ints = {
        "stable": int(stable) if math.isfinite(float(stable)) else -1,
        "parent_branch": branch_code(parent),
        "asymmetric_branch": int(k),
    }
    return branch_file.Row(
        source=SOURCE,
        kind=kind,
        lam=float(r),
        rho=np.asarray(rho, float).copy(),
        z=np.asarray(z, float).copy(),
        scalars=scalars,
        ints=ints,
        **extra,
    )


def _branch_rows(full, branch, k: int, parent: str, r_bp: float) -> list[branch_file.Row]:
    """The rows of one switched branch: its steps (``step``; the last one ``bound`` if
    the run stopped at a bound of r), its located folds and zeros (of the largest
    growth rate, ``growth``, and of the force) and its states at the target radii
    (``target``); ``segment`` counts the folds passed."""
    folds = sorted(q.point.s for q in branch.special if q.kind == "fold")
    rows = []
    for j in range(branch.lam.size):
        red = {key: val[j] for key, val in branch.reduced.items()}
        s_j = float(branch.s[j])
        rows.append(
            _asymmetric_row(
                full,
                "step",
                branch.x[j],
                branch.lam[j],
                red,
                k,
                parent,
                r_bp,
                arclength=s_j,
                segment=int(np.searchsorted(folds, s_j, side="left")),
                tangent_lam=float(branch.tangent_lam[j]),
                steps=int(branch.newton[j]),
            )
        )
    for q in branch.special:
        if q.kind not in ("fold", "zero", "target"):
            continue
        p = q.point
        red = {"growth_rate": q.tests.get("growth", math.nan)}
        red["stable"] = (
            float(red["growth_rate"] <= 0.0) if math.isfinite(red["growth_rate"]) else math.nan
        )
        rows.append(
            _asymmetric_row(
                full,
                q.kind,
                p.x,
                p.lam,
                red,
                k,
                parent,
                r_bp,
                name=q.name or "",
                locate_status=q.status,
                arclength=float(p.s),
                segment=int(np.searchsorted(folds, float(p.s), side="left")),
                tangent_lam=float(p.tangent_lam),
                steps=int(p.newton),
            )
        )
    return rows


def asymmetric_rows(
    branches: xr.Dataset,
    init: str,
    *,
    first: int = 0,
    max_points: int | None = None,
    max_wall: float = 1800.0,
    gauge: Gauge | None = None,
    targets=None,
) -> tuple[list[branch_file.Row], list[dict]]:
    """The states of the asymmetric branches leaving the symmetric branch ``init`` of the
    ring branch file ``branches`` at its located antisymmetric branch points (module
    docstring), as rows of source :data:`SOURCE` numbered from ``first``, and per branch
    its description (``index``, ``from``, ``branch_point_r``, ``branch_point_segment``,
    ``end_status``, ``end_reason``); each branch is followed for ``max_points`` points at
    most (default :data:`MAX_POINTS`), with a state (kind ``target``) solved at every
    ring radius of ``targets`` it crosses (default: the branch file's ``targets``, the
    radii of the grids read from it)."""
    t_start = time.perf_counter()
    if targets is None:
        targets = branches.attrs.get("targets", "[]")
        targets = json.loads(targets) if isinstance(targets, str) else np.atleast_1d(targets)
    targets = sorted({round(float(t), 10) for t in targets})
    init = check_choice("init", init, BRANCHES)
    max_points = MAX_POINTS if max_points is None else int(max_points)
    lo, hi = float(branches.attrs["r_lo"]), float(branches.attrs["r_hi"])
    sym = _system(branches, gauge=gauge)
    full = _system(branches, "full", _AsymmetricSystem, gauge=gauge)
    full.stability_on = True
    full.deadline = t_start + max_wall
    rows: list[branch_file.Row] = []
    info: list[dict] = []
    for k, (r_bp, segment, i) in enumerate(_branch_points(branches, init), start=first):
        rho, z, lam = branch_file.state(branches, i)
        lam = {
            "ring_force": lam.get("force", 0.0),
            "sigma": lam["sigma"],
            "pressure": lam["pressure"],
        }
        x_bp = sym.pack(rho, z, lam)
        res = sym.result(x_bp, r_bp)
        branch, why = _follow(sym, full, res, r_bp, lo, hi, max_points, targets)
        desc = {"index": k, "from": init, "branch_point_r": r_bp, "branch_point_segment": segment}
        if branch is None or branch.lam.size == 0:
            info.append({**desc, "end_status": "start_failed", "end_reason": why or branch.message})
            continue
        info.append({**desc, "end_status": branch.status, "end_reason": branch.message})
        start = _asymmetric_row(
            full,
            "branch_point",
            full.pack(*sym.unpack(x_bp)),
            r_bp,
            sym.stability_reduction(x_bp, r_bp),
            k,
            init,
            r_bp,
            locate_status=str(branches["locate_status"].values[i]),
            arclength=0.0,
            segment=0,
        )
        rows += [start, *_branch_rows(full, branch, k, init, r_bp)]
    return rows, info


def branch_attrs(info: list[dict]) -> dict:
    """The attributes that describe the asymmetric branches of a branch file: the method
    and, as JSON, the description of each (:func:`asymmetric_rows`)."""
    return {
        "asymmetric_method": (
            "switch_branch at the antisymmetric branch points (the antisymmetric null "
            "vector), pseudo-arclength in r on all states"
        ),
        "asymmetric_switch_amplitude": SWITCH_AMPLITUDE,
        "asymmetric_branches": json.dumps(info),
    }
