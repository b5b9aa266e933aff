"""The symmetric ring states of a branch file solved again (Sec. 4): the continuation
system of a ring branch file (its v, N, tol, c0 and model), and the state at exactly a
ring radius on one segment of a stored branch (:func:`symmetric_state`): Newton's method
at fixed r from the stored states around r, or, next to a fold, from the fold's parabola,
or by continuation from a stored state.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from vesicle.filaments import branch_file
from vesicle.filaments.ring.system import _RingSystem
from vesicle.model import ring_models
from vesicle.model.gauge import DEFAULT as DEFAULT_GAUGE
from vesicle.model.gauge import RING as RING_GAUGE
from vesicle.model.gauge import Gauge
from vesicle.numerics.continuation import continue_branch
from vesicle.solvers.integrators import Result

__all__ = ["symmetric_state"]


def symmetric_state(
    ds: xr.Dataset, source: str, r: float, segment: int = 0, gauge: Gauge | None = None
) -> Result | None:
    """The symmetric state at exactly ring radius ``r`` on one segment of the branch
    ``source`` (``prolate``, ``oblate``) of a ring branch file
    (:func:`vesicle.filaments.ring.branches.compute`), the folds that end it included: Newton's
    method at fixed r from the stored state of that segment nearest in r (its ring
    model's system on ``gauge``, by default the one the file names); None if it does not
    converge or the segment's stored states do not reach r."""
    idx = _segment_states(ds, source, int(segment))
    if idx.size == 0:
        return None
    rr = ds["r"].values[idx]
    if not rr.min() - 1e-12 <= r <= rr.max() + 1e-12:
        return None
    # the two stored states of the segment around r (r is monotone on a segment), the
    # start interpolated linearly between them
    order = idx[np.argsort(rr)]
    rs = ds["r"].values[order]
    k = int(np.clip(np.searchsorted(rs, r), 1, order.size - 1)) if order.size > 1 else 0
    a, b = int(order[max(k - 1, 0)]), int(order[k])
    theta = 0.0 if rs[k] == rs[max(k - 1, 0)] else (r - rs[k - 1]) / (rs[k] - rs[k - 1])
    sa, sb = branch_file.state(ds, a), branch_file.state(ds, b)
    rho = (1 - theta) * sa[0] + theta * sb[0]
    z = (1 - theta) * sa[1] + theta * sb[1]
    lam = {
        key: (1 - theta) * sa[2].get(src, 0.0) + theta * sb[2].get(src, 0.0)
        for key, src in (("ring_force", "force"), ("sigma", "sigma"), ("pressure", "pressure"))
    }
    sysr = _system(ds, gauge=gauge)
    x = sysr.solve_at(sysr.pack(rho, z, lam), float(r))
    # next to a fold Newton's method at fixed r may not converge: start from the fold's
    # parabola, else continue to r from the nearer stored state, else from the other
    r_all = ds["r"].values
    folds = r_all[idx[ds["kind"].values[idx].astype(str) == "fold"]]
    for f, o in ((a, b), (b, a)):
        if x is None and f != o and np.any(np.abs(folds - r_all[f]) < 1e-12):
            x = _next_to_fold(sysr, ds, f, o, float(r))
    for i in (a, b) if abs(theta) < 0.5 else (b, a):
        if x is None:
            x = _continued_to(sysr, ds, i, float(r))
    return None if x is None else sysr.result(x, float(r))


def _segment_states(ds: xr.Dataset, source: str, segment: int) -> np.ndarray:
    """The stored states of one segment of a symmetric branch and the folds that end it:
    a fold lies between two segments and is stored with either, so it belongs to the
    segments of the states next to it along the arclength."""
    idx = branch_file.select(ds, source)
    seg = ds["segment"].values[idx]
    fold = ds["kind"].values[idx].astype(str) == "fold"
    s = ds["arclength"].values[idx]
    others = ~fold & np.isfinite(s)
    s_o, seg_o = s[others], seg[others]
    keep = seg == segment
    for j in np.flatnonzero(fold):
        before = seg_o[s_o < s[j]]
        after = seg_o[s_o > s[j]]
        near = {int(before[-1])} if before.size else set()
        near |= {int(after[0])} if after.size else set()
        keep[j] = segment in near
    return idx[keep]


def _stored_x(sysr, ds: xr.Dataset, i: int) -> np.ndarray:
    rho, z, lam = branch_file.state(ds, i)
    lam = {"ring_force": lam.get("force", 0.0), "sigma": lam["sigma"], "pressure": lam["pressure"]}
    return sysr.pack(rho, z, lam)


def _next_to_fold(sysr, ds: xr.Dataset, fold: int, other: int, r: float) -> np.ndarray | None:
    """The state at r on the side of the fold ``fold`` where the stored state ``other``
    lies: Newton's method at fixed r from the fold's parabola, x_f + σ t with t the fold's
    tangent (towards ``other``) and σ = √(|r − r_f|/κ), κ = |r_o − r_f|/Δs² from the two
    stored states (Newton's basin at fixed r shrinks like σ there, the parabola's error
    like σ²; the tangent and the stored arclength are both in the continuation's
    W-norm)."""
    r_f, r_o = float(ds["r"].values[fold]), float(ds["r"].values[other])
    d_s = float(ds["arclength"].values[other] - ds["arclength"].values[fold])
    if not (d_s != 0.0 and (r_o - r_f) * (r - r_f) > 0.0 and abs(r - r_f) < abs(r_o - r_f)):
        return None
    x_f, x_o = _stored_x(sysr, ds, fold), _stored_x(sysr, ds, other)
    p = sysr.point_at(x_f, r_f)
    if p is None:
        return None
    t_x = p.tangent[:-1]
    sign = 1.0 if float(np.dot(t_x, x_o - x_f)) >= 0.0 else -1.0
    kappa = abs(r_o - r_f) / d_s**2
    sigma = math.sqrt(abs(r - r_f) / kappa)
    return sysr.solve_at(x_f + sign * sigma * t_x, r)


def _continued_to(sysr, ds: xr.Dataset, i: int, r: float) -> np.ndarray | None:
    """The state at r by pseudo-arclength continuation from the stored state ``i`` (its
    segment's side of a fold), stopped at r."""
    rho, z, lam = branch_file.state(ds, i)
    lam = {"ring_force": lam.get("force", 0.0), "sigma": lam["sigma"], "pressure": lam["pressure"]}
    r_i = float(ds["r"].values[i])
    if abs(r_i - r) < 1e-14:
        return sysr.solve_at(sysr.pack(rho, z, lam), r)
    settings = sysr.settings(
        direction=1 if r > r_i else -1,
        targets=(r,),
        stop_at=("target",),
        max_steps=200,
        detect_folds=False,
    )
    b = continue_branch(sysr.system, sysr.pack(rho, z, lam), r_i, settings)
    hits = [q for q in b.special if q.kind == "target" and abs(q.lam - r) < 1e-12]
    return hits[0].x if hits else None


def _cached_system(cls, v, n, tol, gauge, c0, model, sector):
    return cls(v, n, tol, gauge, c0, ring_model=model, sector=sector)


def _system(ds: xr.Dataset, sector: str = "symmetric", cls=None, gauge: Gauge | None = None):
    """The ring's continuation system of a branch file (its v, N, tol, c0 and model) on
    ``gauge`` (default: equal chords unless the file names the adaptive gauge)."""
    cls = cls or _RingSystem
    if gauge is None:
        label = str(ds.attrs.get("gauge", "equal"))
        gauge = RING_GAUGE if "equal" in label else DEFAULT_GAUGE
    if cls is _RingSystem:
        return _cached_system(
            cls,
            float(ds.attrs["v"]),
            int(ds.attrs["N"]),
            float(ds.attrs["tol"]),
            gauge,
            float(ds.attrs.get("c0", 0.0)),
            str(ds.attrs.get("ring_model", ring_models.DEFAULT)),
            sector,
        )
    return cls(
        float(ds.attrs["v"]),
        int(ds.attrs["N"]),
        float(ds.attrs["tol"]),
        gauge,
        float(ds.attrs.get("c0", 0.0)),
        ring_model=str(ds.attrs.get("ring_model", ring_models.DEFAULT)),
        sector=sector,
    )
