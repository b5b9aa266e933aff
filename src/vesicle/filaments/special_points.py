r"""The special points of the rod's and the ring's branches: each defined once, here.

Every special point of a phase diagram has one stated criterion in this module.  Those
that need solves (the energy crossings) are located while the branches are computed
(:mod:`vesicle.filaments.rod.branches`, :mod:`vesicle.filaments.ring.branches`) by the functions
``*_energy_crossing`` below and stored in the branch file; all of them are then read from
a branch file by :func:`rod_points` and :func:`ring_points`, which the grid datasets, the
boundary datasets, the figures and the command line (``vesicle boundaries``) call.  The
zeros of test functions and the folds are located by the continuation engine
(:mod:`vesicle.numerics.continuation`, Illinois iteration to the run's ``locate_tol``).

Rod (Sec. 3), on the symmetric branch S and the one-tube branch T switched onto at S's
branch point:

``ell_free``
    the zero of the rod force on S: the free shape's pole distance, where the rod starts
    to push;
``ell_protrusion``
    the paper's critical length ℓ_c: :data:`vesicle.filaments.rod.PROTRUSION_CRITERION`;
``ell_branch_point``
    the first zero of S's antisymmetric growth rate past which it is positive: the
    symmetric shape loses stability to a one-tube mode (a symmetry-breaking branch point);
``ell_energy_crossing``
    where E_S = E_T: Brent's method on E_S − E_T from two Newton solves, one on each
    branch (:func:`rod_energy_crossing`); where E_T is below E_S at every point of T's
    first pass (a supercritical branch point, where the difference vanishes
    quadratically), the branch point itself;
``ell_metastable_end``
    subcritical branch point (T leaves it toward shorter rods): T's fold, below which
    only the symmetric shape exists; supercritical: the upper end of the first range
    above the energy crossing on which S is linearly stable again (metastable, T lower);
``ell_force_max`` (at fixed pressure, Fig. 1)
    the zero of the slope of the rod force multiplier along S at which it falls through
    zero (the force's maximum), with ``force_max`` the converged force 2 dG/dℓ there.

Ring (Sec. 4), on the prolate and oblate branches P and O, each followed from its
force-free shape through its folds; "first pass" is the part between the first fold on
each side of the force-free shape (segment 0):

``r_c``
    where E_P = E_O on the first passes: Brent's method on E_P − E_O from two Newton
    solves (:func:`ring_energy_crossing`), the first-order transition;
``*_fold``
    the first fold on each side of the force-free shape;
``*_force_zero``
    the first zero of the ring force past the force-free shape (an energy maximum along
    the branch, where a ring that can only push, or only pull, lets go);
stability changes
    the zeros of the largest growth rate of each mirror sector along a branch, each with
    the side (``above``/``below``) on which the sector is unstable, or ``past the fold``
    for a zero at a fold: in the antisymmetric sector a symmetry-breaking branch point,
    in the symmetric sector a fold.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import xarray as xr
from scipy.optimize import brentq

from vesicle.filaments.branch_file import select

__all__ = [
    "XTOL",
    "rod_energy_crossing",
    "rod_points",
    "rod_stability_changes",
    "sign_change",
]

#: tolerance in the parameter of the root finding of an energy crossing
XTOL = 1e-10

#: the rod's growth-rate test functions and their sectors
ROD_SECTORS = {
    "growth_symmetric": "symmetric",
    "growth_antisymmetric": "antisymmetric",
    "growth": "all",
}

#: how many steps of the one-tube branch past its branch point are searched for the sign
#: change of E_S − E_T
CROSSING_STEPS = 12


def _num(x) -> float | None:
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def sign_change(x: np.ndarray, y: np.ndarray, rising: bool | None = None) -> float:
    """The first zero of y(x) between consecutive finite values, by linear interpolation
    (``rising``: only where y turns positive; False: only where it turns negative); NaN if
    there is none."""
    for i in range(len(x) - 1):
        a, b = float(y[i]), float(y[i + 1])
        if not (math.isfinite(a) and math.isfinite(b)) or a * b > 0 or a == b:
            continue
        if rising is True and not a < 0.0 <= b:
            continue
        if rising is False and not a > 0.0 >= b:
            continue
        if a * b < 0 or b == 0.0:
            return float(x[i] - a * (x[i + 1] - x[i]) / (b - a))
    return math.nan


# --------------------------------------------------------------------------- rod


def rod_energy_crossing(sym_sys, sym, full_sys, one, ell_bp: float) -> dict:
    """``ell_energy_crossing`` (module docstring) on the engine runs ``sym`` (on
    ``sym_sys``) and ``one`` (on ``full_sys``): E_S − E_T at the first
    :data:`CROSSING_STEPS` steps of T past the branch point, each from two Newton solves at
    that ℓ (from the nearest point of each run); Brent's method to :data:`XTOL` on the
    first sign change.  Returns {``ell``, ``method``, ``x_symmetric``, ``x_one_tube``}
    (the two states at the crossing; None for a crossing at the branch point)."""
    from vesicle.model.geometry import Geometry

    none = {"ell": None, "method": None, "x_symmetric": None, "x_one_tube": None}
    if one.lam.size < 2:
        return none
    states: dict[float, tuple] = {}

    def solved(sysr, branch, ell):
        i = int(np.argmin(np.abs(branch.lam - ell)))
        x = sysr.solve_at(branch.x[i], ell)
        if x is None:
            raise ArithmeticError(f"no converged state at ell={ell:.10g}")
        return x, Geometry(*sysr.unpack(x)[:2]).energy(sysr.problem.c0)

    def gap(ell: float) -> float:
        xs, es = solved(sym_sys, sym, ell)
        xo, eo = solved(full_sys, one, ell)
        states[ell] = (xs, xo)
        return es - eo

    ells = [float(e) for e in one.lam[1:] if abs(e - ell_bp) > 1e-3][:CROSSING_STEPS]
    values = []
    for e in ells:
        try:
            values.append((e, gap(e)))
        except ArithmeticError:
            continue
    cross = next(((a, b) for (a, ga), (b, gb) in itertools.pairwise(values) if ga * gb < 0.0), None)
    if cross is not None:
        a, b = sorted(cross)
        ell = float(brentq(gap, a, b, xtol=XTOL))
        if ell not in states:
            gap(ell)
        xs, xo = states[ell]
        method = "Brent on E_sym - E_one_tube (Newton solves)"
        return {"ell": ell, "method": method, "x_symmetric": xs, "x_one_tube": xo}
    if values and all(g > 0 for _, g in values):
        lo, hi = min(g for _, g in values), max(g for _, g in values)
        method = (
            "branch point: the one-tube energy is below the symmetric one at every point of "
            f"the one-tube branch followed (differences {lo:.3g}..{hi:.3g})"
        )
        return {**none, "ell": float(ell_bp), "method": method}
    return none


def _steps(ds: xr.Dataset, source: str) -> np.ndarray:
    return select(ds, source, ("step", "bound"))


def _after(ds: xr.Dataset, steps: np.ndarray, i: int) -> int | None:
    """The first step of ``steps`` past the stored state i along the run."""
    s = ds["arclength"].values
    later = steps[s[steps] > s[i]]
    return int(later[0]) if later.size else None


def _before(ds: xr.Dataset, steps: np.ndarray, i: int) -> int | None:
    s = ds["arclength"].values
    earlier = steps[s[steps] < s[i]]
    return int(earlier[-1]) if earlier.size else None


def _zeros(ds: xr.Dataset, source: str, name: str, located: bool = True) -> np.ndarray:
    idx = select(ds, source, "zero", name)
    if located:
        idx = idx[ds["locate_status"].values[idx].astype(str) == "located"]
    return idx


def _first_zero(ds, source: str, name: str, rising: bool | None = None) -> float | None:
    """The parameter of the first located zero of the test ``name`` on ``source``
    (``rising``: the test turns positive past it along the run; False: negative)."""
    par = ds.attrs["parameter"]
    steps = _steps(ds, source)
    for i in _zeros(ds, source, name):
        if rising is not None:
            j = _after(ds, steps, i)
            after = float(ds[f"test_{name}"].values[j]) if j is not None else math.nan
            if math.isfinite(after) and (after > 0) != rising:
                continue
        return float(ds[par].values[i])
    return None


def rod_stability_changes(ds: xr.Dataset, source: str) -> list[dict]:
    """The zeros of the largest growth rate of each mirror sector along the run
    ``source`` of a rod branch file, each with the side of ℓ (``above``/``below``) on
    which the sector is unstable."""
    out = []
    steps = _steps(ds, source)
    ell = ds["ell"].values
    for i in select(ds, source, "zero"):
        name = str(ds["name"].values[i])
        if name not in ROD_SECTORS:
            continue
        a, b = _before(ds, steps, i), _after(ds, steps, i)
        unstable = None
        if a is not None and b is not None:
            la, lb = float(ell[a]), float(ell[b])
            ma = float(ds[f"test_{name}"].values[a])
            mb = float(ds[f"test_{name}"].values[b])
            if la != lb and ma * mb < 0:
                unstable = "above" if (mb > 0) == (lb > la) else "below"
        out.append(
            {
                "sector": ROD_SECTORS[name],
                "ell": _num(ell[i]),
                "status": str(ds["locate_status"].values[i]),
                "unstable": unstable,
            }
        )
    return out


def _stable_ranges(ds: xr.Dataset, lo: float, hi: float) -> list[list[float]]:
    """The ℓ intervals of the symmetric run on which every growth rate is negative, with
    the ends at the located zeros of the growth rates."""
    cuts = sorted(
        float(ds["ell"].values[i])
        for name in ("growth_symmetric", "growth_antisymmetric")
        for i in _zeros(ds, "symmetric", name)
    )
    edges = [lo, *[c for c in cuts if lo < c < hi], hi]
    steps = _steps(ds, "symmetric")
    lam = ds["ell"].values[steps]
    gs = ds["test_growth_symmetric"].values[steps]
    ga = ds["test_growth_antisymmetric"].values[steps]
    out: list[list[float]] = []
    for a, b in itertools.pairwise(edges):
        mid = np.flatnonzero((lam > a) & (lam < b))
        if mid.size and np.all(gs[mid] < 0) and np.all(ga[mid] < 0):
            if out and out[-1][1] == a:
                out[-1][1] = b
            else:
                out.append([a, b])
    return out


def _point_row(ds: xr.Dataset, i: int) -> dict:
    """A stored special point as a JSON row."""
    par = ds.attrs["parameter"]

    def value(key):
        return _num(ds[key].values[i]) if key in ds else None

    return {
        "kind": str(ds["kind"].values[i]),
        "name": str(ds["name"].values[i]) or None,
        "status": str(ds["locate_status"].values[i]),
        par: value(par),
        "energy": value("energy"),
        "force_multiplier": value("force_multiplier"),
        "growth_rate_symmetric": value("growth_rate_symmetric"),
        "growth_rate_antisymmetric": value("growth_rate_antisymmetric"),
        "growth_rate": value("growth_rate"),
    }


def _specials(ds: xr.Dataset, source: str) -> list[dict]:
    kinds = ("fold", "zero", "branch_point", "crossing")
    return [_point_row(ds, i) for i in select(ds, source, kinds)]


def rod_points(ds: xr.Dataset) -> dict:
    """The special points of a rod branch file (module docstring), as the JSON-ready dict
    ``vesicle boundaries rod`` prints: ``ell_free``, ``free_pole_distance``,
    ``ell_protrusion`` (with its criterion), ``ell_branch_point``,
    ``ell_energy_crossing`` (with ``energy_crossing_method``), ``ell_metastable_end``
    (with its criterion), ``branch_point_type``, ``one_tube_fold``, the ends of the runs,
    ``symmetric_stable_ranges``, ``one_tube_max_growth_rate``, ``stability_changes`` and
    ``special_points`` of both runs; at fixed pressure also ``ell_force_max``,
    ``force_max`` and ``force_multiplier_max``."""
    a = ds.attrs
    sym = _steps(ds, "symmetric")
    ell = ds["ell"].values
    ell_free = _first_zero(ds, "symmetric", "force")
    ell_bp = _first_zero(ds, "symmetric", "growth_antisymmetric", rising=True)
    out = {
        "family": "rod",
        "v": _num(a.get("v")),
        "pressure": _num(a.get("pressure")),
        "N": int(a["N"]),
        "c0": _num(a.get("c0", 0.0)),
        "ell_free": ell_free,
        "free_pole_distance": _num(a["free_pole_distance"]),
        "ell_protrusion": _first_zero(ds, "symmetric", "protrusion", rising=False),
        "ell_protrusion_criterion": str(a.get("protrusion_criterion", "")),
        "ell_branch_point": ell_bp,
        "ell_energy_crossing": None,
        "energy_crossing_method": None,
        "ell_metastable_end": None,
        "ell_metastable_end_criterion": None,
        "branch_point_type": None,
        "one_tube_fold": None,
        "symmetric_end": _num(a.get("symmetric_end")),
        "symmetric_end_reason": str(a.get("symmetric_end_reason", "")),
    }
    hi = float(np.max(ell[sym])) if sym.size else math.nan
    lo = ell_free if ell_free is not None else (float(np.min(ell[sym])) if sym.size else math.nan)
    out["symmetric_stable_ranges"] = _stable_ranges(ds, lo, hi) if sym.size else []
    changes = {"symmetric": rod_stability_changes(ds, "symmetric"), "one_tube": []}
    specials = {"symmetric": _specials(ds, "symmetric")}
    if a.get("pressure") is not None:
        out.update(_force_maximum(ds))
    one = _steps(ds, "one_tube")
    if ell_bp is not None and one.size:
        changes["one_tube"] = rod_stability_changes(ds, "one_tube")
        specials["one_tube"] = _specials(ds, "one_tube")
        folds = [
            float(ell[i])
            for i in select(ds, "one_tube", "fold")
            if str(ds["locate_status"].values[i]) == "located"
        ]
        out["one_tube_fold"] = folds[0] if folds else None
        out["one_tube_end"] = _num(a.get("one_tube_end"))
        out["one_tube_end_reason"] = str(a.get("one_tube_end_reason", ""))
        if "test_growth" in ds:
            rates = ds["test_growth"].values[one]
            rates = rates[np.isfinite(rates)]
            out["one_tube_max_growth_rate"] = _num(rates.max()) if rates.size else None
        if one.size > 1:
            sub = float(ell[one[1]]) < ell_bp
            out["branch_point_type"] = "subcritical" if sub else "supercritical"
            crossing = select(ds, "symmetric", "crossing")
            if crossing.size:
                out["ell_energy_crossing"] = float(ell[crossing[0]])
            elif a.get("energy_crossing_at") is not None:
                out["ell_energy_crossing"] = float(a["energy_crossing_at"])
            out["energy_crossing_method"] = str(a.get("energy_crossing_method", "")) or None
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
    out["locate_tol"] = _num(a.get("locate_tol"))
    out["wall_time"] = _num(a.get("wall_time_total"))
    return out


def _force_maximum(ds: xr.Dataset) -> dict:
    """``ell_force_max``, ``force_max`` (the converged force 2 dG/dℓ there) and
    ``force_multiplier_max`` of a run at fixed pressure (module docstring)."""
    out = {"ell_force_max": None, "force_max": None, "force_multiplier_max": None}
    steps = _steps(ds, "symmetric")
    for i in _zeros(ds, "symmetric", "force_slope"):
        b = _after(ds, steps, i)
        if b is not None and float(ds["test_force_slope"].values[b]) < 0.0:
            out["ell_force_max"] = float(ds["ell"].values[i])
            out["force_max"] = _num(ds["force"].values[i])
            out["force_multiplier_max"] = _num(ds["force_multiplier"].values[i])
            break
    return out


# --------------------------------------------------------------------------- ring


def _first_pass(sides) -> tuple[np.ndarray, np.ndarray]:
    """(r, x) of the steps of a branch's first pass (segment 0 of both sides, the
    force-free shape once), sorted in r."""
    rs, xs = [], []
    for k, side in enumerate(sides):
        sel = np.flatnonzero(side.folds == 0)
        if k:
            sel = sel[1:]  # the force-free shape is the first point of both sides
        rs.append(side.r[sel])
        xs.append(side.x[sel])
    r = np.concatenate(rs)
    x = np.concatenate(xs)
    order = np.argsort(r)
    return r[order], x[order]


def ring_energy_crossing(sys_p, sides_p, sys_o, sides_o, xtol: float = XTOL) -> dict:
    """``r_c`` (module docstring) on the sides of the prolate and oblate branches
    (:func:`vesicle.filaments.ring.branch_runs._follow` runs): the sign change of E_P − E_O
    interpolated between the steps of the two first passes brackets r_c, then Brent's method on the
    difference of two Newton solves at fixed r (each from the state interpolated between
    the two steps of its first pass around r) finds it to ``xtol``.  Returns {``r_c``,
    ``energy``, ``bracket``, ``evaluations``, ``x_prolate``, ``x_oblate``} (``r_c`` None,
    with a ``note``, where the first passes do not cross)."""
    from vesicle.model.geometry import Geometry

    rp, xp = _first_pass(sides_p)
    ro, xo = _first_pass(sides_o)
    none = {"r_c": None, "energy": None, "bracket": None, "evaluations": 0}
    none.update(x_prolate=None, x_oblate=None)
    if rp.size < 2 or ro.size < 2:
        return none

    def energies(sysr, x):
        return Geometry(*sysr.unpack(x)[:2]).energy(sysr.problem.c0)

    ep = np.array([energies(sys_p, x) for x in xp])
    eo = np.array([energies(sys_o, x) for x in xo])
    lo, hi = max(rp[0], ro[0]), min(rp[-1], ro[-1])
    grid = np.unique(np.concatenate((rp, ro)))
    grid = grid[(grid >= lo) & (grid <= hi)]
    if grid.size < 2:
        return none
    d = np.interp(grid, rp, ep) - np.interp(grid, ro, eo)
    k = next((i for i in range(grid.size - 1) if d[i] < 0.0 <= d[i + 1]), None)
    if k is None:
        lower = "prolate" if d[0] < 0 else "oblate"
        return {
            **none,
            "note": f"no crossing on [{lo:.6g}, {hi:.6g}], where both first passes exist: "
            f"the {lower} is lower at its start",
        }
    count = 0
    states: dict[float, tuple] = {}

    def solved(sysr, r_s, x_s, r):
        j = int(np.clip(np.searchsorted(r_s, r), 1, r_s.size - 1))
        theta = (r - r_s[j - 1]) / (r_s[j] - r_s[j - 1])
        x = sysr.solve_at((1 - theta) * x_s[j - 1] + theta * x_s[j], r)
        if x is None:
            raise ArithmeticError(f"no converged state at r={r:.10g}")
        return x

    def gap(r: float) -> float:
        nonlocal count
        count += 1
        x1 = solved(sys_p, rp, xp, r)
        x2 = solved(sys_o, ro, xo, r)
        states[r] = (x1, x2, energies(sys_p, x1), energies(sys_o, x2))
        return states[r][2] - states[r][3]

    a, b = float(grid[k]), float(grid[k + 1])
    ga, gb = gap(a), gap(b)
    # the interpolated sign change brackets the root unless it lies within the
    # interpolation error of a point: then widen by one point on each side
    i, j = k, k + 1
    while ga * gb > 0 and (i > 0 or j < grid.size - 1):
        i, j = max(i - 1, 0), min(j + 1, grid.size - 1)
        a, b = float(grid[i]), float(grid[j])
        ga, gb = gap(a), gap(b)
    if ga * gb > 0:
        return {**none, "evaluations": count}
    r_c = float(brentq(gap, a, b, xtol=xtol, rtol=4 * np.finfo(float).eps))
    if r_c not in states:
        gap(r_c)
    x1, x2, e1, e2 = states[r_c]
    return {
        "r_c": r_c,
        "energy": float(0.5 * (e1 + e2)),
        "bracket": [a, b],
        "evaluations": count,
        "x_prolate": x1,
        "x_oblate": x2,
    }


#: the ring's growth-rate test functions and their sectors
RING_SECTORS = {"growth_symmetric": "symmetric", "growth_antisymmetric": "antisymmetric"}

#: a zero of a growth rate this close in r to a fold is at the fold
_AT_FOLD = 1e-6

#: a shape whose poles are closer than this (R0) when the branch ends has them in contact
POLE_CONTACT = 1e-2


def _ring_steps(ds: xr.Dataset, source: str) -> np.ndarray:
    return select(ds, source, ("free", "step", "bound"))


def ring_stability_changes(ds: xr.Dataset, source: str) -> list[dict]:
    """The zeros of the largest growth rate of each mirror sector along the ring branch
    ``source``, each with the side of r (``above``/``below``) on which the sector is
    unstable, or ``past the fold`` for a zero at a fold."""
    out = []
    r = ds["r"].values
    s = ds["arclength"].values
    folds = r[select(ds, source, "fold")]
    steps = _ring_steps(ds, source)
    for i in select(ds, source, "zero"):
        name = str(ds["name"].values[i])
        if name not in RING_SECTORS:
            continue
        key = f"growth_rate_{RING_SECTORS[name]}"
        r0, s0 = float(r[i]), float(s[i])
        before, after = steps[s[steps] < s0], steps[s[steps] > s0]
        unstable = None
        if np.any(np.abs(folds - r0) < _AT_FOLD):
            unstable = "past the fold"
        elif before.size and after.size:
            a, b = int(before[-1]), int(after[0])
            ra, rb = float(r[a]), float(r[b])
            ma, mb = float(ds[key].values[a]), float(ds[key].values[b])
            if (ra - r0) * (rb - r0) > 0:  # both on one side in r: the zero is at a fold
                unstable = "past the fold"
            elif math.isfinite(ma) and math.isfinite(mb) and ra != rb:
                unstable = "above" if (mb - ma) * (rb - ra) > 0 else "below"
        out.append(
            {
                "sector": RING_SECTORS[name],
                "r": _num(r0),
                "segment": int(ds["segment"].values[i]),
                "side": "upper" if s0 > 0 else "lower",
                "unstable": unstable,
                "status": str(ds["locate_status"].values[i]),
            }
        )
    return out


def _ring_first(ds: xr.Dataset, source: str, kind: str, side: str, name=None) -> float | None:
    """r of the special point of ``kind`` (and test ``name``) on the first pass of
    ``source`` nearest to the force-free shape on ``side``."""
    best = None
    for i in select(ds, source, kind, name):
        if int(ds["segment"].values[i]):
            continue
        s = float(ds["arclength"].values[i])
        if s == 0 or (s > 0) != (side == "upper"):
            continue
        if best is None or abs(s) < abs(best[0]):
            best = (s, float(ds["r"].values[i]))
    return None if best is None else best[1]


def _ring_end(ds: xr.Dataset, source: str, side: str) -> tuple[float | None, str]:
    """Where one side of a ring branch ends and why (``pole contact`` when the poles
    meet)."""
    r = _num(ds.attrs.get(f"{source}_{side}_end_r"))
    reason = str(ds.attrs.get(f"{source}_{side}_end_reason", ""))
    steps = _ring_steps(ds, source)
    s = ds["arclength"].values[steps]
    far = steps[np.argmin(s)] if side == "lower" else steps[np.argmax(s)]
    pd = float(ds["pole_distance"].values[far])
    contact = "self-intersection" in reason or "poles in contact" in reason
    if contact and math.isfinite(pd) and pd < POLE_CONTACT:
        reason = f"pole contact (pole distance {pd:.3g} at the last point; {reason})"
    return r, reason


def _ring_specials(ds: xr.Dataset, source: str) -> list[dict]:
    out = []
    for i in select(ds, source, ("fold", "zero", "branch_point", "crossing")):
        s = float(ds["arclength"].values[i])
        out.append(
            {
                "kind": str(ds["kind"].values[i]),
                "name": str(ds["name"].values[i]) or None,
                "status": str(ds["locate_status"].values[i]),
                "r": _num(ds["r"].values[i]),
                "segment": int(ds["segment"].values[i]),
                "side": "upper" if s > 0 else "lower" if s < 0 else "start",
                "energy": _num(ds["energy"].values[i]),
                "force": _num(ds["force"].values[i]),
                "growth_rate_symmetric": _num(ds["growth_rate_symmetric"].values[i]),
                "growth_rate_antisymmetric": _num(ds["growth_rate_antisymmetric"].values[i]),
            }
        )
    return out


def ring_model_of(ds: xr.Dataset) -> str:
    """The ring model a ring branch file was computed with (:mod:`vesicle.model.ring_models`;
    a file without the attribute is the default model's, the paper's scheme)."""
    from vesicle.model.ring_models import DEFAULT

    return str(ds.attrs.get("ring_model", DEFAULT))


def ring_branch_points(ds: xr.Dataset, source: str) -> dict:
    """The special points along one whole ring branch (``vesicle branch ring``): the
    force-free shape, both ends with their reasons, the folds and force zeros nearest to
    the force-free shape on each side, every located special point and the stability
    changes."""
    lower_r, lower_reason = _ring_end(ds, source, "lower")
    upper_r, upper_reason = _ring_end(ds, source, "upper")
    steps = _ring_steps(ds, source)
    r = ds["r"].values[steps]
    return {
        "family": "ring",
        "v": _num(ds.attrs["v"]),
        "c0": _num(ds.attrs.get("c0", 0.0)),
        "ring_model": ring_model_of(ds),
        "init": source,
        "N": int(ds.attrs["N"]),
        "free_r": _num(ds.attrs.get(f"{source}_free_equator_radius")),
        "free_energy": _num(ds.attrs.get(f"{source}_free_energy")),
        "points": int(steps.size),
        "r_range": [_num(r.min()), _num(r.max())] if r.size else None,
        "lower_end": lower_r,
        "lower_end_reason": lower_reason,
        "upper_end": upper_r,
        "upper_end_reason": upper_reason,
        "upper_fold": _ring_first(ds, source, "fold", "upper"),
        "lower_fold": _ring_first(ds, source, "fold", "lower"),
        "upper_force_zero": _ring_first(ds, source, "zero", "upper", "force"),
        "lower_force_zero": _ring_first(ds, source, "zero", "lower", "force"),
        "special_points": _ring_specials(ds, source),
        "stability_changes": ring_stability_changes(ds, source),
        "wall_time": _num(ds.attrs.get(f"{source}_wall_time")),
    }


def ring_points(ds: xr.Dataset) -> dict:
    """The boundaries of the ring's phase diagram at the v of a ring branch file (module
    docstring), as the JSON-ready dict ``vesicle boundaries ring`` prints: ``r_c`` (and
    ``energy_at_r_c``), ``prolate_fold``, ``prolate_force_zero``, ``oblate_fold`` (None if
    the lower side of the oblate ends otherwise), ``oblate_end`` and ``oblate_end_reason``
    (where and why its first pass ends toward small r: its fold, or e.g. pole contact),
    ``oblate_force_zero``, the free radii, the other ends of the two first passes,
    ``stability_changes`` per branch and, if the file holds them, ``asymmetric``: per
    branch the special points of the asymmetric branches that leave it
    (:func:`vesicle.filaments.ring.asymmetric_file.asymmetric_points`)."""
    a = ds.attrs
    cross = select(ds, "prolate", "crossing")
    r_c = float(ds["r"].values[cross[0]]) if cross.size else None
    e_c = None
    if cross.size:
        other = select(ds, "oblate", "crossing")
        e = [float(ds["energy"].values[cross[0]])]
        e += [float(ds["energy"].values[other[0]])] if other.size else []
        e_c = float(np.mean(e))
    out = {
        "family": "ring",
        "v": _num(a["v"]),
        "c0": _num(a.get("c0", 0.0)),
        "ring_model": ring_model_of(ds),
        "N": int(a["N"]),
        "r_c": r_c,
        "energy_at_r_c": e_c,
    }
    if a.get("r_c_note"):
        out["r_c_note"] = str(a["r_c_note"])
    present = [s for s in ("prolate", "oblate") if f"{s}_free_equator_radius" in a]
    oblate_fold = _ring_first(ds, "oblate", "fold", "lower") if "oblate" in present else None
    if oblate_fold is not None:
        oblate_end, oblate_reason = oblate_fold, "fold"
    elif "oblate" in present:
        oblate_end, oblate_reason = _ring_end(ds, "oblate", "lower")
    else:
        oblate_end, oblate_reason = None, str(a.get("oblate_message", ""))
    prolate_fold = _ring_first(ds, "prolate", "fold", "upper") if "prolate" in present else None
    if "prolate" in present:
        p_up = (
            (prolate_fold, "fold")
            if prolate_fold is not None
            else _ring_end(ds, "prolate", "upper")
        )
        p_low = _ring_end(ds, "prolate", "lower")
    else:
        p_up = p_low = (None, str(a.get("prolate_message", "")))
    o_up = _ring_end(ds, "oblate", "upper") if "oblate" in present else (None, oblate_reason)
    out.update(
        prolate_fold=prolate_fold,
        prolate_force_zero=(
            _ring_first(ds, "prolate", "zero", "upper", "force") if "prolate" in present else None
        ),
        oblate_fold=oblate_fold,
        oblate_end=oblate_end,
        oblate_end_reason=oblate_reason,
        oblate_force_zero=(
            _ring_first(ds, "oblate", "zero", "lower", "force") if "oblate" in present else None
        ),
        prolate_free_r=_num(a.get("prolate_free_equator_radius")),
        oblate_free_r=_num(a.get("oblate_free_equator_radius")),
        prolate_upper_end=p_up[0],
        prolate_upper_end_reason=p_up[1],
        prolate_lower_end=p_low[0],
        prolate_lower_end_reason=p_low[1],
        oblate_upper_end=o_up[0],
        oblate_upper_end_reason=o_up[1],
        stability_changes={s: ring_stability_changes(ds, s) for s in present},
        locate_tol=_num(a.get("locate_tol")),
        r_c_xtol=XTOL,
    )
    if "asymmetric_branches" in a:
        from vesicle.filaments.ring.asymmetric_file import asymmetric_points

        out["asymmetric"] = {s: asymmetric_points(ds, s) for s in present}
    return out


def rod_branch_points(ds: xr.Dataset, source: str, init: str | None = None) -> dict:
    """The special points along one rod run of a branch file (``vesicle branch rod``):
    its range, end and reason, folds, force zero, protrusion, every located special point
    and the stability changes."""
    steps = _steps(ds, source)
    ell = ds["ell"].values[steps]
    end_key = "symmetric" if source == "symmetric" else "one_tube"
    folds = [float(ds["ell"].values[i]) for i in select(ds, source, "fold")]
    return {
        "family": "rod",
        "v": _num(ds.attrs.get("v")),
        "c0": _num(ds.attrs.get("c0", 0.0)),
        "init": init or source,
        "N": int(ds.attrs["N"]),
        "free_pole_distance": _num(ds.attrs["free_pole_distance"]),
        "points": int(steps.size),
        "ell_range": [_num(ell.min()), _num(ell.max())] if ell.size else None,
        "end": _num(ell[-1]) if ell.size else None,
        "end_reason": str(ds.attrs.get(f"{end_key}_end_reason", "")),
        "folds": folds,
        "force_zero": _first_zero(ds, source, "force"),
        "protrusion": _first_zero(ds, source, "protrusion", rising=False),
        "special_points": _specials(ds, source),
        "stability_changes": rod_stability_changes(ds, source),
        "wall_time": _num(ds.attrs.get("wall_time_total")),
    }
