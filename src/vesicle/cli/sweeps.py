"""The sweep subcommands ``sweep`` and ``located-boundaries``: the pipeline's computations
of several reduced volumes from the command line, each written as one netCDF file.

``sweep FAMILY --v V.. --grid G --out F.nc`` computes the branch file of every v (and c0)
and writes the grid dataset read from them (dims c0, v, ell or r, init, s;
:func:`vesicle.pipeline.sweep.sweep`, docs/pipeline.md); ``located-boundaries FAMILY --v
V.. --out F.nc`` writes the phase boundaries located on the branches of each v (dims v,
boundary; :func:`vesicle.pipeline.located_boundaries.boundary_curves`).  The flags are
checked in :mod:`vesicle.cli.checks`.
"""

from __future__ import annotations

import json
import logging
import sys

import numpy as np

from vesicle.cli.checks import _grid_values, integer, number
from vesicle.pipeline.families import FILAMENTS

__all__ = ["add_parsers", "located_boundaries", "sweep"]


def add_parsers(sub) -> None:
    """The ``sweep`` and ``located-boundaries`` subparsers of ``sub``."""
    s = sub.add_parser("sweep", help="a phase-diagram grid over several v, into one file")
    s.add_argument("family", choices=sorted(FILAMENTS))
    s.add_argument(
        "--grid",
        required=True,
        metavar="GRID",
        help="rod lengths or ring radii: start:stop:step or a comma-separated list",
    )
    s.add_argument("--inits", nargs="+", default=None, help="initial shapes (default: all)")
    s.add_argument(
        "--c0",
        type=number("--c0"),
        nargs="+",
        default=[0.0],
        help="spontaneous curvatures C0 R0 (default 0)",
    )
    s.add_argument("--scheduler-address", default=None, help="a dask.distributed scheduler")
    s.add_argument(
        "--scheduler", default="threads", choices=("threads", "processes", "synchronous")
    )
    s.add_argument("--workers", type=integer("--workers"), default=1, help="Dask workers")
    _add_common(s)
    b = sub.add_parser(
        "located-boundaries", help="the phase boundaries located at several v, into one file"
    )
    b.add_argument("family", choices=sorted(FILAMENTS))
    _add_common(b)


def _add_common(p) -> None:
    p.add_argument(
        "--v", type=number("--v"), nargs="+", required=True, help="reduced volumes in (0, 1]"
    )
    p.add_argument("--n", type=integer("--n"), default=120, help="grid intervals, even")
    p.add_argument("--tol", type=number("--tol"), default=1e-8, help="steady-state tolerance")
    p.add_argument(
        "--max-wall", type=number("--max-wall"), default=1800.0, help="seconds per branch file"
    )
    p.add_argument("--ring-model", default=None, help="ring: pinned (default), area, sliding")
    p.add_argument("--out", required=True, help="the netCDF file to write")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")


def sweep(args) -> dict:
    """``vesicle sweep``: the grid dataset of the branch files of every --v and --c0 (the
    branch jobs' progress logged to stderr)."""
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    from vesicle.pipeline.sweep import sweep as run_sweep

    ds = run_sweep(
        args.family,
        args.v,
        _grid_values(args.grid),
        args.inits,
        n=args.n,
        tol=args.tol,
        max_wall=args.max_wall,
        scheduler_address=args.scheduler_address,
        scheduler=args.scheduler,
        workers=args.workers,
        ring_model=args.ring_model,
        c0=args.c0,
    )
    return _written(ds, args)


def located_boundaries(args) -> dict:
    """``vesicle located-boundaries``: the boundaries located at every --v, into one file
    (a v whose branch computation fails is recorded with status ``failed`` and its message,
    and counted in the summary; the command's exit status stays 0)."""
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    from vesicle.pipeline.located_boundaries import boundary_curves

    ds = boundary_curves(
        args.family,
        args.v,
        args.n,
        tol=args.tol,
        max_wall=args.max_wall,
        ring_model=args.ring_model,
    )
    return _written(ds, args)


def _written(ds, args) -> dict:
    """Write ``ds`` to ``--out`` with the command line as an attribute; the file written
    and the count of each status over its points."""
    from vesicle.model.datasets import write_netcdf

    out = args.out
    ds.attrs["command"] = json.dumps(["vesicle", *getattr(args, "argv", sys.argv[1:])])
    write_netcdf(ds, out)
    status = ds["status"]
    meanings = str(status.attrs.get("flag_meanings", "")).split()
    codes, counts = np.unique(status.values, return_counts=True)
    named = {
        (meanings[int(c)] if 0 <= int(c) < len(meanings) else str(int(c))): int(k)
        for c, k in zip(codes, counts)
    }
    return {"out": out, "points": int(status.size), "status": named}
