"""The Fig. 2b labels of the rod at two resolutions, and where they differ.

    PYTHONPATH=src python bench/rod_labels.py run --n 48 --v 0.6 0.65 ... --ell 2:6:0.25 --out DIR
    PYTHONPATH=src python bench/rod_labels.py compare DIR_A DIR_B

``run`` computes the rod's branch file of each v with the grid's ℓ as targets
(:func:`vesicle.filaments.rod.branches.compute`, one process, as a pipeline branch job does), reads
the symmetric and asymmetric states at each ℓ from it (:func:`vesicle.filaments.rod.branches.grid`)
and writes them as ``DIR/v<v>_N<N>.nc`` (dims init, ell); it prints per v the failed
points of each init (status other than converged) and the label of every ℓ: the
morphology of the lower-energy converged state, as Fig. 2b decides
(``morphology_min`` of :func:`vesicle.pipeline.sweep.derive`; ties go to the symmetric state).
``--max-wall`` is the wall-time budget per ℓ of the grid (the branch file's budget is
that times the number of ℓ).
``compare`` prints the labels of two runs at their shared (v, ℓ) and counts the
differences.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
import xarray as xr

from vesicle.filaments.rod import BRANCH_INITS, MORPHOLOGIES
from vesicle.filaments.rod import branches as rod_branches
from vesicle.model.datasets import status_code, write_netcdf
from vesicle.pipeline import sweep

#: one letter per morphology (and "x": nothing converged)
LETTERS = {-1: "x", 0: "f", 1: "e", 2: "s", 3: "a"}
GOOD = status_code("converged")


def _grid(text: str) -> np.ndarray:
    start, stop, step = (float(t) for t in text.split(":"))
    count = math.floor((stop - start) / step + 1e-9) + 1
    return np.round(start + step * np.arange(count), 10)


def labels(ds: xr.Dataset) -> np.ndarray:
    """Morphology code of the lower-energy converged state per ℓ (-1: none converged, or
    one state unresolved): ``morphology_min`` of :func:`vesicle.pipeline.sweep.derive`; ``ds`` has
    dims (init, ell) and the attribute ``v``."""
    piece = ds[["energy", "status", "morphology"]].expand_dims(v=[float(ds.attrs["v"])])
    return sweep.derive(piece, "rod", {})["morphology_min"].isel(v=0).values


def run(args) -> None:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    ells = _grid(args.ell)
    for v in args.v:
        t0 = time.perf_counter()
        branches = rod_branches.compute(
            v, n=args.n, targets=ells, max_wall=args.max_wall * len(ells)
        )
        b = rod_branches.grid(branches, ells, BRANCH_INITS)
        wall = time.perf_counter() - t0
        ds = xr.concat([b[k] for k in BRANCH_INITS], dim="init", combine_attrs="drop")
        ds = ds.assign_coords(init=list(BRANCH_INITS))
        ds.attrs = {"v": v, "N": args.n, "wall_time": wall}
        write_netcdf(ds, out / f"v{v:g}_N{args.n}.nc")
        fails = {k: int((b[k]["status"].values != GOOD).sum()) for k in b}
        src = b["asymmetric"].get("one_tube_source")
        src_s = "".join(str(int(s)) for s in src.values) if src is not None else "-"
        lab = "".join(LETTERS[int(m)] for m in labels(ds))
        print(
            f"v={v:g} N={args.n} {wall:6.1f} s  failed sym {fails['symmetric']:2d} "
            f"asym {fails['asymmetric']:2d}  labels {lab}  source {src_s}",
            flush=True,
        )


def _name(code) -> str:
    return MORPHOLOGIES[int(code)] if code >= 0 else "none"


def _load(directory: str) -> dict[float, xr.Dataset]:
    out = {}
    for path in sorted(Path(directory).glob("v*_N*.nc")):
        with xr.open_dataset(path) as ds:
            ds = ds.load()
        out[round(float(ds.attrs["v"]), 10)] = ds
    return out


def compare(args) -> None:
    """Labels of two runs at their shared (v, ℓ): the differences where both have a
    converged state, and the points where one has none (failed or unresolved)."""
    a, b = _load(args.a), _load(args.b)
    total = both = differ = none_a = none_b = 0
    for v in sorted(set(a) & set(b)):
        ea, eb = a[v]["ell"].values, b[v]["ell"].values
        shared = np.array([e for e in ea if np.any(np.abs(eb - e) < 1e-9)])
        la = labels(a[v].sel(ell=shared))
        lb = labels(b[v].sel(ell=shared, method="nearest"))
        good = (la >= 0) & (lb >= 0)
        bad = [
            (float(e), _name(x), _name(y))
            for e, x, y, g in zip(shared, la, lb, good)
            if g and x != y
        ]
        total += shared.size
        both += int(good.sum())
        differ += len(bad)
        none_a += int((la < 0).sum())
        none_b += int((lb < 0).sum())
        print(
            f"v={v:g}: {''.join(LETTERS[int(x)] for x in la)} | "
            f"{''.join(LETTERS[int(x)] for x in lb)}  {len(bad)} differ {bad}"
        )
    print(
        f"{total} shared points; {differ} of the {both} where both have a converged state "
        f"differ; no converged state (failed or unresolved): {none_a} in A, {none_b} in B"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--v", type=float, nargs="+", required=True)
    r.add_argument("--ell", default="2:6:0.25")
    r.add_argument("--n", type=int, default=48)
    r.add_argument("--max-wall", type=float, default=30.0)
    r.add_argument("--out", required=True)
    c = sub.add_parser("compare")
    c.add_argument("a")
    c.add_argument("b")
    args = parser.parse_args()
    run(args) if args.cmd == "run" else compare(args)


if __name__ == "__main__":
    main()
