"""The numbers of docs/ring.md: the ring filament of Sec. 4 at N = 60, 120, 240.

For each N: the force-free prolate and oblate at v = 0.7; the ring's branch file at
v = 0.7 (:func:`vesicle.filaments.ring.branches.compute`, the ring radii 0.02..1.30 (step 0.02)
plus radii close to the geometric upper limit as targets) and the first passes of both
branches at those radii (:func:`vesicle.filaments.ring.branches.grid`), with the crossing radius
r_c, the ends of the branches (fold, loss of stability, zero of the force) and the
largest radius reached as located on the branch file
(:func:`vesicle.filaments.special_points.ring_points`), the force extrema and the agreement of the
three force measures on the grid; the closing ring at v = 0.7 and 0.65 (two almost
spherical halves, E → 2 E_free(√2 v)); the ring that cannot close at v = 0.8 (it stops
at r_min, two joined caps).  Prints Markdown tables; ``--json`` also stores every number.

    python bench/ring_convergence.py [--n 60 120 240] [--json ring.json]
    python bench/ring_convergence.py --from-json ring.json      # the tables only

The special points are located by the continuation engine at the package's defaults
(folds and zeros to :data:`vesicle.filaments.ring.LOCATE_TOL` in r, r_c to
:data:`vesicle.filaments.special_points.XTOL`), as ``vesicle boundaries ring`` locates them.  2
dE/dr
is given two ways: by three-point differences of E over the grid states of a first pass
and its force-free shape (docs/ring.md), and as stored for each state (``force_energy``,
from the branch's tangent).
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from vesicle.filaments import ring, special_points
from vesicle.filaments.branch_file import select
from vesicle.filaments.ring import branches as ring_branches
from vesicle.filaments.ring import free_shape, linear_stability
from vesicle.model.datasets import status_code
from vesicle.model.limits import ring_limits, two_caps

V = 0.7
GRID = np.round(np.arange(0.02, 1.3001, 0.02), 10)
NEAR_RMAX = [1.305, 1.31, 1.315, 1.3175, 1.318, 1.3185]
CONVERGED = 0


def _ok(ds, code):
    return (ds["status"].values == CONVERGED) & (ds["branch"].values == code)


def _num(x) -> float:
    return math.nan if x is None else float(x)


def _extremum(r, f, kind):
    """Location and value of the max (kind=+1) or min (−1) of f(r): parabola through the
    extreme grid point and its neighbours."""
    j = int(np.nanargmax(kind * f))
    if j == 0 or j == len(f) - 1:
        return float(r[j]), float(f[j])
    x, y = r[j - 1 : j + 2], f[j - 1 : j + 2]
    c = np.polyfit(x, y, 2)
    xm = -c[1] / (2 * c[0])
    return float(xm), float(np.polyval(c, xm))


def _half_reduced_volume(rho, z):
    """Reduced volume of the upper half of a mirror-symmetric contour, cut at the ring."""
    m = (len(rho) - 1) // 2
    r, h = rho[m:], z[m:]
    mid = 0.5 * (r[1:] + r[:-1])
    area = 2 * math.pi * np.sum(mid * np.hypot(np.diff(r), np.diff(h)))
    vol = math.pi * np.sum(0.5 * (r[1:] ** 2 + r[:-1] ** 2) * np.diff(h))
    return vol / (4 * math.pi / 3 * (area / (4 * math.pi)) ** 1.5)


def grid_force_energy(r: np.ndarray, energy: np.ndarray) -> np.ndarray:
    """f = 2 dE/dr over the states of one first pass at the radii r (docs/ring.md, "Three
    forces"): three-point (second-order) differences on the non-uniform grid, centred
    inside and one-sided at the ends; NaN for a lone point, first order for a pair."""
    order = np.argsort(r)
    x, y = np.asarray(r, float)[order], np.asarray(energy, float)[order]
    d = np.full(x.size, np.nan)
    if x.size == 2:
        d[:] = (y[1] - y[0]) / (x[1] - x[0])
    elif x.size > 2:
        a, b = x[1] - x[0], x[2] - x[1]
        d[0] = (
            -(2 * a + b) / (a * (a + b)) * y[0]
            + (a + b) / (a * b) * y[1]
            - a / (b * (a + b)) * y[2]
        )
        a, b = x[-1] - x[-2], x[-2] - x[-3]
        d[-1] = (
            (2 * a + b) / (a * (a + b)) * y[-1]
            - (a + b) / (a * b) * y[-2]
            + a / (b * (a + b)) * y[-3]
        )
        h1, h2 = x[1:-1] - x[:-2], x[2:] - x[1:-1]
        d[1:-1] = (
            -h2 / (h1 * (h1 + h2)) * y[:-2]
            + (h2 - h1) / (h1 * h2) * y[1:-1]
            + h1 / (h2 * (h1 + h2)) * y[2:]
        )
    out = np.empty(x.size)
    out[order] = 2.0 * d
    return out


def _first_pass_force_energy(grid, ok, branches, init) -> np.ndarray:
    """2 dE/dr by :func:`grid_force_energy` at the converged grid states ``ok`` of one
    branch's first pass, the force-free shape of the branch file included."""
    r = np.append(grid["r"].values[ok], float(branches.attrs[f"{init}_free_equator_radius"]))
    e = np.append(grid["energy"].values[ok], float(branches.attrs[f"{init}_free_energy"]))
    return grid_force_energy(r, e)[:-1]


def _instability(points: dict, init: str, side: str):
    """The located stability change on the first pass of ``init`` nearest to its
    force-free shape on ``side`` past which the branch is unstable (any mirror sector),
    from ``stability_changes`` of :func:`vesicle.filaments.special_points.ring_points`; None if
    there is none."""
    unstable = "above" if side == "upper" else "below"
    rs = [
        c["r"]
        for c in points["stability_changes"].get(init, [])
        if c["segment"] == 0
        and c["side"] == side
        and c["unstable"] == unstable
        and c["r"] is not None
    ]
    if not rs:
        return None
    return min(rs) if side == "upper" else max(rs)


def _fill_bound_states(grid, bf, init: str) -> list[float]:
    """Where :func:`vesicle.filaments.ring.branches.grid` gives ``branch_lost`` at a radius at which
    the branch file stores a state of the first pass of ``init`` all the same (the last
    step of a side that stopped at its bound, e.g. r = ring.R_SMALLEST), that state is put
    into ``grid`` (in place); returns those radii."""
    lost = np.flatnonzero(grid["status"].values == status_code("branch_lost"))
    idx = select(bf, init, ("step", "bound"))
    idx = idx[bf["segment"].values[idx] == 0]
    filled = []
    for k in lost:
        r = float(grid["r"].values[k])
        hit = idx[np.abs(bf["r"].values[idx] - r) <= 1e-9 * max(1.0, r)]
        if not hit.size:
            continue
        row = bf.isel(point=int(hit[0]))
        for name in grid.data_vars:
            if name in row.variables and name != "status":
                grid[name].values[k] = row[name].values
        grid["status"].values[k] = CONVERGED
        filled.append(r)
    return filled


def branches(n):
    rs = np.unique(np.concatenate((GRID, NEAR_RMAX)))
    t0 = time.perf_counter()
    ds = ring_branches.compute(V, n=n, targets=rs)
    wall = time.perf_counter() - t0
    grids = ring_branches.grid(ds, rs)
    filled = {init: _fill_bound_states(g, ds, init) for init, g in grids.items()}
    return ds, grids, wall, filled


def measure(n):
    res = {"N": n}
    t_start = time.perf_counter()
    for init in ring.BRANCHES:
        fr = free_shape(V, init, n)
        g = fr.geometry
        st = linear_stability(fr)
        res[f"free_{init}"] = {
            "E": fr.energy,
            "r_eq": g.equator_radius,
            "C2_eq": float(g.c2[n // 2]),
            "pole_distance": g.pole_distance,
            "growth_rate": st.growth_rate,
        }
    bf, ds, wall, filled = branches(n)
    res["filled_from_bound"] = filled
    p, o = ds["prolate"], ds["oblate"]
    res["wall_branches"] = {k: _num(bf.attrs.get(f"{k}_wall_time")) for k in ring.BRANCHES}
    res["wall_branch_file"] = wall
    pts = special_points.ring_points(bf)
    res["r_c"] = _num(pts["r_c"])
    res["energy_at_r_c"] = _num(pts["energy_at_r_c"])
    # the ends of the first passes, located on the branch file
    res["prolate_up"] = {
        "exists": _num(pts["prolate_upper_end"]),
        "fold": _num(pts["prolate_fold"]),
        "stable": _num(_instability(pts, "prolate", "upper")),
        "force_zero": _num(pts["prolate_force_zero"]),
    }
    res["prolate_down"] = {
        "exists": _num(pts["prolate_lower_end"]),
        "reason": pts["prolate_lower_end_reason"],
    }
    res["oblate_down"] = {
        "exists": _num(pts["oblate_end"]),
        "reason": pts["oblate_end_reason"],
        "fold": _num(pts["oblate_fold"]),
        "stable": _num(_instability(pts, "oblate", "lower")),
        "force_zero": _num(pts["oblate_force_zero"]),
    }
    res["oblate_up"] = {
        "exists": _num(pts["oblate_upper_end"]),
        "reason": pts["oblate_upper_end_reason"],
    }
    # force extrema
    okp, oko = _ok(p, 0), _ok(o, 1)
    rp, fp = p["r"].values[okp], p["force"].values[okp]
    ro, fo = o["r"].values[oko], o["force"].values[oko]
    res["prolate_fmax"] = _extremum(rp, np.where(rp > 0.5, fp, -np.inf), +1)
    res["oblate_fmin"] = _extremum(ro, np.where(ro < 1.2, fo, np.inf), -1)
    # agreement of the force measures
    r_fmax = res["prolate_fmax"][0]
    r_fmin = res["oblate_fmin"][0]

    def rel(a, b, sel):
        return float(np.max(np.abs(a[sel] - b[sel]) / np.abs(b[sel])))

    def at(x, y, r_x, radii):
        return {
            f"{r:.2f}": float(x[np.isclose(r_x, r)][0] / y[np.isclose(r_x, r)][0])
            for r in radii
            if np.isclose(r_x, r).any()
        }

    fe_p = _first_pass_force_energy(p, okp, bf, "prolate")
    ft_p = p["force_energy"].values[okp]
    f2_p = p["force_ring2"].values[okp]
    fk_p = p["force_kink"].values[okp]
    before = (rp >= 0.5) & (rp <= r_fmax - 0.05)
    res["agree_prolate"] = {
        "range": [0.5, r_fmax - 0.05],
        "fE_vs_f": rel(fe_p, fp, before),
        "fE_tangent_vs_f": rel(ft_p, fp, before),
        "ring2x2_vs_fE": rel(2 * f2_p, fe_p, before),
        "kink_vs_f": rel(fk_p, fp, before),
        "ring2x2_over_fE_at": at(2 * f2_p, fe_p, rp, (0.6, 0.8, 1.0, 1.1)),
        "kink_over_f_at": at(fk_p, fp, rp, (0.6, 0.8, 1.0, 1.1)),
    }
    fe_o = _first_pass_force_energy(o, oko, bf, "oblate")
    ft_o = o["force_energy"].values[oko]
    f2_o = o["force_ring2"].values[oko]
    fk_o = o["force_kink"].values[oko]
    before_o = (ro >= r_fmin + 0.05) & (ro <= 1.16)
    res["agree_oblate"] = {
        "range": [r_fmin + 0.05, 1.16],
        "fE_vs_f": rel(fe_o, fo, before_o),
        "fE_tangent_vs_f": rel(ft_o, fo, before_o),
        "ring2x2_vs_fE": rel(2 * f2_o, fe_o, before_o),
        "kink_vs_f": rel(fk_o, fo, before_o),
        "ring2x2_over_fE_at": at(2 * f2_o, fe_o, ro, (1.14, 1.0, 0.9, 0.8)),
    }
    # energies at chosen radii, both branches
    res["E_at"] = {
        f"{r:.2f}": {
            init: float(d["energy"].sel(r=r).values)
            if int(d["status"].sel(r=r)) == CONVERGED
            else math.nan
            for init, d in ds.items()
        }
        for r in (0.2, 0.6, 0.9, 1.0, 1.1, 1.2, 1.3)
    }
    # the upper geometric limit reached by the oblate
    res["r_max_geom"] = ring_limits(V)[1]
    res["oblate_reached_grid"] = float(ro.max())
    # closing ring: v = 0.7 from this branch, v = 0.65 separately
    res["shrink"] = {}
    for v, dsv in ((V, p), (0.65, None)):
        if dsv is None:
            rs65 = np.round(np.arange(0.02, 0.4001, 0.02), 10)
            bf65 = ring_branches.compute(v, n=n, targets=rs65, inits=("prolate",))
            dsv = ring_branches.grid(bf65, rs65, ["prolate"])["prolate"]
            res["filled_from_bound"]["prolate_v0.65"] = _fill_bound_states(dsv, bf65, "prolate")
        okv = dsv["status"].values == CONVERGED
        r = dsv["r"].values[okv]
        e = dsv["energy"].values[okv]
        order = np.argsort(r)[:3]
        c = np.polyfit(r[order], e[order], 2)
        half_v = math.sqrt(2.0) * v
        e_half = free_shape(half_v, "prolate", n).energy
        j = int(np.argmin(r))
        res["shrink"][f"{v:g}"] = {
            "r_smallest": float(r[j]),
            "E_smallest": float(e[j]),
            "E_extrapolated_r0": float(np.polyval(c, 0.0)),
            "v_half_measured": _half_reduced_volume(
                dsv["rho"].values[okv][j], dsv["z"].values[okv][j]
            ),
            "v_half_exact": half_v,
            "two_free_halves_E": 2.0 * e_half,
            "f_smallest": float(dsv["force"].values[okv][j]),
        }
    # ring that cannot close: v = 0.8
    v8 = 0.8
    r_min8 = ring_limits(v8)[0]
    caps = two_caps(v8, "min")
    rs8 = np.unique(
        np.concatenate(
            (
                np.round(np.arange(0.44, 0.6001, 0.02), 10),
                [0.437, 0.436, 0.4355, 0.435, 0.4348, 0.4347],
            )
        )
    )
    bf8 = ring_branches.compute(v8, n=n, targets=rs8, inits=("prolate",))
    d8 = ring_branches.grid(bf8, rs8, ["prolate"])["prolate"]
    pts8 = special_points.ring_points(bf8)
    ok8 = d8["status"].values == CONVERGED
    j = int(np.argmin(np.where(ok8, d8["r"].values, np.inf)))
    res["v08"] = {
        "r_min_geom": r_min8,
        "lower_end_r": _num(pts8["prolate_lower_end"]),
        "lower_end_reason": pts8["prolate_lower_end_reason"],
        "smallest_grid_r": float(d8["r"].values[j]),
        "E": float(d8["energy"].values[j]),
        "f": float(d8["force"].values[j]),
        "pole_distance": float(d8["pole_distance"].values[j]),
        "two_caps_pole_distance": 2 * caps.height,
        "two_caps_E": 2.0 * caps.x**2,
        "free_r_eq": _num(pts8["prolate_free_r"]),
    }
    res["wall_total"] = time.perf_counter() - t_start
    return res


def _fmt(x, d=4):
    if isinstance(x, float) and not math.isfinite(x):
        return "–"
    return f"{x:.{d}f}"


def report(all_res):
    ns = [r["N"] for r in all_res]
    head = "| quantity | paper | " + " | ".join(f"N={n}" for n in ns) + " |"
    sep = "|---|---|" + "---|" * len(ns)

    def row(name, paper, get, d=4):
        vals = []
        for r in all_res:
            try:
                vals.append(_fmt(get(r), d))
            except (KeyError, IndexError, TypeError):
                vals.append("–")
        print(f"| {name} | {paper} | " + " | ".join(vals) + " |")

    print("### Force-free shapes, v = 0.7\n")
    print(head)
    print(sep)
    row("prolate E [8πκ]", "–", lambda r: r["free_prolate"]["E"], 6)
    row("prolate equator radius", "0.42", lambda r: r["free_prolate"]["r_eq"], 5)
    row("prolate C2 at the equator", "< 0", lambda r: r["free_prolate"]["C2_eq"], 4)
    row("prolate pole distance", "–", lambda r: r["free_prolate"]["pole_distance"], 5)
    row("oblate E [8πκ]", "slightly > prolate", lambda r: r["free_oblate"]["E"], 6)
    row("oblate equator radius", "1.23", lambda r: r["free_oblate"]["r_eq"], 5)
    row("oblate pole distance", "–", lambda r: r["free_oblate"]["pole_distance"], 5)
    row("prolate largest growth rate", "–", lambda r: r["free_prolate"]["growth_rate"], 2)
    row("oblate largest growth rate", "–", lambda r: r["free_oblate"]["growth_rate"], 2)
    print("\n### Branches at v = 0.7\n")
    print(head)
    print(sep)
    row("crossing radius r_c", "0.96", lambda r: r["r_c"])
    row("E at r_c [8πκ]", "–", lambda r: r["energy_at_r_c"], 5)
    row("prolate: f = 0 again (E maximum)", "1.14 (jump)", lambda r: r["prolate_up"]["force_zero"])
    row("prolate: fold (branch ends)", "–", lambda r: r["prolate_up"]["exists"])
    row(
        "prolate: antisymmetric instability from (located)",
        "–",
        lambda r: r["prolate_up"]["stable"],
    )
    row("prolate: force maximum at r", "–", lambda r: r["prolate_fmax"][0])
    row("prolate: force maximum f", "–", lambda r: r["prolate_fmax"][1], 3)
    row("oblate: fold (branch ends), lower", "–", lambda r: r["oblate_down"]["exists"])
    row("oblate: f = 0 again (E maximum), lower", "–", lambda r: r["oblate_down"]["force_zero"])
    row(
        "oblate: antisymmetric instability below (located)",
        "–",
        lambda r: r["oblate_down"]["stable"],
    )
    row("oblate: force minimum at r", "–", lambda r: r["oblate_fmin"][0])
    row("oblate: force minimum f", "–", lambda r: r["oblate_fmin"][1], 3)
    row(
        "oblate: largest r reached (the largest grid radius)",
        "≈ r_max",
        lambda r: r["oblate_reached_grid"],
        5,
    )
    row("oblate: end of the run (upper side)", "≈ r_max", lambda r: r["oblate_up"]["exists"], 5)
    row("geometric r_max (two caps)", "dashed curve", lambda r: r["r_max_geom"], 5)
    row("prolate: smallest r reached", "→ 0", lambda r: r["prolate_down"]["exists"], 3)
    for rr in ("0.60", "0.90", "1.00", "1.10", "1.20"):
        row(f"E prolate at r = {rr}", "–", lambda r, rr=rr: r["E_at"][rr]["prolate"], 5)
        row(f"E oblate at r = {rr}", "–", lambda r, rr=rr: r["E_at"][rr]["oblate"], 5)
    print("\n### Three measures of the ring force\n")
    print(head)
    print(sep)
    row(
        "prolate: max rel. dev. 2dE/dr vs f (0.5..f_max−0.05)",
        "agree",
        lambda r: r["agree_prolate"]["fE_vs_f"],
        5,
    )
    row(
        "prolate: max rel. dev. 2dE/dr from the tangent vs f (same)",
        "agree",
        lambda r: r["agree_prolate"]["fE_tangent_vs_f"],
        7,
    )
    row(
        "prolate: max rel. dev. 2×Eq.(ring2) vs 2dE/dr (same)",
        "agree",
        lambda r: r["agree_prolate"]["ring2x2_vs_fE"],
        3,
    )
    row(
        "prolate: max rel. dev. kink force vs f (same)",
        "–",
        lambda r: r["agree_prolate"]["kink_vs_f"],
        4,
    )
    for rr in ("0.60", "0.80", "1.00", "1.10"):
        row(
            f"prolate: 2×Eq.(ring2) / 2dE/dr at r = {rr}",
            "1 before f_max",
            lambda r, rr=rr: r["agree_prolate"]["ring2x2_over_fE_at"][rr],
            3,
        )
    row(
        "oblate: max rel. dev. 2dE/dr vs f (f_min+0.05..1.16)",
        "agree",
        lambda r: r["agree_oblate"]["fE_vs_f"],
        5,
    )
    row(
        "oblate: max rel. dev. 2dE/dr from the tangent vs f (same)",
        "agree",
        lambda r: r["agree_oblate"]["fE_tangent_vs_f"],
        7,
    )
    row(
        "oblate: max rel. dev. 2×Eq.(ring2) vs 2dE/dr (same)",
        "agree",
        lambda r: r["agree_oblate"]["ring2x2_vs_fE"],
        3,
    )
    for rr in ("1.14", "1.00", "0.90", "0.80"):
        row(
            f"oblate: 2×Eq.(ring2) / 2dE/dr at r = {rr}",
            "1 before f_min",
            lambda r, rr=rr: r["agree_oblate"]["ring2x2_over_fE_at"][rr],
            3,
        )
    print("\n### Shrinking the ring\n")
    print(head)
    print(sep)
    for v in ("0.7", "0.65"):
        paper_e = "≈ 2" if v == "0.7" else "–"
        row(f"v={v}: smallest r", "→ 0", lambda r, v=v: r["shrink"][v]["r_smallest"], 3)
        row(
            f"v={v}: E at the smallest r",
            paper_e,
            lambda r, v=v: r["shrink"][v]["E_smallest"],
            4,
        )
        row(
            f"v={v}: E extrapolated to r = 0",
            paper_e,
            lambda r, v=v: r["shrink"][v]["E_extrapolated_r0"],
            4,
        )
        row(
            f"v={v}: 2 E_free(√2 v), two free halves",
            "–",
            lambda r, v=v: r["shrink"][v]["two_free_halves_E"],
            4,
        )
        row(
            f"v={v}: reduced volume of a half (measured; exact √2 v)",
            "0.99" if v == "0.7" else "–",
            lambda r, v=v: r["shrink"][v]["v_half_measured"],
            4,
        )
        row(f"v={v}: f at the smallest r", "–", lambda r, v=v: r["shrink"][v]["f_smallest"], 3)
    row("v=0.8: geometric r_min", "two joined caps", lambda r: r["v08"]["r_min_geom"], 5)
    row("v=0.8: smallest r reached", "stops at r_min", lambda r: r["v08"]["lower_end_r"], 5)
    row("v=0.8: pole distance there", "–", lambda r: r["v08"]["pole_distance"], 4)
    row(
        "v=0.8: pole distance of the two caps", "–", lambda r: r["v08"]["two_caps_pole_distance"], 4
    )
    row("v=0.8: E there", "–", lambda r: r["v08"]["E"], 3)
    row("v=0.8: f there", "–", lambda r: r["v08"]["f"], 1)
    print("\n### Cost\n")
    print(head)
    print(sep)
    row("wall time, prolate branch [s]", "–", lambda r: r["wall_branches"]["prolate"], 1)
    row("wall time, oblate branch [s]", "–", lambda r: r["wall_branches"]["oblate"], 1)
    row("wall time, the v = 0.7 branch file [s]", "–", lambda r: r["wall_branch_file"], 1)
    row("wall time, all of this N [s]", "–", lambda r: r["wall_total"], 1)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, nargs="+", default=[60, 120, 240])
    ap.add_argument("--json", default=None, help="also write every number to this file")
    ap.add_argument(
        "--from-json", default=None, help="print the tables of a stored --json file only"
    )
    args = ap.parse_args()
    if args.from_json:
        with open(args.from_json) as fh:
            report(json.load(fh))
        return
    results = []
    for n in args.n:
        results.append(measure(n))
        if args.json:
            with open(args.json, "w") as fh:
                json.dump(results, fh, indent=1, default=float)
    report(results)


if __name__ == "__main__":
    main()
