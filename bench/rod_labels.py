"""The Fig. 2b labels of the rod at two resolutions, and where they differ.

    PYTHONPATH=src python bench/rod_labels.py run --n 48 --v 0.6 0.65 ... --ell 2:6:0.25 --out DIR
    PYTHONPATH=src python bench/rod_labels.py compare DIR_A DIR_B

``run`` computes both branches of :func:`vesicle.rod.rod_branches` at each v (one process,
the points of one v in increasing ℓ, as a pipeline job does) and writes
``DIR/v<v>_N<N>.nc``; it prints per v the failed points of each branch (status other
than converged) and the label of every ℓ: the morphology of the lower-energy converged
state, as Fig. 2b decides (:func:`vesicle.sweep.derive`; ties go to the symmetric state).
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

from vesicle.io import status_code, write_netcdf
from vesicle.rod import MORPHOLOGIES, rod_branches

#: one letter per morphology (and "x": nothing converged)
LETTERS = {-1: "x", 0: "f", 1: "e", 2: "s", 3: "a"}
GOOD = status_code("converged")
UNRESOLVED = status_code("unresolved")


def _grid(text: str) -> np.ndarray:
    start, stop, step = (float(t) for t in text.split(":"))
    count = math.floor((stop - start) / step + 1e-9) + 1
    return np.round(start + step * np.arange(count), 10)


def labels(ds: xr.Dataset) -> np.ndarray:
    """Morphology code of the lower-energy converged state per ℓ (-1: none converged, or
    one state unresolved, as :func:`vesicle.sweep.derive` decides); ``ds`` has dims
    (init, ell)."""
    good = ds["status"].values == GOOD
    energy = np.where(good & np.isfinite(ds["energy"].values), ds["energy"].values, np.inf)
    idx = np.argmin(energy, axis=0)
    morph = np.take_along_axis(ds["morphology"].values, idx[None], 0)[0]
    decided = good.any(axis=0) & ~(ds["status"].values == UNRESOLVED).any(axis=0)
    return np.where(decided, morph, -1)


def run(args) -> None:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    ells = _grid(args.ell)
    for v in args.v:
        t0 = time.perf_counter()
        b = rod_branches(v, ells, n=args.n, max_wall_per_point=args.max_wall)
        wall = time.perf_counter() - t0
        ds = xr.concat([b[k] for k in ("symmetric", "asymmetric")], dim="init")
        ds = ds.assign_coords(init=["symmetric", "asymmetric"])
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
