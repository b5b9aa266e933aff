"""The numbers of docs/rod.md and docs/ring.md on spontaneous curvature: the located
boundaries of each family at c0 = 0 and c0 = 1, at v = 0.7 and 0.8, and their convergence
in N.

    PYTHONPATH=src python bench/c0_boundaries.py [--family rod ring] [--v 0.7 0.8]
        [--c0 0 1] [--n 60 120 240] [--json F]
    PYTHONPATH=src python bench/c0_boundaries.py --from-json F      # the tables only

For every (family, v, c0, N) it computes the family's branch file without targets
(:func:`vesicle.filaments.rod.branches.compute`, :func:`vesicle.filaments.ring.branches.compute`,
the
mirror-symmetric ring branches: the boundaries of Fig. 3c do not read the asymmetric
ones), its special points (:func:`vesicle.filaments.special_points.rod_points`, ``ring_points``)
and prints, per boundary, the value at each N, the observed order of the last three N and
the Richardson extrapolation, and the shift c0 = 1 minus c0 = 0 at each N.
"""

from __future__ import annotations

import argparse
import json
import math
import time

from vesicle.filaments import special_points
from vesicle.filaments.ring import branches as ring_branches
from vesicle.filaments.rod import branches as rod_branches
from vesicle.pipeline.families import FAMILIES


def boundaries(family: str, v: float, c0: float, n: int) -> dict:
    t0 = time.perf_counter()
    if family == "rod":
        ds = rod_branches.compute(v, n=n, c0=c0, max_wall=3600.0)
        points = special_points.rod_points(ds)
    else:
        ds = ring_branches.compute(v, n=n, c0=c0, max_wall=3600.0)
        points = special_points.ring_points(ds)
    out = {name: points.get(name) for name in FAMILIES[family].boundary_names}
    out["wall"] = time.perf_counter() - t0
    return out


def order_and_limit(values: list[float]) -> tuple[float, float]:
    """Observed order and Richardson extrapolation of the last three values (N doubling)."""
    if len(values) < 3 or any(x is None or not math.isfinite(x) for x in values[-3:]):
        return math.nan, math.nan
    a, b, c = values[-3:]
    if b == c or (a - b) / (b - c) <= 0:
        return math.nan, math.nan
    p = math.log2((a - b) / (b - c))
    return p, c + (c - b) / (2**p - 1)


def _fmt(x) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{x:.6f}"


def tables(out: dict) -> str:
    lines = []
    ns = out["N"]
    for family in out["family"]:
        for v in out["v"]:
            lines.append(f"\n{family}, v = {v:g}\n")
            head = "| boundary | c0 | " + " | ".join(f"N = {n}" for n in ns)
            lines.append(head + " | order | N → ∞ |")
            lines.append("|---" * (len(ns) + 4) + "|")
            for name in FAMILIES[family].boundary_names:
                for c0 in out["c0"]:
                    vals = [out["data"].get(f"{family}|{v:g}|{c0:g}|{n}", {}).get(name) for n in ns]
                    p, lim = order_and_limit(vals)
                    cells = " | ".join(_fmt(x) for x in vals)
                    order = "—" if not math.isfinite(p) else f"{p:.2f}"
                    lines.append(f"| {name} | {c0:g} | {cells} | {order} | {_fmt(lim)} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--family", nargs="+", default=["rod", "ring"], choices=["rod", "ring"])
    ap.add_argument("--v", type=float, nargs="+", default=[0.7, 0.8])
    ap.add_argument("--c0", type=float, nargs="+", default=[0.0, 1.0])
    ap.add_argument("--n", type=int, nargs="+", default=[60, 120, 240])
    ap.add_argument("--json", default=None, help="also write every number to this file")
    ap.add_argument("--from-json", default=None, help="print the tables of a --json file")
    args = ap.parse_args()
    if args.from_json:
        with open(args.from_json) as f:
            print(tables(json.load(f)))
        return
    out = {"family": args.family, "v": args.v, "c0": args.c0, "N": args.n, "data": {}}
    for n in args.n:
        for family in args.family:
            for v in args.v:
                for c0 in args.c0:
                    key = f"{family}|{v:g}|{c0:g}|{n}"
                    try:
                        out["data"][key] = boundaries(family, v, c0, n)
                    except Exception as exc:  # a failed point is reported, the rest go on
                        out["data"][key] = {"error": f"{type(exc).__name__}: {exc}"}
                    print(key, json.dumps(out["data"][key]), flush=True)
                    if args.json:
                        with open(args.json, "w") as f:
                            json.dump(out, f, indent=1)
    print(tables(out))


if __name__ == "__main__":
    main()
