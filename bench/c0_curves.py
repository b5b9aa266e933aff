"""The (c0, ℓ) and (c0, r) diagrams of docs/rod.md and docs/ring.md: the boundaries at one
v traced in the spontaneous curvature c0, against the branch files of each c0.

    PYTHONPATH=src python bench/c0_curves.py [--family rod ring] [--v 0.7] [--n 120]
        [--c0 -1 -0.5 0 0.5 1 1.5 2] [--out DIR]

For every family it computes the branch file at v and each c0 of the grid
(:func:`vesicle.pipeline.traced_boundaries.branch_file_at`, as the workflow's branch jobs without
targets), traces the boundaries in c0 from c0 = 0 over the range of the grid
(:func:`vesicle.pipeline.traced_boundaries.traced_in_c0`), writes the curves as netCDF into
``--out`` (default ``bench/out``) and prints, per boundary, the traced value at each grid
c0, the largest difference to the value located on that c0's branch file, and the slope
d(location)/dc0 at c0 = 0 (the curve's central difference over its neighbouring points).
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from vesicle.model.datasets import write_netcdf
from vesicle.pipeline import traced_boundaries as tb


def slope_at(c0: np.ndarray, x: np.ndarray, at: float = 0.0) -> float:
    """d x / d c0 at ``at`` from the two points of the curve on either side of it."""
    below = np.flatnonzero(c0 < at - 1e-12)
    above = np.flatnonzero(c0 > at + 1e-12)
    if not below.size or not above.size:
        return math.nan
    i, j = below[np.argmax(c0[below])], above[np.argmin(c0[above])]
    return float((x[j] - x[i]) / (c0[j] - c0[i]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--family", nargs="+", default=["rod", "ring"], choices=["rod", "ring"])
    ap.add_argument("--v", type=float, default=0.7)
    ap.add_argument("--n", type=int, default=120)
    ap.add_argument("--c0", type=float, nargs="+", default=[-1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0])
    ap.add_argument("--tol", type=float, default=1e-8)
    ap.add_argument("--out", type=Path, default=Path("bench/out"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    grid = sorted(args.c0)
    for family in args.family:
        t0 = time.perf_counter()
        files = {
            c0: tb.branch_file_at(family, args.v, args.n, args.tol, 1800.0, c0=c0) for c0 in grid
        }
        t1 = time.perf_counter()
        ds = tb.traced_in_c0(
            family, args.v, (grid[0], grid[-1]), args.n, args.tol, grid=grid, branches=files
        )
        t2 = time.perf_counter()
        write_netcdf(ds, args.out / f"{family}_c0_curves_N{args.n}.nc")
        print(
            f"\n{family}, v = {args.v:g}, N = {args.n}: branch files {t1 - t0:.0f} s, "
            f"tracing {t2 - t1:.0f} s\n"
        )
        print(
            "| boundary | " + " | ".join(f"c0 = {c:g}" for c in grid) + " | max diff | slope at 0 |"
        )
        print("|---" * (len(grid) + 3) + "|")
        for i, name in enumerate(ds["boundary"].values):
            k = int(ds["curve_points"].values[i])
            c0 = ds["c0"].values[i, :k]
            x = ds["location"].values[i, :k]
            per = ds["per_c0_location"].values[i, :k]
            cells = []
            for g in grid:
                hit = np.flatnonzero(np.abs(c0 - g) < 1e-9)
                cells.append(f"{x[hit[0]]:.6f}" if hit.size else "—")
            diff = np.abs(x - per)
            worst = f"{np.nanmax(diff):.1e}" if np.isfinite(diff).any() else "—"
            s = slope_at(c0, x)
            slope = "—" if not math.isfinite(s) else f"{s:+.4f}"
            print(f"| {name} | " + " | ".join(cells) + f" | {worst} | {slope} |")
            ends = (str(ds["lower_end_reason"].values[i]), str(ds["upper_end_reason"].values[i]))
            if not all(e.startswith("end of the range") for e in ends):
                print(f"|   ends: {ends[0][:70]} / {ends[1][:70]} |")


if __name__ == "__main__":
    main()
