"""The mirror-asymmetric ring branches in a ring branch file (Sec. 4): the source of
their states (:data:`SOURCE`), the scalars stored per state (:data:`SCALARS`), and what
is read from them: the special points of each branch (folds, zeros of the largest growth
rate with the side of r where the branch is unstable, force zeros;
:func:`asymmetric_points`, which :func:`vesicle.filaments.special_points.ring_points`
reports) and the lowest state at a ring radius (:func:`lowest_state`).
"""

from __future__ import annotations

import json
import math

import numpy as np
import xarray as xr

from vesicle.filaments import branch_file

__all__ = ["AT_FOLD", "SCALARS", "SOURCE", "asymmetric_points", "lowest_state"]

#: the source of the asymmetric branches' states in a ring branch file
SOURCE = "asymmetric"

#: the float scalars stored for every state of an asymmetric branch (names of
#: :mod:`vesicle.model.variables`)
SCALARS = (
    "energy",
    "force",
    "ring_slip",
    "sigma",
    "pressure",
    "pole_distance",
    "area_fraction_below",
    "centroid_height",
    "ring_arclength_fraction",
    "asymmetry",
    "growth_rate",
    "branch_point_r",
)

#: a zero of the growth rate this close in r to a fold of its branch is at the fold
AT_FOLD = 1e-5


def asymmetric_points(ds: xr.Dataset, init: str | None = None) -> list[dict]:
    """The special points of the asymmetric branches of a ring branch file (source
    :data:`SOURCE`; those leaving the symmetric branch ``init``, or all), per branch
    (JSON-ready): its branch point (r, segment of the symmetric branch), the range of r it
    covers, why it ended, and its folds, stability changes (zeros of the largest growth
    rate, with the side of r where the branch is unstable) and force zeros."""
    out = []
    for desc in json.loads(str(ds.attrs.get("asymmetric_branches", "[]"))):
        if init is not None and desc["from"] != init:
            continue
        k = int(desc["index"])
        mine = branch_file.select(ds, SOURCE)
        if mine.size:  # (a branch that failed to start has no states)
            mine = mine[ds["asymmetric_branch"].values[mine] == k]
        kinds = ds["kind"].values[mine].astype(str)
        steps = mine[kinds == "step"]
        r = ds["r"].values[steps]
        folds = ds["r"].values[mine[kinds == "fold"]]
        specials = []
        for j in mine[np.isin(kinds, ("fold", "zero"))]:
            row = {
                "kind": str(ds["kind"].values[j]),
                "name": str(ds["name"].values[j]) or None,
                "status": str(ds["locate_status"].values[j]),
                "r": _num(ds["r"].values[j]),
                "energy": _num(ds["energy"].values[j]),
                "force": _num(ds["force"].values[j]),
                "growth_rate": _num(ds["growth_rate"].values[j]),
            }
            if row["kind"] == "zero" and row["name"] == "growth":
                r0 = float(ds["r"].values[j])
                at_fold = bool(np.any(np.abs(folds - r0) < AT_FOLD))
                row["unstable"] = "at the fold" if at_fold else _unstable_side(ds, steps, r0)
            specials.append(row)
        out.append(
            {
                "from": desc["from"],
                "branch_point_r": _num(desc["branch_point_r"]),
                "branch_point_segment": int(desc["branch_point_segment"]),
                "r_range": [_num(r.min()), _num(r.max())] if r.size else None,
                "points": int(steps.size),
                "end_status": str(desc["end_status"]),
                "end_reason": str(desc["end_reason"]),
                "special_points": specials,
            }
        )
    return out


def _num(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _unstable_side(ds: xr.Dataset, steps: np.ndarray, r0: float) -> str | None:
    """On which side of r0 the largest growth rate of a branch is positive, from its
    stored steps (in the order of their arclength) next to the zero (None if they do not
    say)."""
    r = ds["r"].values[steps]
    g = ds["growth_rate"].values[steps]
    i = int(np.argmin(np.abs(r - r0)))
    for a, b in ((i - 1, i), (i, i + 1)):
        if a >= 0 and b < steps.size and (r[a] - r0) * (r[b] - r0) < 0:
            if not (math.isfinite(g[a]) and math.isfinite(g[b])):
                return None
            return "above" if (g[b] - g[a]) * (r[b] - r[a]) > 0 else "below"
    return None


def lowest_state(ds: xr.Dataset, r: float) -> dict | None:
    """The lowest-energy state of the asymmetric branches of a ring branch file within
    1e-9 of ring radius ``r`` (a state the run solved exactly there), or None."""
    mine = branch_file.select(ds, SOURCE)
    sel = mine[np.abs(ds["r"].values[mine] - r) < 1e-9]
    if sel.size == 0:
        return None
    i = int(sel[np.argmin(ds["energy"].values[sel])])
    return {name: float(ds[name].values[i]) for name in SCALARS}
