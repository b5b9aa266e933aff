r"""The traced boundary curves checked against the per-v special points, and their fallback.

At every grid value of a curve whose branch file is at hand (:mod:`vesicle.pipeline.curve_starts`)
the traced value is compared with the boundary's value located on that branch file
(:mod:`vesicle.filaments.special_points`: the same special point of Fig. 2b or Fig. 3c found
per v on the branches of equilibria of Eq. 1 with the filament's force, Eq. 15 of the rod,
Eq. (ring2) of the ring): :func:`_cross_check` records it (``per_v_location``) and cuts the
curve where the per-v definition has moved to another zero (they differ by more than
:data:`AGREE_TOL`).
Where a curve ends inside the range for a reason that is not the boundary's own (a failed
corrector, a shape check), :func:`_fall_back` reads the grid values past its end per v from
their branch files.
"""

from __future__ import annotations

import math

import numpy as np

from vesicle.pipeline.curve_starts import _BranchFiles, _key
from vesicle.pipeline.curve_tracing import _Piece, _subset
from vesicle.pipeline.families import FAMILIES

__all__ = ["AGREE_TOL"]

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
    for name, _ in FAMILIES[family].boundaries:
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
    for name, _ in FAMILIES[family].boundaries:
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
