"""The answers of two pipeline runs side by side: located boundaries and grid labels.

    python bench/compare_runs.py RESULTS_A RESULTS_B [--tol-rod 1e-6] [--tol-ring 1e-6]

RESULTS_A and RESULTS_B are two ``results/`` folders (e.g. the same config run by two
versions of the code).  For each family it prints:

* every located boundary (``<family>_boundaries.nc``, dims v, boundary) at the v both runs
  located it, the largest difference per boundary and the (v, boundary) pairs that differ
  by more than the tolerance, and the pairs located in one run only;
* the grid labels (``<family>_phase.nc``: ``morphology_min`` of the rod, Fig. 2b;
  ``branch_min`` of the ring, Fig. 3c) at the shared grid points: how many points both
  runs decide (a label ≥ 0), how many of those differ, and where.

The exit status is 1 if a boundary differs by more than its tolerance or a label differs
at a point both decide.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import xarray as xr

LABEL = {"rod": ("morphology_min", "ell"), "ring": ("branch_min", "r")}


def _open(folder: Path, name: str) -> xr.Dataset | None:
    path = folder / name
    if not path.exists():
        return None
    with xr.open_dataset(path) as ds:
        return ds.load()


def boundaries(family: str, a: xr.Dataset, b: xr.Dataset, tol: float) -> bool:
    ok = True
    vs = np.intersect1d(np.round(a["v"].values, 10), np.round(b["v"].values, 10))
    names = [
        n for n in a["boundary"].values.astype(str) if n in set(b["boundary"].values.astype(str))
    ]
    print(f"{family} boundaries: {vs.size} shared v, {len(names)} boundaries (tolerance {tol:g})")
    for name in names:
        la = a["location"].sel(boundary=name).sel(v=vs, method="nearest").values
        lb = b["location"].sel(boundary=name).sel(v=vs, method="nearest").values
        both = np.isfinite(la) & np.isfinite(lb)
        only = np.isfinite(la) ^ np.isfinite(lb)
        diff = np.abs(la - lb)[both]
        worst = float(diff.max()) if diff.size else float("nan")
        bad = [
            (float(v), float(x), float(y))
            for v, x, y, g in zip(vs, la, lb, both)
            if g and abs(x - y) > tol
        ]
        ok &= not bad
        text = f"  {name:22s} {int(both.sum()):3d} located in both, max |A-B| {worst:.2e}"
        if only.any():
            text += f"; in one run only at v = {', '.join(f'{v:g}' for v in vs[only])}"
        print(text)
        for v, x, y in bad:
            print(f"    v={v:g}: {x:.10g} against {y:.10g}")
    return ok


def labels(family: str, a: xr.Dataset, b: xr.Dataset) -> bool:
    var, grid = LABEL[family]
    vs = np.intersect1d(np.round(a["v"].values, 10), np.round(b["v"].values, 10))
    xs = np.intersect1d(np.round(a[grid].values, 10), np.round(b[grid].values, 10))
    la = a[var].sel(v=vs, method="nearest").sel({grid: xs}, method="nearest").values
    lb = b[var].sel(v=vs, method="nearest").sel({grid: xs}, method="nearest").values
    decided = (la >= 0) & (lb >= 0)
    differ = decided & (la != lb)
    print(
        f"{family} labels ({var}): {la.size} shared points, {int(decided.sum())} decided "
        f"by both, {int(differ.sum())} differ; undecided in A only "
        f"{int(((la < 0) & (lb >= 0)).sum())}, in B only {int(((lb < 0) & (la >= 0)).sum())}, "
        f"in both {int(((la < 0) & (lb < 0)).sum())}"
    )
    for i, j in zip(*np.nonzero(differ)):
        print(f"    v={vs[i]:g} {grid}={xs[j]:g}: {int(la[i, j])} against {int(lb[i, j])}")
    return not differ.any()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    ap.add_argument("--tol-rod", type=float, default=1e-6)
    ap.add_argument("--tol-ring", type=float, default=1e-6)
    args = ap.parse_args(argv)
    ok = True
    for family, tol in (("rod", args.tol_rod), ("ring", args.tol_ring)):
        ba, bb = (_open(d, f"{family}_boundaries.nc") for d in (args.a, args.b))
        if ba is not None and bb is not None:
            ok &= boundaries(family, ba, bb, tol)
        pa, pb = (_open(d, f"{family}_phase.nc") for d in (args.a, args.b))
        if pa is not None and pb is not None:
            ok &= labels(family, pa, pb)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
