"""Benchmark: the boundary curves of Figs. 2b and 3c traced in v, and the check against
per-v location.

    PYTHONPATH=src python bench/boundary_curves.py --n 120 [--check-v 0.5 0.6 ...] \
        [--serial] [--json out.json]

1. Traces both diagrams (vesicle.traced_boundaries.traced_boundaries, rod and ring) over
   v in [--v-min, --v-max] at N = --n, the two families in two processes (2 cores), and
   prints the wall time of the whole, of each family (its per-v start and its curves) and
   of each curve.
2. Locates the boundaries per v (vesicle.boundaries.rod_boundaries, ring_boundaries) at
   the --check-v volumes (default: every v of the paper grid, 0.5, 0.525, ..., 0.95; a
   subset if that is too slow), two at a time, and prints, per boundary, the largest
   |traced − located| over the volumes where both exist, and the volumes where only one
   of them has a value (with the reason the curve gives).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


def _trace(args):
    family, v_min, v_max, n = args
    from vesicle.traced_boundaries import to_json, traced_boundaries

    t0 = time.perf_counter()
    c0 = time.process_time()
    ds = traced_boundaries(family, (v_min, v_max), n)
    out = to_json(ds)
    out["metadata"]["bench_wall_time"] = time.perf_counter() - t0
    out["metadata"]["bench_cpu_time"] = time.process_time() - c0
    out["metadata"]["curve_wall_time"] = {
        str(b): float(w) for b, w in zip(ds["boundary"].values, ds["wall_time"].values)
    }
    return family, out


def _locate(args):
    family, v, n = args
    from vesicle import boundaries

    t0 = time.perf_counter()
    try:
        fn = boundaries.rod_boundaries if family == "rod" else boundaries.ring_boundaries
        ans = fn(v, n)
        err = None
    except Exception as exc:  # recorded and reported: a v the per-v location cannot do
        ans, err = {}, f"{type(exc).__name__}: {exc}"
    return family, v, ans, err, time.perf_counter() - t0


def _traced_at(row: dict, v: float) -> float | None:
    for a, b in zip(row["v"], row["location"]):
        if abs(a - v) < 1e-9:
            return b
    return None


def main(argv=None) -> int:
    from vesicle.traced_boundaries import BOUNDARIES, PAPER_GRID

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--n", type=int, default=120)
    p.add_argument("--v-min", type=float, default=0.5)
    p.add_argument("--v-max", type=float, default=0.95)
    p.add_argument("--check-v", type=float, nargs="*", default=list(PAPER_GRID))
    p.add_argument("--serial", action="store_true", help="one process (no parallel families)")
    p.add_argument("--json", default=None, help="write everything measured to this file")
    p.add_argument(
        "--located",
        default=None,
        help="a --json file of an earlier run at the same N: its per-v answers are reused "
        "(the per-v location is not rerun)",
    )
    args = p.parse_args(argv)
    print(f"command: {' '.join([sys.executable, *sys.argv])}")

    jobs = [("ring", args.v_min, args.v_max, args.n), ("rod", args.v_min, args.v_max, args.n)]
    t0 = time.perf_counter()
    if args.serial:
        traced = dict(map(_trace, jobs))
    else:
        with ProcessPoolExecutor(max_workers=2) as pool:
            traced = dict(pool.map(_trace, jobs))
    wall = time.perf_counter() - t0
    print(
        f"\ntraced both diagrams at N = {args.n}, v in [{args.v_min}, {args.v_max}]: "
        f"{wall:.1f} s wall ({'1 process' if args.serial else '2 processes'})"
    )
    for family, out in traced.items():
        meta = out["metadata"]
        print(
            f"  {family}: {meta['bench_wall_time']:.1f} s wall, {meta['bench_cpu_time']:.1f} s "
            f"CPU of its process (per-v start {meta['start_wall_time']:.1f} s wall)"
        )
        for name, w in meta["curve_wall_time"].items():
            row = out[name]
            print(
                f"    {name:<22s} {w:6.2f} s  {len(row['v']):3d} points  "
                f"v {row['lower_end_v']}..{row['upper_end_v']}"
            )

    checks = [(f, v, args.n) for f in ("ring", "rod") for v in args.check_v]
    t1 = time.perf_counter()
    located = {}
    if args.located:
        with open(args.located) as fh:
            old = json.load(fh)
        if int(old.get("N", -1)) != args.n:
            raise SystemExit(f"{args.located} is at N = {old.get('N')}, not {args.n}")
        for key, (ans, err, w) in old["located"].items():
            family, v = key.split(":")
            located[(family, float(v))] = (ans, err, w)
        checks = [c for c in checks if (c[0], c[1]) not in located]
    if checks:
        with ProcessPoolExecutor(max_workers=1 if args.serial else 2) as pool:
            for family, v, ans, err, w in pool.map(_locate, checks):
                located[(family, v)] = (ans, err, w)
                print(f"  located {family} v={v}: {w:.1f} s{'  ' + err if err else ''}", flush=True)
    print(
        f"\nper-v location at {len(args.check_v)} v per family: "
        f"{time.perf_counter() - t1:.1f} s wall"
    )
    report = {}
    for family in ("ring", "rod"):
        print(f"\n{family}: |traced - located| at the checked v")
        for name, _ in BOUNDARIES[family]:
            row = traced[family][name]
            diffs, only_traced, only_located = [], [], []
            for v in args.check_v:
                ans, err, _ = located[(family, v)]
                x_loc = ans.get(name) if err is None else None
                x_tr = _traced_at(row, v)
                if x_loc is not None and x_tr is not None:
                    diffs.append((abs(x_tr - x_loc), v))
                elif x_tr is not None:
                    only_traced.append(v if err is None else f"{v} (per-v failed)")
                elif x_loc is not None:
                    only_located.append(v)
            worst = max(diffs) if diffs else (math.nan, None)
            print(f"  {name:<22s} {len(diffs):2d} v compared, max {worst[0]:.2e} (v = {worst[1]})")
            if only_traced:
                print(
                    f"      traced only: {only_traced}; curve ends: {row['lower_end_reason'][:90]}"
                )
            if only_located:
                print(f"      located only: {only_located}")
            report[f"{family}.{name}"] = {
                "compared": len(diffs),
                "max_abs_difference": worst[0],
                "at_v": worst[1],
                "traced_only": only_traced,
                "located_only": only_located,
            }
    kinds = {v: located[("rod", v)][0].get("branch_point_type") for v in args.check_v}
    print(f"\nrod branch point type per v (per-v location): {kinds}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(
                {
                    "N": args.n,
                    "traced": traced,
                    "agreement": report,
                    "wall_time": wall,
                    "located": {f"{f}:{v}": list(a) for (f, v), a in located.items()},
                },
                fh,
                default=str,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
