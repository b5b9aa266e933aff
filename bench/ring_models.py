"""The ring's models in docs/ring.md: how the stability ranges and the lowest states differ
between pinned, area and sliding at v = 0.7 and 0.8, and the convergence in N of the
located stability changes and of the asymmetric energies.

For each model and v (at ``--n-table``): the ring's branch file (both symmetric
branches, :func:`vesicle.filaments.ring.branches.compute`), its crossing r_c, folds and stability
changes (:func:`vesicle.filaments.special_points.ring_points`); at each radius of ``--r`` the
symmetric prolate and oblate with their growth rates and the lowest state reached off
the mirror symmetry (:func:`vesicle.filaments.ring.relax_asymmetric`, its stability by
the second variation).  For each model at v = 0.7 and each N of ``--n``: the
antisymmetric stability changes of the two first passes, and the energy of the lowest
asymmetric state at ``--r-conv``; each with its observed order
p = log2(|x1 − x2|/|x2 − x3|) and its Richardson extrapolation x3 + (x3 − x2)/(2^p − 1)
(for N in the ratio 2).
Prints Markdown tables; ``--json`` stores every number, ``--from-json`` prints them again.

    python bench/ring_models.py [--v 0.7 0.8] [--n-table 120] [--n 60 120 240]
                                [--r 0.6 0.8 1.0 1.1] [--r-conv 1.0] [--json out.json]
    python bench/ring_models.py --from-json out.json
"""

from __future__ import annotations

import argparse
import json
import math
import time

from vesicle.filaments import ring, special_points
from vesicle.filaments import ring as ring_asymmetric
from vesicle.filaments.ring import branches as ring_branches
from vesicle.model import ring_models
from vesicle.model.dynamics import Problem
from vesicle.model.limits import ring_limits
from vesicle.solvers.second_variation import second_variation
from vesicle.solvers.sectors import linear_stability


def changes(v: float, n: int, model: str) -> dict:
    """r_c, the folds and the antisymmetric stability changes of both first passes."""
    t0 = time.perf_counter()
    pts = special_points.ring_points(ring_branches.compute(v, n=n, model=model))
    anti = {
        init: [
            {"r": c["r"], "unstable": c["unstable"]}
            for c in pts["stability_changes"].get(init, [])
            if c["sector"] == "antisymmetric" and c["segment"] == 0
        ]
        for init in ring.BRANCHES
    }
    sym = {
        init: [
            {"r": c["r"], "unstable": c["unstable"]}
            for c in pts["stability_changes"].get(init, [])
            if c["sector"] == "symmetric" and c["segment"] == 0
        ]
        for init in ring.BRANCHES
    }
    return {
        "r_c": pts["r_c"],
        "energy_at_r_c": pts["energy_at_r_c"],
        "prolate_fold": pts["prolate_fold"],
        "oblate_fold": pts["oblate_fold"],
        "oblate_end": pts["oblate_end"],
        "antisymmetric": anti,
        "symmetric": sym,
        "wall_time": time.perf_counter() - t0,
    }


def states(v: float, n: int, model: str, r: float) -> dict:
    """The symmetric prolate and oblate and the lowest asymmetric state at (v, r)."""
    problem = Problem(v=v, ring=r, ring_model=model)
    out = {}
    for init in ring.BRANCHES:
        res = ring.relax_ring(problem, init, n=n)
        if not res.converged:
            out[init] = None
            continue
        st = linear_stability(res)
        out[init] = {
            "energy": res.energy,
            "growth_rate_symmetric": st.growth_rate_symmetric,
            "growth_rate_antisymmetric": st.growth_rate_antisymmetric,
            "stable": st.stable,
        }
    res, starts = ring_asymmetric.relax_asymmetric(problem, n)
    asym = None
    if res.converged:
        sv = second_variation(res, sectors=False)
        asym = {
            "energy": res.energy,
            "growth_rate": sv.growth_rate,
            "stable": sv.stable,
            "from": res.message.rsplit(" ", 1)[-1],
            **ring_asymmetric.measures(res.geometry),
            "force": res.multipliers.get("ring_force", math.nan) / (4 * math.pi),
        }
    out["asymmetric"] = asym
    out["starts"] = starts
    return out


def lowest_stable(row: dict) -> str:
    """The lowest linearly stable state of a :func:`states` row (or none)."""
    best = None
    cands = [(k, row.get(k)) for k in ring.BRANCHES]
    cands += [("asymmetric", s) for s in row.get("starts", []) if s.get("status") == "converged"]
    for key, s in cands:
        if s is None or s["stable"] != 1:
            continue
        if key == "asymmetric" and s["asymmetry"] < 1e-6:
            continue  # it went back to a symmetric state, already listed
        if best is None or s["energy"] < best[1]:
            best = (key, s["energy"])
    return "none" if best is None else f"{best[0]} ({best[1]:.4f})"


def order(x, ns) -> tuple[float, float]:
    """Observed order and Richardson extrapolation of three values at N1 < N2 < N3 in a
    constant ratio q = N2/N1 (2 for 60, 120, 240): p = log(|x1 − x2|/|x2 − x3|)/log q,
    x3 + (x3 − x2)/(q^p − 1)."""
    if len(x) != 3 or any(v is None or not math.isfinite(v) for v in x):
        return math.nan, math.nan
    q = ns[1] / ns[0]
    d1, d2 = abs(x[0] - x[1]), abs(x[1] - x[2])
    if d2 == 0.0 or d1 == 0.0:
        return math.nan, x[2]
    p = math.log(d1 / d2) / math.log(q)
    if p <= 0.0:
        return p, math.nan
    return p, x[2] + (x[2] - x[1]) / (q**p - 1.0)


def run(args) -> dict:
    out = {"tables": {}, "convergence": {}, "args": vars(args)}
    for v in args.v:
        r_min, r_max = ring_limits(v)
        rs = [r for r in args.r if r_min < r < r_max]
        for model in ring_models.MODELS:
            key = f"{v:g}/{model}"
            row = {"changes": changes(v, args.n_table, model), "states": {}}
            for r in rs:
                row["states"][f"{r:g}"] = states(v, args.n_table, model, r)
            out["tables"][key] = row
            print(f"done v={v:g} {model}", flush=True)
    v = args.v[0]
    for model in ring_models.MODELS:
        conv = {"n": args.n, "changes": [], "asymmetric_energy": [], "asymmetric": []}
        for n in args.n:
            t0 = time.perf_counter()
            conv["changes"].append(changes(v, n, model))
            res, _ = ring_asymmetric.relax_asymmetric(
                Problem(v=v, ring=args.r_conv, ring_model=model), n
            )
            conv["asymmetric_energy"].append(res.energy if res.converged else math.nan)
            conv["asymmetric"].append(
                ring_asymmetric.measures(res.geometry) if res.converged else None
            )
            print(f"done convergence {model} N={n} ({time.perf_counter() - t0:.0f} s)", flush=True)
        out["convergence"][model] = conv
    return out


def upright(m: dict | None) -> dict | None:
    """The measures of a state or of its mirror image, whichever has its area centroid
    above the ring's plane (the two images are one state: the relaxation lands on either)."""
    if m is None or m.get("centroid_height", 0.0) >= 0.0:
        return m
    out = dict(m)
    for key in ("area_fraction_below", "ring_arclength_fraction"):
        out[key] = 1.0 - m[key]
    out["centroid_height"] = -m["centroid_height"]
    return out


def _f(x, d=5) -> str:
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{d}f}"


def report(res: dict) -> None:
    args = res["args"]
    print(f"\n#### Stability ranges (N = {args['n_table']})\n")
    print(
        "| v | model | prolate: antisymmetric instability | oblate: antisymmetric "
        "instability | r_c | prolate fold | oblate fold or end |"
    )
    print("|---|---|---|---|---|---|---|")
    for key, row in res["tables"].items():
        v, model = key.split("/")
        c = row["changes"]

        def side(init, c=c):
            items = c["antisymmetric"][init]
            return ", ".join(f"{x['unstable']} {_f(x['r'], 6)}" for x in items) or "none"

        end = c["oblate_fold"] if c["oblate_fold"] is not None else c["oblate_end"]
        print(
            f"| {v} | {model} | {side('prolate')} | {side('oblate')} | {_f(c['r_c'], 6)} "
            f"| {_f(c['prolate_fold'], 6)} | {_f(end, 6)} |"
        )
    print(
        f"\n#### States at fixed r (N = {args['n_table']}): energy [8πκ]; s stable, u unstable"
        " (every mode), ? undecided; a relaxed state: (area, arclength) below the ring over"
        " the whole, or back to the symmetric start\n"
    )
    print(
        "| v | r | model | prolate | oblate | relaxed from the prolate | relaxed from the "
        "oblate | lowest stable |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for key, row in res["tables"].items():
        v, model = key.split("/")
        for r, s in row["states"].items():

            def mark(x):
                return " s" if x["stable"] == 1 else " u" if x["stable"] == 0 else " ?"

            def cell(name, s=s):
                x = s.get(name)
                return "–" if x is None else f"{x['energy']:.4f}{mark(x)}"

            def start(init, s=s):
                x = next((y for y in s.get("starts", []) if y["from"] == init), None)
                if x is None or x.get("status") is None:
                    return "–"
                if x["status"] != "converged":
                    return x["status"]
                u = upright(x)
                where = (
                    f" ({u['area_fraction_below']:.3f}, {u['ring_arclength_fraction']:.3f})"
                    if x["asymmetry"] > 1e-6
                    else " (back)"
                )
                return f"{x['energy']:.4f}{mark(x)}{where}"

            print(
                f"| {v} | {r} | {model} | {cell('prolate')} | {cell('oblate')} | "
                f"{start('prolate')} | {start('oblate')} | {lowest_stable(s)} |"
            )
    ns = args["n"]
    print(f"\n#### Convergence at v = {args['v'][0]:g} (N = {', '.join(map(str, ns))})\n")
    head = " | ".join(f"N={n}" for n in ns)
    print(f"| quantity | model | {head} | order p | extrapolated |")
    print("|---|---|" + "---|" * len(ns) + "---|---|")
    for model, conv in res["convergence"].items():
        for init in ring.BRANCHES:
            have = [c["antisymmetric"][init] for c in conv["changes"]]
            for j in range(max((len(h) for h in have), default=0)):
                x = [h[j]["r"] if len(h) > j else None for h in have]
                p, ext = order(x, ns)
                vals = " | ".join(_f(y, 7) for y in x)
                what = f"{init}: antisymmetric change r"
                print(f"| {what} | {model} | {vals} | {_f(p, 2)} | {_f(ext, 7)} |")
            x = [c[f"{init}_fold"] for c in conv["changes"]]
            p, ext = order(x, ns)
            vals = " | ".join(_f(y, 7) for y in x)
            what = f"{init}: fold (symmetric change) r"
            print(f"| {what} | {model} | {vals} | {_f(p, 2)} | {_f(ext, 7)} |")
        r_conv = args["r_conv"]
        rows = [("E", conv["asymmetric_energy"])]
        states = [upright(m) for m in conv["asymmetric"]]
        for key, label in (
            ("area_fraction_below", "area fraction below"),
            ("ring_arclength_fraction", "arclength fraction below"),
            ("centroid_height", "centroid height"),
        ):
            rows.append((label, [m[key] if m else None for m in states]))
        for label, x in rows:
            p, ext = order(x, ns)
            vals = " | ".join(_f(y, 7) for y in x)
            what = f"asymmetric state at r = {r_conv:g}: {label}"
            print(f"| {what} | {model} | {vals} | {_f(p, 2)} | {_f(ext, 7)} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--v", type=float, nargs="+", default=[0.7, 0.8])
    ap.add_argument("--n-table", type=int, default=120)
    ap.add_argument("--n", type=int, nargs="+", default=[60, 120, 240])
    ap.add_argument("--r", type=float, nargs="+", default=[0.6, 0.8, 1.0, 1.1])
    ap.add_argument("--r-conv", type=float, default=1.0)
    ap.add_argument("--json", default=None, help="also write every number to this file")
    ap.add_argument("--from-json", default=None, help="print the tables of a stored run")
    args = ap.parse_args()
    if args.from_json:
        with open(args.from_json) as fh:
            res = json.load(fh)
    else:
        res = run(args)
        if args.json:
            with open(args.json, "w") as fh:
                json.dump(res, fh, default=float)
    report(res)


if __name__ == "__main__":
    main()
