r"""Where the ring's branches end, cross and change stability, located on whole branches.

Everything here reads the datasets of :func:`vesicle.ring.ring_branch_full` (the
mirror-symmetric branch of each init followed by pseudo-arclength continuation through its
folds, with the folds and the zeros of the test functions located by the engine to
:data:`vesicle.ring.LOCATE_TOL` in r) and returns plain dicts (JSON-ready: floats, strings,
lists, None), which ``vesicle boundaries ring`` and ``vesicle branch ring`` print.

``r_c``
    The first-order transition: the ring radius where the prolate and oblate energies are
    equal, on the first pass of each branch (segment 0).  Bracketed by the sign change of
    E_prolate − E_oblate interpolated between the continuation points of the two branches,
    then found by Brent's method on the difference of two Newton solves at fixed r, one on
    each branch (:func:`vesicle.ring.solve_on_branch`), to :data:`XTOL` in r.
``*_fold``
    The first fold on each side of the force-free shape (the end of the first pass; past
    it the branch turns back, unstable to a mirror-symmetric mode).
``*_force_zero``
    The first zero of the ring force past the force-free shape (an energy maximum along
    the branch: where a ring that can only push, or only pull, lets go).
stability changes
    The zeros of the largest growth rate of each mirror sector along the branch; each is
    reported with the side of r (``above``/``below``) on which the sector is unstable, or
    ``past the fold`` for a zero at a fold.  A zero in the antisymmetric sector is a
    symmetry-breaking branch point, one in the symmetric sector a fold.
"""

from __future__ import annotations

import itertools
import math
import time

import numpy as np
import xarray as xr
from scipy.optimize import brentq

from . import ring
from .gauge import RING as RING_GAUGE
from .gauge import Gauge

__all__ = [
    "XTOL",
    "branch_report",
    "energy_crossing",
    "ring_boundaries",
    "rod_boundaries",
    "rod_branch_report",
    "rod_stability_changes",
    "special_points",
    "stability_changes",
]

#: tolerance in r of the root finding for r_c
XTOL = 1e-10

#: a shape whose poles are closer than this (R0) when the branch ends has them in contact
POLE_CONTACT = 1e-2

#: a zero of a growth rate this close in r to a fold is at the fold
_AT_FOLD = 1e-6

#: sectors of the growth-rate test functions
_SECTORS = {"growth_symmetric": "symmetric", "growth_antisymmetric": "antisymmetric"}


def _num(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def special_points(ds: xr.Dataset) -> list[dict]:
    """The special points of a :func:`vesicle.ring.ring_branch_full` dataset, in the
    order of the arclength: kind, test-function name, locating status, r, segment,
    side of the force-free shape, energy, force and the two largest growth rates."""
    out = []
    for i in range(ds.sizes.get("special", 0)):
        s = float(ds["special_arclength"].values[i])
        out.append(
            {
                "kind": str(ds["special_kind"].values[i]),
                "name": str(ds["special_name"].values[i]) or None,
                "status": str(ds["special_status"].values[i]),
                "r": _num(ds["special_r"].values[i]),
                "segment": int(ds["special_segment"].values[i]),
                "side": "upper" if s > 0 else "lower" if s < 0 else "start",
                "energy": _num(ds["special_energy"].values[i]),
                "force": _num(ds["special_force"].values[i]),
                "growth_rate_symmetric": _num(ds["special_growth_rate_symmetric"].values[i]),
                "growth_rate_antisymmetric": _num(
                    ds["special_growth_rate_antisymmetric"].values[i]
                ),
            }
        )
    return out


def _neighbours(ds: xr.Dataset, s: float) -> tuple[int | None, int | None]:
    """The branch points just before and just after arclength s."""
    a = ds["arclength"].values
    before = np.flatnonzero(a < s)
    after = np.flatnonzero(a > s)
    return (int(before[-1]) if before.size else None, int(after[0]) if after.size else None)


def stability_changes(ds: xr.Dataset) -> list[dict]:
    """The zeros of the largest growth rate of each mirror sector along a full branch,
    each with the side of r where the sector is unstable (module docstring)."""
    out = []
    kinds = ds["special_kind"].values
    folds = ds["special_r"].values[kinds == "fold"]
    for i in range(ds.sizes.get("special", 0)):
        name = str(ds["special_name"].values[i])
        if str(kinds[i]) != "zero" or name not in _SECTORS:
            continue
        r0 = float(ds["special_r"].values[i])
        s0 = float(ds["special_arclength"].values[i])
        key = f"growth_rate_{_SECTORS[name]}"
        a, b = _neighbours(ds, s0)
        unstable = None
        if np.any(np.abs(folds - r0) < _AT_FOLD):
            unstable = "past the fold"
        elif a is not None and b is not None:
            ra, rb = float(ds["r"].values[a]), float(ds["r"].values[b])
            ma, mb = float(ds[key].values[a]), float(ds[key].values[b])
            if (ra - r0) * (rb - r0) > 0:  # both on one side in r: the zero is at a fold
                unstable = "past the fold"
            elif math.isfinite(ma) and math.isfinite(mb) and ra != rb:
                unstable = "above" if (mb - ma) * (rb - ra) > 0 else "below"
        out.append(
            {
                "sector": _SECTORS[name],
                "r": _num(r0),
                "segment": int(ds["special_segment"].values[i]),
                "side": "upper" if s0 > 0 else "lower",
                "unstable": unstable,
                "status": str(ds["special_status"].values[i]),
            }
        )
    return out


def _first(ds: xr.Dataset, kind: str, side: str, name: str | None = None) -> float | None:
    """r of the special point of ``kind`` (and test ``name``) on segment 0 nearest to the
    force-free shape on ``side``."""
    best = None
    for i in range(ds.sizes.get("special", 0)):
        if str(ds["special_kind"].values[i]) != kind or int(ds["special_segment"].values[i]):
            continue
        if name is not None and str(ds["special_name"].values[i]) != name:
            continue
        s = float(ds["special_arclength"].values[i])
        if (s > 0) != (side == "upper") or s == 0:
            continue
        if best is None or abs(s) < abs(best[0]):
            best = (s, float(ds["special_r"].values[i]))
    return None if best is None else best[1]


def _end(ds: xr.Dataset, side: str) -> tuple[float | None, str]:
    """Where one side of a full branch ends and why (``pole contact`` when the poles
    meet)."""
    r = _num(ds.attrs[f"{side}_end_r"])
    reason = str(ds.attrs[f"{side}_end_reason"])
    end = 0 if side == "lower" else -1
    pd = float(ds["pole_distance"].values[end])
    contact = "self-intersection" in reason or "poles in contact" in reason
    if contact and math.isfinite(pd) and pd < POLE_CONTACT:
        reason = f"pole contact (pole distance {pd:.3g} at the last point; {reason})"
    return r, reason


def _segment0(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    sel = ds["segment"].values == 0
    r = ds["r"].values[sel]
    e = ds["energy"].values[sel]
    order = np.argsort(r)
    return r[order], e[order]


def energy_crossing(
    ds_prolate: xr.Dataset,
    ds_oblate: xr.Dataset,
    gauge: Gauge = RING_GAUGE,
    xtol: float = XTOL,
) -> dict:
    """r_c, where the prolate and oblate energies are equal on the first pass of each
    branch (module docstring).

    Returns ``{"r_c", "energy", "bracket", "evaluations"}``; ``r_c`` is None where the two
    energies do not cross (prolate lower below, higher above) where both branches exist.
    """
    rp, ep = _segment0(ds_prolate)
    ro, eo = _segment0(ds_oblate)
    none = {"r_c": None, "energy": None, "bracket": None, "evaluations": 0}
    if rp.size < 2 or ro.size < 2:
        return none
    lo, hi = max(rp[0], ro[0]), min(rp[-1], ro[-1])
    x = np.unique(np.concatenate((rp, ro)))
    x = x[(x >= lo) & (x <= hi)]
    if x.size < 2:
        return none
    d = np.interp(x, rp, ep) - np.interp(x, ro, eo)
    k = next((i for i in range(x.size - 1) if d[i] < 0.0 <= d[i + 1]), None)
    if k is None:
        lower = "prolate" if d[0] < 0 else "oblate"
        return {
            **none,
            "note": f"no crossing on [{lo:.6g}, {hi:.6g}], where both first passes exist: "
            f"the {lower} is lower at its start",
        }
    count = 0
    energies: dict[float, tuple[float, float]] = {}

    def gap(r: float) -> float:
        nonlocal count
        count += 1
        pro = ring.solve_on_branch(ds_prolate, r, 0, gauge)
        obl = ring.solve_on_branch(ds_oblate, r, 0, gauge)
        if not (pro.converged and obl.converged):
            raise ArithmeticError(f"no converged state on both branches at r={r:.10g}")
        energies[r] = (pro.energy, obl.energy)
        return pro.energy - obl.energy

    a, b = float(x[k]), float(x[k + 1])
    ga, gb = gap(a), gap(b)
    # the interpolated sign change brackets the root unless it lies within the
    # interpolation error of a point: then widen by one point on each side
    i, j = k, k + 1
    while ga * gb > 0 and (i > 0 or j < x.size - 1):
        i, j = max(i - 1, 0), min(j + 1, x.size - 1)
        a, b = float(x[i]), float(x[j])
        ga, gb = gap(a), gap(b)
    if ga * gb > 0:
        return {**none, "evaluations": count}
    r_c = float(brentq(gap, a, b, xtol=xtol, rtol=4 * np.finfo(float).eps))
    if r_c not in energies:
        gap(r_c)
    e_p, e_o = energies[r_c]
    return {
        "r_c": r_c,
        "energy": float(0.5 * (e_p + e_o)),
        "bracket": [a, b],
        "evaluations": count,
    }


def _full(v, init, n, tol, gauge, max_wall) -> xr.Dataset:
    return ring.ring_branch_full(v, init, n, tol=tol, gauge=gauge, max_wall=max_wall)


def branch_report(
    v: float,
    init: str = "prolate",
    n: int = 120,
    *,
    tol: float = 1e-8,
    gauge: Gauge = RING_GAUGE,
    max_wall: float = 1800.0,
    ds: xr.Dataset | None = None,
) -> dict:
    """The special points along one whole branch (``vesicle branch ring``): the
    force-free shape, both ends with their reasons, every located special point and the
    stability changes.  ``ds``: an already computed :func:`vesicle.ring.ring_branch_full`
    dataset of this branch."""
    if ds is None:
        ds = _full(v, init, n, tol, gauge, max_wall)
    lower_r, lower_reason = _end(ds, "lower")
    upper_r, upper_reason = _end(ds, "upper")
    return {
        "family": "ring",
        "v": float(ds.attrs["v"]),
        "init": str(ds.attrs["init"]),
        "N": int(ds.attrs["N"]),
        "free_r": _num(ds.attrs["free_equator_radius"]),
        "free_energy": _num(ds.attrs["free_energy"]),
        "points": int(ds.sizes["point"]),
        "r_range": [_num(ds["r"].min()), _num(ds["r"].max())],
        "lower_end": lower_r,
        "lower_end_reason": lower_reason,
        "upper_end": upper_r,
        "upper_end_reason": upper_reason,
        "upper_fold": _first(ds, "fold", "upper"),
        "lower_fold": _first(ds, "fold", "lower"),
        "upper_force_zero": _first(ds, "zero", "upper", "force"),
        "lower_force_zero": _first(ds, "zero", "lower", "force"),
        "special_points": special_points(ds),
        "stability_changes": stability_changes(ds),
        "wall_time": _num(ds.attrs.get("wall_time_total", math.nan)),
    }


def ring_boundaries(
    v: float = 0.7,
    n: int = 120,
    *,
    tol: float = 1e-8,
    gauge: Gauge = RING_GAUGE,
    max_wall: float = 1800.0,
    branches: dict[str, xr.Dataset] | None = None,
) -> dict:
    """The boundaries of the ring's phase diagram at reduced volume ``v`` and N intervals
    (``vesicle boundaries ring``), from the two whole branches (module docstring).

    Returns a dict with ``r_c`` (and ``energy_at_r_c``), ``prolate_fold``,
    ``prolate_force_zero``, ``oblate_fold`` (None if the lower side of the oblate ends
    otherwise), ``oblate_end`` and ``oblate_end_reason`` (where and why the first pass of
    the oblate ends toward small r: its fold, or e.g. pole contact), ``oblate_force_zero``,
    the free radii, the other ends of the two first passes and ``stability_changes``
    (per branch, :func:`stability_changes`).  ``branches``: already computed
    :func:`vesicle.ring.ring_branch_full` datasets by init.
    """
    t = {} if branches is None else dict(branches)
    for init in ring.BRANCHES:
        if init not in t:
            t[init] = _full(v, init, n, tol, gauge, max_wall)
    pro, obl = t["prolate"], t["oblate"]
    cross = energy_crossing(pro, obl, gauge)
    oblate_fold = _first(obl, "fold", "lower")
    if oblate_fold is not None:
        oblate_end, oblate_reason = oblate_fold, "fold"
    else:
        oblate_end, oblate_reason = _end(obl, "lower")
    prolate_fold = _first(pro, "fold", "upper")
    p_up = (prolate_fold, "fold") if prolate_fold is not None else _end(pro, "upper")
    p_low = _end(pro, "lower")
    o_up = _end(obl, "upper")
    return {
        "family": "ring",
        "v": float(pro.attrs["v"]),
        "N": int(pro.attrs["N"]),
        "r_c": cross["r_c"],
        "energy_at_r_c": cross["energy"],
        **({"r_c_note": cross["note"]} if "note" in cross else {}),
        "prolate_fold": prolate_fold,
        "prolate_force_zero": _first(pro, "zero", "upper", "force"),
        "oblate_fold": oblate_fold,
        "oblate_end": oblate_end,
        "oblate_end_reason": oblate_reason,
        "oblate_force_zero": _first(obl, "zero", "lower", "force"),
        "prolate_free_r": _num(pro.attrs["free_equator_radius"]),
        "oblate_free_r": _num(obl.attrs["free_equator_radius"]),
        "prolate_upper_end": p_up[0],
        "prolate_upper_end_reason": p_up[1],
        "prolate_lower_end": p_low[0],
        "prolate_lower_end_reason": p_low[1],
        "oblate_upper_end": o_up[0],
        "oblate_upper_end_reason": o_up[1],
        "stability_changes": {
            "prolate": stability_changes(pro),
            "oblate": stability_changes(obl),
        },
        "locate_tol": ring.LOCATE_TOL,
        "r_c_xtol": XTOL,
    }


# ----------------------------------------------------------------------------------------
# the rod (Sec. 3)
# ----------------------------------------------------------------------------------------
#: the rod's growth-rate test functions and their sectors
_ROD_SECTORS = {
    "growth_symmetric": "symmetric",
    "growth_antisymmetric": "antisymmetric",
    "growth": "all",
}

#: how far past the branch point the one-tube branch is followed by ``rod_boundaries``
ROD_ONE_TUBE_REACH = 0.6


def _point_dict(q, reduce) -> dict:
    """A special point of a rod run as a JSON row."""
    red = reduce(q.point.x, q.point.lam)
    return {
        "kind": q.kind,
        "name": q.name,
        "status": q.status,
        "ell": _num(q.lam),
        "energy": _num(red.get("energy", math.nan)),
        "force_multiplier": _num(red.get("force_multiplier", math.nan)),
        "asymmetry": _num(red.get("asymmetry", math.nan)),
        "growth_rate_symmetric": _num(q.tests.get("growth_symmetric", math.nan)),
        "growth_rate_antisymmetric": _num(q.tests.get("growth_antisymmetric", math.nan)),
        "growth_rate": _num(red.get("growth_rate", math.nan)),
    }


def rod_stability_changes(branch) -> list[dict]:
    """The zeros of the largest growth rate of each mirror sector along a rod run, each
    with the side of ℓ (``above``/``below``) on which the sector is unstable."""
    out = []
    for q in branch.special:
        if q.kind != "zero" or q.name not in _ROD_SECTORS:
            continue
        i = q.index
        unstable = None
        if i + 1 < branch.lam.size:
            la, lb = float(branch.lam[i]), float(branch.lam[i + 1])
            ma, mb = float(branch.tests[q.name][i]), float(branch.tests[q.name][i + 1])
            if la != lb and ma * mb < 0:
                unstable = "above" if (mb > 0) == (lb > la) else "below"
        out.append(
            {
                "sector": _ROD_SECTORS[q.name],
                "ell": _num(q.lam),
                "status": q.status,
                "unstable": unstable,
            }
        )
    return out


def _first_zero(branch, name: str, rising: bool | None = None) -> float | None:
    """ℓ of the first located zero of the test ``name`` (rising: the value turns
    positive along the branch)."""
    for q in branch.specials("zero", name):
        if q.status != "located":
            continue
        i = q.index
        after = branch.tests[name][i + 1] if i + 1 < branch.lam.size else math.nan
        if rising is not None and math.isfinite(after) and (after > 0) != rising:
            continue
        return float(q.lam)
    return None


def _stable_ranges(branch, ell_lo: float, ell_hi: float) -> list[list[float]]:
    """The ℓ intervals of a run (monotone in ℓ) on which every growth rate is negative,
    with the ends at the located zeros."""
    cuts = sorted(
        float(q.lam)
        for q in branch.special
        if q.kind == "zero" and q.name in _ROD_SECTORS and q.status == "located"
    )
    edges = [ell_lo, *[c for c in cuts if ell_lo < c < ell_hi], ell_hi]
    out = []
    lam = branch.lam
    gs, ga = branch.tests["growth_symmetric"], branch.tests["growth_antisymmetric"]
    for a, b in itertools.pairwise(edges):
        mid = np.flatnonzero((lam > a) & (lam < b))
        if mid.size and np.all(gs[mid] < 0) and np.all(ga[mid] < 0):
            if out and out[-1][1] == a:
                out[-1][1] = b
            else:
                out.append([a, b])
    return out


def _branch_points(sym) -> list:
    """The located zeros of the antisymmetric growth rate along the symmetric run past
    which the rate is positive: where the symmetric shape loses stability to a one-tube
    mode (not where it regains it)."""
    rate = sym.tests["growth_antisymmetric"]
    return [
        q
        for q in sym.specials("zero", "growth_antisymmetric")
        if q.status == "located" and rate[q.index + 1] > 0
    ]


def _rod_energy_gap(sym_sys, sym, full_sys, one):
    """E_symmetric − E_one-tube at ℓ by two Newton solves (from the nearest point of each
    run); raises ArithmeticError where one does not converge."""
    from .geometry import Geometry

    def energy(sysr, branch, ell):
        i = int(np.argmin(np.abs(branch.lam - ell)))
        x = sysr.solve_at(branch.x[i], ell)
        if x is None:
            raise ArithmeticError(f"no converged state at ell={ell:.10g}")
        return Geometry(*sysr.unpack(x)[:2]).energy(sysr.problem.c0)

    def gap(ell: float) -> float:
        return energy(sym_sys, sym, ell) - energy(full_sys, one, ell)

    return gap


def rod_boundaries(
    v: float = 0.7,
    n: int = 120,
    *,
    tol: float = 1e-8,
    max_wall: float = 1800.0,
    gauge: Gauge | None = None,
    runs: dict | None = None,
) -> dict:
    """The rod's boundaries at reduced volume ``v`` and N intervals (``vesicle boundaries
    rod``), located on whole branches by the continuation engine (each to
    :data:`vesicle.rod.LOCATE_TOL` in ℓ at the given N; ``ell_energy_crossing`` by Brent's
    method to :data:`XTOL`).

    The symmetric branch is followed in ℓ (pseudo-arclength, through folds) from just
    below the free pole distance (the rod pulling) to :data:`vesicle.rod.ELL_MAX` (or
    :data:`vesicle.rod.ELL_REACH` past the free pole distance, if longer), with
    the growth rates of both mirror sectors at every point; the one-tube branch is
    reached by switching at its branch point along the antisymmetric null vector.

    Returns a dict (floats, strings, lists, None) with
    ``ell_free``
        the zero of the rod force on the symmetric branch: the free shape's pole
        distance, where the rod starts to push;
    ``ell_protrusion``
        the paper's ℓ_c, by :data:`vesicle.rod.PROTRUSION_CRITERION` (stated in
        ``ell_protrusion_criterion``);
    ``ell_branch_point``
        the first zero of the antisymmetric growth rate of the symmetric branch, where the
        symmetric shape loses stability to a one-tube mode;
    ``ell_energy_crossing``
        where the symmetric and the one-tube energies are equal: Brent on E_sym − E_one
        from two Newton solves if they cross on the one-tube branch; if the one-tube
        energy is below the symmetric one on the whole branch followed (a supercritical
        branch point: the difference vanishes quadratically there), the branch point
        (``energy_crossing_method`` says which);
    ``ell_metastable_end``
        subcritical: the fold of the one-tube branch (below it only the symmetric shape
        exists); supercritical: the upper end of the first range above the energy
        crossing on which the symmetric shape is linearly stable again although the
        one-tube shape is lower (None if there is none, or if it reaches the end of the
        run);
    ``branch_point_type``
        ``subcritical`` if the one-tube branch leaves the branch point toward shorter
        rods, ``supercritical`` toward longer ones;
    ``one_tube_max_growth_rate`` (the largest growth rate met on the one-tube run: < 0,
    stable), ``symmetric_stable_ranges``, ``stability_changes`` (symmetric and one-tube
    runs),
    ``special_points`` and the wall time.

    ``runs``, if given, receives the runs the boundaries were read from:
    ``runs["symmetric"] = (system, Branch)`` and, past a branch point,
    ``runs["one_tube"] = (system, Branch)`` (their special points carry the states).
    """
    from . import rod
    from .gauge import POINT_LOAD

    gauge = POINT_LOAD if gauge is None else gauge
    t0 = time.perf_counter()
    sym_sys, free, sym = rod.symmetric_run(v, n, tol=tol, gauge=gauge, max_wall=max_wall)
    if sym.lam.size == 0:
        raise ArithmeticError(f"the symmetric rod branch did not start: {sym.message}")
    if runs is not None:
        runs["symmetric"] = (sym_sys, sym)
    ell_free = _first_zero(sym, "force")
    ell_prot = _first_zero(sym, "protrusion", rising=False)
    bps = _branch_points(sym)
    out = {
        "family": "rod",
        "v": float(v),
        "N": int(n),
        "ell_free": ell_free,
        "free_pole_distance": float(free.geometry.pole_distance),
        "ell_protrusion": ell_prot,
        "ell_protrusion_criterion": rod.PROTRUSION_CRITERION,
        "ell_branch_point": None,
        "ell_energy_crossing": None,
        "energy_crossing_method": None,
        "ell_metastable_end": None,
        "ell_metastable_end_criterion": None,
        "branch_point_type": None,
        "one_tube_fold": None,
        "symmetric_end": _num(sym.lam[-1]),
        "symmetric_end_reason": sym.message,
    }
    hi = float(sym.lam.max())
    lo = ell_free if ell_free is not None else float(sym.lam.min())
    out["symmetric_stable_ranges"] = _stable_ranges(sym, lo, hi)
    changes = {"symmetric": rod_stability_changes(sym), "one_tube": []}
    specials = {"symmetric": [_point_dict(q, sym_sys.reduce) for q in sym.special]}
    if bps:
        bp = bps[0]
        ell_bp = float(bp.lam)
        out["ell_branch_point"] = ell_bp
        remaining = max(max_wall - (time.perf_counter() - t0), 1.0)
        full, one = rod.one_tube_run(
            sym_sys,
            bp,
            amplitude=rod.SWITCH_AMPLITUDE,
            ell_min=lo,
            ell_max=min(hi, ell_bp + ROD_ONE_TUBE_REACH),
            max_wall=remaining,
        )
        if runs is not None:
            runs["one_tube"] = (full, one)
        changes["one_tube"] = rod_stability_changes(one)
        specials["one_tube"] = [_point_dict(q, full.reduce) for q in one.special]
        folds = [float(q.lam) for q in one.specials("fold") if q.status == "located"]
        out["one_tube_fold"] = folds[0] if folds else None
        out["one_tube_end"] = _num(one.lam[-1]) if one.lam.size else None
        out["one_tube_end_reason"] = one.message
        rates = one.tests.get("growth", np.zeros(0))
        rates = rates[np.isfinite(rates)]
        out["one_tube_max_growth_rate"] = _num(rates.max()) if rates.size else None
        if one.lam.size > 1:
            sub = float(one.lam[1]) < ell_bp
            out["branch_point_type"] = "subcritical" if sub else "supercritical"
            gap = _rod_energy_gap(sym_sys, sym, full, one)
            # the first pass of the one-tube branch beyond the branch point
            ells = [float(e) for e in one.lam[1:] if abs(e - ell_bp) > 1e-3]
            values = []
            for e in ells[: min(len(ells), 12)]:
                try:
                    values.append((e, gap(e)))
                except ArithmeticError:
                    continue
            cross = next(
                ((a, b) for (a, ga), (b, gb) in itertools.pairwise(values) if ga * gb < 0.0),
                None,
            )
            if cross is not None:
                a, b = sorted(cross)
                out["ell_energy_crossing"] = float(brentq(gap, a, b, xtol=XTOL))
                out["energy_crossing_method"] = "Brent on E_sym - E_one_tube (Newton solves)"
            elif values and all(g > 0 for _, g in values):
                out["ell_energy_crossing"] = ell_bp
                out["energy_crossing_method"] = (
                    "branch point: the one-tube energy is below the symmetric one at every "
                    "point of the one-tube branch followed (differences "
                    f"{min(g for _, g in values):.3g}..{max(g for _, g in values):.3g})"
                )
            if sub:
                out["ell_metastable_end"] = out["one_tube_fold"]
                out["ell_metastable_end_criterion"] = "fold of the one-tube branch"
            else:
                cross_at = out["ell_energy_crossing"] or ell_bp
                later = [r for r in out["symmetric_stable_ranges"] if r[0] >= cross_at]
                # a range that reaches the end of the run has no located end
                ends = [r[1] for r in later[:1] if r[1] < hi]
                out["ell_metastable_end"] = ends[0] if ends else None
                out["ell_metastable_end_criterion"] = (
                    "upper end of the first range above the energy crossing on which the "
                    "symmetric shape is linearly stable (metastable: the one-tube is lower)"
                )
    out["stability_changes"] = changes
    out["special_points"] = specials
    out["locate_tol"] = rod.LOCATE_TOL
    out["wall_time"] = time.perf_counter() - t0
    return out


def _rod_dataset(branch, sysr, family_init: str, v: float, n: int, extra: dict) -> xr.Dataset:
    """A rod run as a Dataset (:meth:`vesicle.continuation.Branch.to_xarray`, the node
    coordinates instead of the raw unknowns, units and provenance)."""
    from .io import provenance

    ds = branch.to_xarray()
    if "x" in ds:
        ds = ds.drop_vars("x")
    if branch.x is not None and branch.x.size:
        rho, z = zip(*[sysr.unpack(x)[:2] for x in branch.x])
        ds["rho"] = (("point", "node"), np.array(rho))
        ds["z"] = (("point", "node"), np.array(z))
    ds = ds.rename({"lam": "ell"})
    units = {
        "ell": ("length", "rod length (pole separation held by the rod)"),
        "energy": ("energy", "bending energy (Eq. 1), 8 pi kappa"),
        "force_multiplier": ("force", "rod force f = F R0/(4 pi kappa), Lagrange multiplier"),
        "growth_rate_symmetric": ("1/time", "largest growth rate, mirror-symmetric modes"),
        "growth_rate_antisymmetric": ("1/time", "largest growth rate, antisymmetric modes"),
        "growth_rate": ("1/time", "largest growth rate, every mode"),
        "asymmetry": ("1", "mirror asymmetry: rms node-to-mirror-node distance / ell"),
        "protrusion": ("1/length", "min C2 from the pole to its lobe's widest parallel"),
        "pole_distance": ("length", "distance between the poles"),
    }
    for k, (u, ln) in units.items():
        if k in ds:
            ds[k].attrs.update(units=u, long_name=ln)
    ds.attrs.update(provenance(family="rod", init=family_init, v=float(v), N=int(n), **extra))
    return ds


def rod_branch_report(
    v: float,
    init: str = "symmetric",
    n: int = 120,
    *,
    tol: float = 1e-8,
    gauge: Gauge | None = None,
    max_wall: float = 1800.0,
) -> tuple[dict, xr.Dataset]:
    """The special points along one whole rod branch (``vesicle branch rod``):
    ``symmetric`` (the continuation in ℓ from just below the free shape) or ``asymmetric``
    (the one-tube branch, switched onto at the symmetric branch point and followed to
    :data:`vesicle.rod.ELL_MAX`).  Returns (report, the branch as a Dataset)."""
    from . import rod
    from .errors import check_choice
    from .gauge import POINT_LOAD

    check_choice("init", init, rod.BRANCH_INITS)
    gauge = POINT_LOAD if gauge is None else gauge
    t0 = time.perf_counter()
    sym_sys, free, sym = rod.symmetric_run(v, n, tol=tol, gauge=gauge, max_wall=max_wall)
    sysr, branch = sym_sys, sym
    if init == "asymmetric":
        bps = _branch_points(sym)
        if not bps:
            raise ArithmeticError("no branch point on the symmetric branch: no one-tube branch")
        remaining = max(max_wall - (time.perf_counter() - t0), 1.0)
        sysr, branch = rod.one_tube_run(
            sym_sys,
            bps[0],
            amplitude=rod.SWITCH_AMPLITUDE,
            ell_min=float(free.geometry.pole_distance),
            ell_max=float(sym.lam.max()),
            max_wall=remaining,
        )
    wall = time.perf_counter() - t0
    report = {
        "family": "rod",
        "v": float(v),
        "init": init,
        "N": int(n),
        "free_pole_distance": float(free.geometry.pole_distance),
        "points": int(branch.lam.size),
        "ell_range": [_num(branch.lam.min()), _num(branch.lam.max())] if branch.lam.size else None,
        "end": _num(branch.lam[-1]) if branch.lam.size else None,
        "end_reason": branch.message,
        "folds": [float(q.lam) for q in branch.specials("fold")],
        "force_zero": _first_zero(branch, "force"),
        "protrusion": _first_zero(branch, "protrusion", rising=False),
        "special_points": [_point_dict(q, sysr.reduce) for q in branch.special],
        "stability_changes": rod_stability_changes(branch),
        "wall_time": wall,
    }
    ds = _rod_dataset(branch, sysr, init, v, n, {"wall_time_total": wall, "status": branch.status})
    return report, ds
