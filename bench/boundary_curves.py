"""Benchmark: the boundary curves of Figs. 2b and 3c traced in v, and the check against
per-v location.

    PYTHONPATH=src python bench/boundary_curves.py --n 120 [--check-v 0.5 0.6 ...] \
        [--serial] [--json out.json]

1. Traces both diagrams (vesicle.pipeline.traced_boundaries.traced_boundaries, rod and ring) over
   v in [--v-min, --v-max] at N = --n, the two families in two processes (2 cores), and
   prints the wall time of the whole, of each family (its per-v start and its curves) and
   of each curve.
2. Locates the boundaries per v (vesicle.filaments.phase_boundaries.rod_boundaries,
ring_boundaries) at
   the --check-v volumes (default: every v of the paper grid, 0.5, 0.525, ..., 0.95; a
   subset if that is too slow), two at a time, and prints, per boundary, the largest
   |traced − located| over the volumes where both exist, and the volumes where only one
   of them has a value (with the reason the curve gives).  A difference above
   vesicle.pipeline.traced_boundaries.AGREE_TOL is two special points, not an error of either (the
   per-v definition, e.g. "the first force zero past the force-free shape", has moved to
   another zero; the workflow cuts the curve there and reads those volumes per v): for
   each such v the branch file is computed again and the stored special point nearest to
   the traced value is printed (its source, kind, name and distance), and the largest
   difference over the other volumes is printed beside the overall one.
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
    from vesicle.pipeline.traced_boundaries import to_json, traced_boundaries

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
    from vesicle.filaments import phase_boundaries as boundaries

    t0 = time.perf_counter()
    try:
        fn = boundaries.rod_boundaries if family == "rod" else boundaries.ring_boundaries
        ans = fn(v, n)
        err = None
    except Exception as exc:  # recorded and reported: a v the per-v location cannot do
        ans, err = {}, f"{type(exc).__name__}: {exc}"
    return family, v, ans, err, time.perf_counter() - t0


def _nearest_stored(family: str, v: float, n: int, x: float) -> dict:
    """The special point stored in the family's branch file at v (as
    vesicle.filaments.phase_boundaries
    computes it) whose parameter is nearest to x: source, kind, name, value, distance."""
    import numpy as np

    from vesicle.filaments import branch_file
    from vesicle.pipeline.traced_boundaries import branch_file_at

    ds = branch_file_at(family, v, n, 1e-8)
    kinds = [k for k in branch_file.KINDS if k not in ("free", "step", "bound", "target")]
    idx = branch_file.select(ds, None, kinds)
    if idx.size == 0:
        return {}
    par = ds[ds.attrs["parameter"]].values[idx]
    i = int(idx[np.argmin(np.abs(par - x))])
    value = float(ds[ds.attrs["parameter"]].values[i])
    return {
        "source": str(ds["source"].values[i]),
        "kind": str(ds["kind"].values[i]),
        "name": str(ds["name"].values[i]),
        "value": value,
        "distance": abs(value - x),
    }


def _traced_at(row: dict, v: float) -> float | None:
    for a, b in zip(row["v"], row["location"]):
        if abs(a - v) < 1e-9:
            return b
    return None


def main(argv=None) -> int:
    from vesicle.pipeline.traced_boundaries import AGREE_TOL, BOUNDARIES, PAPER_GRID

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
            same = [d for d in diffs if d[0] <= AGREE_TOL]
            worst_same = max(same) if same else (math.nan, None)
            print(f"  {name:<22s} {len(diffs):2d} v compared, max {worst[0]:.2e} (v = {worst[1]})")
            other = []
            for d, v in sorted(diffs, key=lambda a: a[1]):
                if d <= AGREE_TOL:
                    continue
                x_tr = _traced_at(row, v)
                near = _nearest_stored(family, v, args.n, x_tr)
                other.append(
                    {
                        "v": v,
                        "located": located[(family, v)][0].get(name),
                        "traced": x_tr,
                        **{f"stored_{k}": val for k, val in near.items()},
                    }
                )
                print(
                    f"      v = {v}: another special point per v ({other[-1]['located']:.10g}, "
                    f"traced {x_tr:.10g}); stored nearest the traced: {near.get('source')} "
                    f"{near.get('kind')} {near.get('name')} at {near.get('value', math.nan):.10g}"
                    f" (|d| = {near.get('distance', math.nan):.1e})"
                )
            if other:
                print(
                    f"      max over the {len(same)} v on the same point: {worst_same[0]:.2e} "
                    f"(v = {worst_same[1]})"
                )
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
                "max_abs_difference_same_point": worst_same[0],
                "at_v_same_point": worst_same[1],
                "another_point": other,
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
