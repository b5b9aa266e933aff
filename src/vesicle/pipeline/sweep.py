r"""Phase-diagram sweeps: one branch computation per (family, v), Dask over the v, and the
grid datasets read from the branch files (:func:`sweep`, the command line), with the summary
of a sweep (:func:`summarize`, :func:`format_summary`).

A sweep of a family (:mod:`vesicle.pipeline.families`: ``rod`` in (v, ℓ), Fig. 2b; ``ring`` in
(v, r), Fig. 3c) is made of three steps, each a module of its own whose public names are
importable from here too:

* the branch jobs (:mod:`vesicle.pipeline.branch_jobs`): at every reduced volume the family's
  branch file once (:func:`compute_branches`), the jobs mapped with Dask by
  :func:`run_branches`; a computation that raises is recorded as a failed branch file and
  the sweep goes on;
* the grid pieces (:mod:`vesicle.pipeline.grid_pieces`): :func:`grid_piece` reads one v's piece
  of the grid dataset from its branch file, :func:`assemble` joins the pieces into one Dataset
  with dims ``(v, <grid>, init[, s])``; ring radii outside the geometric limits
  (:func:`vesicle.model.limits.ring_limits`) are recorded as ``infeasible``;
* the phase dataset (:mod:`vesicle.pipeline.phase_diagram`): :func:`derive` adds the
  lowest-energy state of Eq. 1 at each point and the special points of
  :mod:`vesicle.filaments.special_points` per v; the spontaneous curvature c0 of Eq. 1 is a
  leading dimension ``c0`` (:func:`stack_c0`, :func:`at_c0`), one branch computation per
  (family, v, c0).

Command line (for scripts; the Snakemake workflow calls the same functions)::

    vesicle sweep rod --v 0.7 0.8 --grid 2:6:0.25 --n 48 --out rod.nc
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from numbers import Real

import numpy as np
import xarray as xr

from vesicle.errors import ParameterError
from vesicle.model.datasets import STATUS_FLAGS, provenance
from vesicle.pipeline.branch_jobs import (
    BranchTask,
    compute_branches,
    describe,
    failed_branches,
    grid_from_spec,
    is_failed,
    ring_model_of,
    ring_options,
    run_branches,
    tasks_for,
)
from vesicle.pipeline.families import FAMILIES as FAMILIES
from vesicle.pipeline.grid_pieces import assemble, grid_piece
from vesicle.pipeline.phase_diagram import (
    C0_INDEPENDENT,
    at_c0,
    branch_c0,
    derive,
    phase_dataset,
    special_points_of,
    stack_c0,
)

__all__ = [
    "C0_INDEPENDENT",
    "BranchTask",
    "assemble",
    "at_c0",
    "branch_c0",
    "compute_branches",
    "derive",
    "describe",
    "failed_branches",
    "format_summary",
    "grid_from_spec",
    "grid_piece",
    "is_failed",
    "phase_dataset",
    "ring_model_of",
    "ring_options",
    "run_branches",
    "special_points_of",
    "stack_c0",
    "summarize",
    "sweep",
    "sweep_attrs",
    "tasks_for",
]

log = logging.getLogger("vesicle.pipeline.sweep")


def sweep_attrs(family: str, n: int, tol: float, max_wall: float, **extra) -> dict:
    """Global attributes of a sweep file: :func:`vesicle.model.datasets.provenance` with the family,
    N, the tolerance and the wall budget of a branch computation, and ``extra``."""
    return provenance(
        family=family,
        method=f"vesicle.{family}_branches.compute, grid read by vesicle.{family}_branches.grid",
        N=n,
        tol=tol,
        max_wall=max_wall,
        **extra,
    )


# --------------------------------------------------------------------------- summary


def summarize(ds: xr.Dataset) -> dict:
    """Point count, count per status and the median wall time per computed point."""
    codes = np.asarray(ds["status"].values).ravel()
    counts = {name: int((codes == i).sum()) for i, name in enumerate(STATUS_FLAGS)}
    wall = np.asarray(ds["wall_time"].values, dtype=float).ravel() if "wall_time" in ds else []
    wall = wall[np.isfinite(wall)] if len(wall) else np.array([])
    bw = (
        np.asarray(ds["branch_wall_time"].isel(init=0).values, float).ravel()
        if "branch_wall_time" in ds
        else []
    )
    return {
        "branches": int(ds.sizes.get("v", 1) * ds.sizes.get("c0", 1)),
        "points": int(codes.size),
        "status": counts,
        "median_wall_per_point": float(np.median(wall)) if wall.size else math.nan,
        "total_branch_wall": float(np.nansum(bw)) if len(bw) else math.nan,
    }


def format_summary(summary: Mapping, label: str = "sweep") -> str:
    status = ", ".join(f"{n} {k}" for k, n in summary["status"].items() if n)
    return (
        f"{label}: {summary['branches']} branch files, {summary['points']} points ({status}); "
        f"median wall time per point {summary['median_wall_per_point']:.3g} s; "
        f"branch wall time total {summary['total_branch_wall']:.1f} s"
    )


# --------------------------------------------------------------------------- convenience


def sweep(
    family: str,
    vs: Iterable[float],
    grid: Sequence[float] | Mapping[str, float],
    inits: Iterable[str] | None = None,
    *,
    n: int = 120,
    tol: float = 1e-8,
    max_wall: float = 1800.0,
    compute: Callable | None = None,
    scheduler_address: str | None = None,
    scheduler: str = "threads",
    workers: int = 1,
    progress: bool | None = None,
    branch_files: list | None = None,
    ring_model: str | None = None,
    c0: float | Sequence[float] = 0.0,
) -> xr.Dataset:
    """Run a whole sweep and return the assembled, derived Dataset (dims ``(v, <grid>,
    init[, s])``, and ``c0`` leading when ``c0`` is a list); logs the point count and the
    median wall time per point.
    ``branch_files``, if a list, receives the branch files.  ``ring_model``: the ring's
    model (:mod:`vesicle.model.ring_models`; default pinned), for the ring only, recorded as the
    attribute ``ring_model``.  ``c0``: the spontaneous curvature, or a list of them (one
    branch computation per (v, c0))."""
    from vesicle.errors import check_range
    from vesicle.pipeline.config import C0_MAX

    values = grid_from_spec(grid)
    extra = ring_options(family, ring_model)
    inits = None if inits is None else list(inits)
    if family == "ring" and inits is not None and "asymmetric" in inits:
        extra["asymmetric"] = True
    c0s = [c0] if isinstance(c0, Real) else list(c0)
    if not c0s:
        raise ParameterError("c0", c0, "must hold at least one spontaneous curvature")
    c0s = [check_range("c0", c, -C0_MAX, C0_MAX) + 0.0 for c in c0s]
    if len(set(c0s)) < len(c0s):
        raise ParameterError("c0", c0, "must not repeat a value")
    tasks = [
        task
        for c in c0s
        for task in tasks_for(family, vs, values, n=n, tol=tol, max_wall=max_wall, c0=c, **extra)
    ]
    files = run_branches(
        tasks,
        compute=compute,
        scheduler_address=scheduler_address,
        scheduler=scheduler,
        workers=workers,
        progress=progress,
    )
    if branch_files is not None:
        branch_files.extend(files)
    for task, f in zip(tasks, files):  # a failed file without the attribute: its task's c0
        f.attrs.setdefault("c0", float(dict(task.options).get("c0", 0.0)))
    ds = phase_dataset(family, files, values, inits)
    if isinstance(c0, Real):  # one c0: the dataset of that c0, without the dimension
        ds = at_c0(ds)
    model = {"ring_model": ring_model_of(files)} if family == "ring" else {}
    ds.attrs.update(sweep_attrs(family, n, tol, max_wall, **model))
    log.info(format_summary(summarize(ds), f"sweep {family}"))
    return ds
