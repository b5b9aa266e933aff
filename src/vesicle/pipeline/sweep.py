r"""Phase-diagram sweeps: one branch computation per (family, v), Dask over the v, and the
grid datasets read from the branch files.

A sweep of a family (:mod:`vesicle.pipeline.families`: ``rod`` in (v, ℓ), ``ring`` in (v, r))
computes, at every reduced volume, the family's branch file once
(:func:`compute_branches`: :func:`vesicle.filaments.rod.branches.compute` or
:func:`vesicle.filaments.ring.branches.compute`, every branch of that v by the continuation engine
with a state solved at each grid value); the branch computations are independent, so they
are the unit of parallel work, mapped by :func:`run_branches` with the local Dask
scheduler (threads, processes or synchronous; one worker by default, so that a
``snakemake -j N`` run does not nest parallelism) or, given a scheduler address, on a
``dask.distributed`` cluster, with a progress bar and one log line per finished branch
file.  A computation that raises is recorded as a failed branch file (its message kept)
and the sweep goes on.

:func:`grid_piece` reads one v's piece of the grid dataset from its branch file (the
family's ``grid``: at each grid value the state each init follows, as the engine solved
it there; statuses :data:`vesicle.model.datasets.STATUS_FLAGS`), :func:`assemble` joins the pieces
with xarray into one Dataset with dims ``(v, <grid>, init[, s])``, :func:`derive` adds the
phase-diagram quantities (the lowest-energy state at each point, and the special points of
:mod:`vesicle.filaments.special_points` read from the branch files) and :func:`summarize` counts
the points and gives the median wall time per point.

Spontaneous curvature c0 (Eq. 1) is a third axis: one branch computation per
(family, v, c0) (the option ``c0`` of :class:`BranchTask`, recorded as the attribute
``c0`` of its branch file), the pieces of one c0 assembled and derived as above, and the
datasets of the c0 joined by :func:`stack_c0` along a leading dimension ``c0`` (length one
for a sweep at one c0): dims ``(c0, v, <grid>, init[, s])``, the per-v quantities
``(c0, v)``; :func:`at_c0` takes one c0 back out (the dataset of a sweep at one c0,
without the dimension, also of a file written before c0 was an axis).  A c0 at which a
branch computation fails is recorded as its failed branch file, as a failed v.

Ring radii outside the geometric limits :math:`[r_{\min}(v), r_{\max}(v)]`
(:func:`vesicle.model.limits.ring_limits`) are not computed and are recorded as ``infeasible``.

Command line (for scripts; the Snakemake workflow calls the same functions)::

    python -m vesicle.pipeline.sweep rod --v 0.7 0.8 --grid 2:6:0.25 --n 48 --out rod.nc
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from numbers import Real

import numpy as np
import xarray as xr

from vesicle.errors import ParameterError
from vesicle.model import limits
from vesicle.model.datasets import STATUS_FLAGS, jsonable, provenance, status_attrs, status_code
from vesicle.model.variables import VARIABLES
from vesicle.model.variables import attrs as var_attrs
from vesicle.pipeline.families import FAMILIES, FILAMENTS

__all__ = [
    "C0_INDEPENDENT",
    "BranchTask",
    "assemble",
    "at_c0",
    "branch_c0",
    "compute_branches",
    "derive",
    "format_summary",
    "grid_from_spec",
    "grid_piece",
    "main",
    "phase_dataset",
    "ring_model_of",
    "ring_options",
    "run_branches",
    "stack_c0",
    "summarize",
    "sweep",
    "tasks_for",
]

log = logging.getLogger("vesicle.pipeline.sweep")

#: statuses counted as a usable equilibrium
_GOOD = status_code("converged")

#: variables of a phase or boundary dataset that depend on v alone (not on c0): the
#: geometric limits, which :func:`stack_c0` keeps without the c0 dimension
C0_INDEPENDENT = ("ell_capped_cylinder", "r_min_geom", "r_max_geom", "boundary_long_name")

#: fill values of integer variables at points that were not computed
_INT_FILL = {"morphology": -1, "branch": -1, "stable": -1, "steps": -1}


@dataclass(frozen=True)
class BranchTask:
    """The branch computation of one family at one v: ``options`` are the keyword
    arguments of the family's ``compute`` (``n``, ``tol``, ``max_wall``, ...) as sorted
    ``(key, value)`` pairs, ``targets`` the parameter values solved on every branch."""

    family: str
    v: float | None
    targets: tuple[float, ...] = ()
    options: tuple[tuple[str, object], ...] = ()

    @property
    def label(self) -> str:
        if self.v is None:
            return f"{self.family} p={dict(self.options).get('pressure')}"
        return f"{self.family} v={self.v:g}"


def grid_from_spec(spec: Sequence[float] | Mapping[str, float]) -> np.ndarray:
    """Grid values from a list or from ``{start, stop, step}`` (``stop`` included when it
    falls on the grid), rounded to 10 decimals so that paths and coordinates are clean."""
    if isinstance(spec, Mapping):
        start, stop, step = (float(spec[k]) for k in ("start", "stop", "step"))
        if step <= 0 or stop < start:
            raise ValueError(f"grid needs step > 0 and stop >= start, got {dict(spec)}")
        count = math.floor((stop - start) / step + 1e-9) + 1
        values = start + step * np.arange(count)
    else:
        values = np.asarray(list(spec), dtype=float)
    values = np.round(values, 10)
    if values.size == 0 or not np.all(np.isfinite(values)):
        raise ValueError(f"grid must hold finite values, got {spec!r}")
    if np.any(np.diff(values) <= 0):
        raise ValueError(f"grid values must increase strictly, got {values.tolist()}")
    return values


def tasks_for(family: str, vs: Iterable[float], targets=(), **options) -> list[BranchTask]:
    """One task per v; ``None`` options are left out."""
    if family not in FILAMENTS:
        raise ValueError(f"unknown family {family!r}: must be one of {', '.join(FILAMENTS)}")
    opts = tuple(sorted((k, val) for k, val in options.items() if val is not None))
    tgt = tuple(float(t) for t in np.round(np.asarray(list(targets), float), 10))
    return [BranchTask(family, float(v), tgt, opts) for v in vs]


# --------------------------------------------------------------------------- one v


def _family_module(family: str):
    from vesicle.filaments.ring import branches as ring_branches
    from vesicle.filaments.rod import branches as rod_branches

    return {"rod": rod_branches, "ring": ring_branches}[family]


def failed_branches(task: BranchTask, message: str, wall: float = math.nan) -> xr.Dataset:
    """The branch file of a computation that produced nothing: no state, the message (and
    the options of the computation; a ring's ``model`` as ``ring_model``, as in a branch
    file that did not fail)."""
    options = dict(task.options)
    if task.family == "ring" and "model" in options:
        options["ring_model"] = options.pop("model")
    if "asymmetric" in options:
        options["asymmetric"] = int(bool(options["asymmetric"]))
    return xr.Dataset(
        coords={
            "point": ("point", np.zeros(0, int), var_attrs("point")),
            "s": ("s", np.zeros(0, int), var_attrs("s")),
        },
        attrs=provenance(
            family=task.family,
            v=task.v,
            failed=1,
            message=message,
            wall_time_total=wall,
            parameter=FAMILIES[task.family].parameter,
            **options,
        ),
    )


def compute_branches(task: BranchTask, compute: Callable | None = None) -> xr.Dataset:
    """The branch file of ``task`` (``compute(v, targets=..., **options)``, by default the
    family's :func:`compute`).  Never raises for a failure of the computation: the
    exception is logged and a failed branch file (:func:`failed_branches`) returned."""
    t0 = time.perf_counter()
    fn = compute or _family_module(task.family).compute
    try:
        ds = fn(task.v, targets=task.targets, **dict(task.options))
        return ds.load()
    except Exception as exc:
        message = f"{type(exc).__name__}: {exc}"
        log.error("%s failed: %s\n%s", task.label, message, traceback.format_exc())
        return failed_branches(task, message, time.perf_counter() - t0)


def is_failed(ds: xr.Dataset) -> bool:
    return bool(int(ds.attrs.get("failed", 0)))


def ring_model_of(files: Iterable[xr.Dataset]) -> str:
    """The one ring model of the ring branch files ``files`` (their ``ring_model``
    attribute; :mod:`vesicle.model.ring_models`), a ValueError if they hold several: a phase
    diagram or a boundary curve is that of one model."""
    from vesicle.model.ring_models import DEFAULT

    models = {str(f.attrs.get("ring_model", DEFAULT)) for f in files}
    if len(models) > 1:
        raise ValueError(f"ring branch files of different ring models: {sorted(models)}")
    return models.pop() if models else DEFAULT


def branch_c0(ds: xr.Dataset) -> float:
    """The spontaneous curvature of a branch file (its attribute ``c0``; 0 if absent, as in
    a failed branch file of a c0 = 0 task)."""
    return float(ds.attrs.get("c0", 0.0)) + 0.0


def stack_c0(parts: Mapping[float, xr.Dataset]) -> xr.Dataset:
    """The datasets of one family at each c0 (c0 → dataset, all on the same v and grid)
    joined along a leading dimension ``c0`` (sorted; its coordinate with the units and
    long name of :mod:`vesicle.model.variables`); the variables of :data:`C0_INDEPENDENT` keep
    their dims; the attributes are those of the c0 = 0 dataset (else the first)."""
    if not parts:
        raise ValueError("no datasets to stack along c0")
    c0s = sorted(parts)
    first = parts[0.0] if 0.0 in parts else parts[c0s[0]]
    shared = [k for k in C0_INDEPENDENT if k in first.variables]
    datasets = [parts[c].drop_vars(shared).expand_dims(c0=[c]) for c in c0s]
    ds = xr.concat(datasets, dim="c0", join="outer", combine_attrs="drop_conflicts")
    for name in shared:
        ds[name] = first[name]
    ds["c0"].attrs.update(var_attrs("c0"))
    ds.attrs = dict(first.attrs)
    order = ["c0", *first.dims]
    ds = ds.transpose(*[d for d in order if d in ds.dims], ...)
    for name in ("status", *_INT_FILL):
        if name in ds and ds[name].dtype.kind == "f":  # outer join of differing grids
            ds[name] = ds[name].fillna(_fill_value(first[name], name)).astype(first[name].dtype)
    return ds


def at_c0(ds: xr.Dataset, c0: float | None = None) -> xr.Dataset:
    """The dataset of one c0 of a phase or boundary dataset, without the c0 dimension.

    ``c0`` None: the dataset's only c0 (a ParameterError if it has several); a dataset
    without the dimension (one c0, or written before c0 was an axis) is returned as it is,
    and only c0 = its attribute ``c0`` (default 0) is valid for it.  The value must be one
    of the dataset's c0 (to 1e-9)."""

    if "c0" not in ds.dims:
        have = [float(ds.attrs.get("c0", 0.0))]
        if c0 is not None and abs(float(c0) - have[0]) > 1e-9:
            raise ParameterError("c0", c0, f"must be one of the file's c0: {have}")
        return ds
    values = [float(x) for x in ds["c0"].values]
    if c0 is None:
        if len(values) > 1:
            raise ParameterError("c0", None, f"must be given: the file holds c0 = {values}")
        return ds.isel(c0=0, drop=False).drop_vars("c0").assign_attrs(c0=values[0])
    hit = [i for i, x in enumerate(values) if abs(x - float(c0)) <= 1e-9]
    if not hit:
        raise ParameterError("c0", c0, f"must be one of the file's c0: {values}")
    return ds.isel(c0=hit[0]).drop_vars("c0").assign_attrs(c0=values[hit[0]])


def grid_piece(
    family: str,
    branches: xr.Dataset,
    grid: Sequence[float],
    inits: Sequence[str] | None = None,
) -> xr.Dataset:
    """One v's piece of the family's grid dataset, dims ``(v, init, <grid>[, s])`` with
    ``v`` of length one, read from its branch file (module docstring); a failed branch
    file gives status ``failed`` at every point (``branch_message`` says why).  ``inits``
    default: the family's :attr:`~vesicle.pipeline.families.Family.default_inits`."""
    fam = FAMILIES[family]
    inits = tuple(inits) if inits is not None else fam.default_inits
    grid = [float(x) for x in grid]
    v = float(branches.attrs["v"])
    if is_failed(branches):
        status = np.full(len(grid), status_code("failed"), np.int8)
        if family == "ring":
            r_min, r_max = limits.ring_limits(v)
            out = (np.asarray(grid) < r_min) | (np.asarray(grid) > r_max)
            status[out] = status_code("infeasible")
        pieces = {
            init: xr.Dataset(
                {
                    "status": xr.Variable(fam.parameter, status.copy(), status_attrs()),
                    "energy": xr.Variable(fam.parameter, np.full(len(grid), np.nan)),
                },
                coords={fam.parameter: grid},
            )
            for init in inits
        }
        message = str(branches.attrs.get("message", "failed"))
    else:
        pieces = _family_module(family).grid(branches, grid, inits)
        message = "ok"
    parts = []
    for init in inits:
        p = pieces[init]
        info = json.dumps(jsonable(dict(p.attrs)), default=str)
        p = p.copy()
        p.attrs = {}
        p = p.expand_dims(init=[init], v=[v])
        p["branch_info"] = (
            ("v", "init"),
            np.array([[info]], dtype=object),
            {"units": "1", "long_name": "attributes of the branch the states are read from (JSON)"},
        )
        p["branch_message"] = (
            ("v", "init"),
            np.array([[message]], dtype=object),
            {"units": "1", "long_name": "outcome of the branch computation ('ok' or the error)"},
        )
        wall = float(branches.attrs.get("wall_time_total", math.nan))
        p["branch_wall_time"] = (
            ("v", "init"),
            np.array([[wall]]),
            {"units": "s", "long_name": "wall-clock time of the branch computation of the v"},
        )
        parts.append(p)
    return xr.concat(parts, dim="init", combine_attrs="drop_conflicts")


def describe(ds: xr.Dataset) -> str:
    if is_failed(ds):
        return f"failed: {ds.attrs.get('message', '')}"
    kinds = ds["kind"].values.astype(str)
    steps = int((kinds == "step").sum())
    targets = int((kinds == "target").sum())
    wall = float(ds.attrs.get("wall_time_total", math.nan))
    return (
        f"{steps} steps, {targets} targets, {kinds.size - steps - targets} others in {wall:.1f} s"
    )


# --------------------------------------------------------------------------- many v


def run_branches(
    tasks: Sequence[BranchTask],
    *,
    compute: Callable | None = None,
    scheduler_address: str | None = None,
    scheduler: str = "threads",
    workers: int = 1,
    progress: bool | None = None,
    connect_timeout: float | None = None,
    worker_timeout: float | None = None,
) -> list[xr.Dataset]:
    """Map :func:`compute_branches` over ``tasks`` with Dask; branch files in the input
    order.

    With ``scheduler_address`` (``"tcp://host:8786"``) the tasks are submitted to that
    ``dask.distributed`` scheduler (its workers must be able to import :mod:`vesicle`);
    otherwise the local scheduler ``scheduler`` (``threads``, ``processes`` or
    ``synchronous``) runs them on ``workers`` workers.  One log line per finished task
    (``[k/n] <task>: <what it holds> in <s>``), and with ``progress`` (default: when
    stderr is a terminal) a progress bar.  On a ``dask.distributed`` cluster a task lost
    with a killed worker is redone on the other workers; a scheduler that does not answer
    within ``connect_timeout`` seconds, no worker for ``worker_timeout`` seconds, or a task
    the scheduler gives up on raise :class:`vesicle.errors.SchedulerError`
    (:mod:`vesicle.pipeline.dask_cluster`; None: its defaults)."""
    n = len(tasks)
    if n == 0:
        return []
    log.info(
        "branches: %d tasks on %s",
        n,
        scheduler_address or f"the local {scheduler} scheduler ({workers} worker(s))",
    )
    if progress is None:
        progress = sys.stderr.isatty()
    if scheduler_address:
        from vesicle.pipeline import dask_cluster

        return _run_distributed(
            tasks,
            compute,
            scheduler_address,
            progress,
            dask_cluster.CONNECT_TIMEOUT if connect_timeout is None else connect_timeout,
            dask_cluster.WORKER_TIMEOUT if worker_timeout is None else worker_timeout,
        )
    return _run_local(tasks, compute, scheduler, workers, progress)


def _run_local(tasks, compute, scheduler, workers, progress):
    import dask
    from dask.callbacks import Callback
    from dask.diagnostics import ProgressBar

    delayed = [
        dask.delayed(compute_branches, pure=False)(t, compute, dask_key_name=f"branches-{i}")
        for i, t in enumerate(tasks)
    ]
    index = {d.key: i for i, d in enumerate(delayed)}
    done = [0]

    class _TaskLog(Callback):
        def _posttask(self, key, result, dsk, state, id):
            if key in index:
                done[0] += 1
                label = tasks[index[key]].label
                log.info("[%d/%d] %s: %s", done[0], len(delayed), label, describe(result))

    callbacks = [_TaskLog()]
    if progress:
        callbacks.append(ProgressBar(out=sys.stderr, dt=1.0))
    kwargs = {"scheduler": scheduler}
    if scheduler != "synchronous":
        kwargs["num_workers"] = max(int(workers), 1)
    for cb in callbacks:
        cb.register()
    try:
        return list(dask.compute(*delayed, **kwargs))
    finally:
        for cb in callbacks:
            cb.unregister()


def _run_distributed(tasks, compute, address, progress, connect_timeout, worker_timeout):
    from vesicle.pipeline import dask_cluster

    out: list[xr.Dataset | None] = [None] * len(tasks)
    labels = [t.label for t in tasks]
    finished = dask_cluster.run_tasks(
        compute_branches,
        tasks,
        labels,
        address,
        connect_timeout=connect_timeout,
        worker_timeout=worker_timeout,
        compute=compute,
    )
    for k, (i, ds, note) in enumerate(finished, start=1):
        out[i] = ds
        log.info("[%d/%d] %s: %s%s", k, len(tasks), labels[i], describe(ds), note)
        if progress:
            print(f"[{k}/{len(tasks)}] branch files done", file=sys.stderr, flush=True)
    return out


# --------------------------------------------------------------------------- assembly


def _fill_value(da: xr.DataArray, name: str):
    if name == "status":
        return status_code("failed")
    if np.issubdtype(da.dtype, np.integer):
        return _INT_FILL.get(name, -1)
    if np.issubdtype(da.dtype, np.floating):
        return np.nan
    if np.issubdtype(da.dtype, np.bool_):
        return False
    return ""


def _harmonize(pieces: list[xr.Dataset]) -> list[xr.Dataset]:
    """Give every piece the same variables (missing ones filled, as in :func:`_fill_value`)
    and the same ``s`` coordinate, so that they concatenate."""
    templates: dict[str, xr.DataArray] = {}
    for p in pieces:
        for name, da in p.data_vars.items():
            if name not in templates or ("s" in da.dims and "s" not in templates[name].dims):
                templates[name] = da
    sizes = {p.sizes["s"] for p in pieces if "s" in p.dims}
    out = []
    for p in pieces:
        p = p.copy()
        for name, da in p.data_vars.items():
            if da.dtype.kind in "US":
                # fixed-width strings of different widths would be cut to the first's width
                # when the pieces are concatenated
                p[name] = da.astype(object)
        for name, t in templates.items():
            if name in p:
                continue
            dims = t.dims
            shape = tuple(p.sizes[d] if d in p.sizes else t.sizes[d] for d in dims)
            fill = _fill_value(t, name)
            dtype = object if t.dtype == object else t.dtype
            p[name] = (dims, np.full(shape, fill, dtype=dtype), dict(t.attrs))
        if "s" in p.dims and len(sizes) > 1:
            raise ValueError(f"pieces with different N: node counts {sorted(sizes)}")
        out.append(p)
    return out


def _complete_attrs(ds: xr.Dataset, family: str) -> xr.Dataset:
    """Every variable and coordinate gets ``units`` and ``long_name`` (those of
    :mod:`vesicle.model.variables`)."""
    for name in list(ds.variables):
        attrs = ds[name].attrs
        if str(name) in VARIABLES:
            for k, val in var_attrs(str(name)).items():
                attrs.setdefault(k, val)
        attrs.setdefault("units", "1")
        attrs.setdefault("long_name", str(name).replace("_", " "))
    if "status" in ds:
        ds["status"].attrs.update(status_attrs())
    for name in ("morphology", "branch", "stable", "steps"):
        if name in ds and np.issubdtype(ds[name].dtype, np.integer):
            ds[name].attrs.setdefault("comment", "-1 where the point was not computed")
    return ds


def assemble(pieces: Sequence[xr.Dataset], family: str) -> xr.Dataset:
    """Join pieces (each any number of v and inits on the same grid) into one Dataset with
    dims ``(v, <grid>, init[, s])``, sorted in ``v``; inits keep their family's order."""
    fam = FAMILIES[family]
    pieces = _harmonize([p.load() for p in pieces])
    inits = [i for i in fam.inits if any(i in p["init"].values for p in pieces)]
    by_v: dict[float, list[xr.Dataset]] = {}
    for p in pieces:
        for v in p["v"].values:
            by_v.setdefault(float(v), []).append(p.sel(v=[v]))
    rows = []
    for v in sorted(by_v):
        parts = by_v[v]
        row = (
            xr.concat(parts, dim="init", combine_attrs="drop_conflicts")
            if len(parts) > 1
            else parts[0]
        )
        present = [i for i in inits if i in row["init"].values]
        rows.append(row.sel(init=present))
    ds = xr.concat(rows, dim="v", combine_attrs="drop_conflicts", join="outer")
    if len({tuple(r["init"].values) for r in rows}) > 1:
        ds = _harmonize_status(ds)
    ds = ds.sortby("v")
    grid = fam.parameter
    order = ["v", grid, "init"] + [d for d in ds.dims if d not in ("v", grid, "init")]
    ds = ds.transpose(*[d for d in order if d in ds.dims])
    return _complete_attrs(ds, family)


def _harmonize_status(ds: xr.Dataset) -> xr.Dataset:
    """Points of (v, init) pairs that were never run: status ``failed``, ints -1."""
    for name in ds.data_vars:
        da = ds[name]
        if name == "status":
            ds[name] = da.fillna(status_code("failed")).astype(np.int8)
        elif name in _INT_FILL:
            ds[name] = da.fillna(_INT_FILL[name]).astype(np.int8 if name != "steps" else np.int64)
    return ds


# --------------------------------------------------------------------------- phase diagram


def _lowest(ds: xr.Dataset) -> xr.DataArray:
    """Index along ``init`` of the lowest-energy converged state at each (v, grid), -1 if
    none converged or if a state there is ``unresolved`` (it converged on a grid too
    coarse for it: which state is lower is then not known)."""
    good = ds["status"] == _GOOD
    energy = ds["energy"].where(good & np.isfinite(ds["energy"]))
    has = good.any("init") & ~(ds["status"] == status_code("unresolved")).any("init")
    idx = energy.fillna(np.inf).argmin("init")
    return idx.where(has, -1).astype(np.int8)


def _pick(ds: xr.DataArray, idx: xr.DataArray, fill) -> xr.DataArray:
    picked = ds.isel(init=idx.clip(min=0))
    return picked.where(idx >= 0, fill)


def _per_v(values: Sequence, name: str, long_name: str, **extra) -> tuple:
    return (
        "v",
        np.array([math.nan if x is None else float(x) for x in values]),
        {"units": "R0", "long_name": long_name, **extra},
    )


def derive(ds: xr.Dataset, family: str, points: Mapping[float, dict]) -> xr.Dataset:
    """Add the phase-diagram quantities of a sweep: the lowest-energy state at each point
    and, per v, the special points ``points`` (v → the dict of
    :func:`vesicle.filaments.special_points.rod_points` or ``ring_points`` of that v's branch file;
    an empty dict for a failed v)."""
    if family == "rod":
        return _derive_rod(ds, points)
    if family == "ring":
        return _derive_ring(ds, points)
    raise ValueError(f"unknown family {family!r}")


def _derive_rod(ds: xr.Dataset, points: Mapping[float, dict]) -> xr.Dataset:
    r"""Rod phase diagram (Fig. 2b).

    ``state_init`` / ``morphology_min``: the init and morphology of the lowest-energy
    converged state at each (v, ell) (−1 where none converged or one is unresolved);
    ``ell_free``, ``ell_protrusion``, ``ell_branch_point``, ``ell_energy_crossing``,
    ``ell_metastable_end``: the special points of each v (:mod:`vesicle.filaments.special_points`);
    ``free_pole_distance``: the pole distance of the free shape; ``ell_capped_cylinder``:
    :math:`v = 3/\ell - 4/\ell^3` inverted; ``energy_difference``: asymmetric minus
    symmetric energy where both converged (Fig. 2a).
    """
    idx = _lowest(ds)
    ds["state_init"] = idx.assign_attrs(
        units="1",
        long_name="index along init of the lowest-energy converged state (-1: none)",
    )
    if "morphology" in ds:
        m = _pick(ds["morphology"], idx, -1).astype(np.int8)
        m.attrs = {
            k: ds["morphology"].attrs[k]
            for k in ("flag_values", "flag_meanings")
            if k in ds["morphology"].attrs
        }
        m.attrs.update(units="1", long_name="morphology of the lowest-energy converged state")
        ds["morphology_min"] = m
    vs = [float(v) for v in ds["v"].values]
    rows = [points.get(v, {}) for v in vs]
    for name, long_name in FAMILIES["rod"].boundaries:
        ds[name] = _per_v([r.get(name) for r in rows], name, long_name)
    ds["ell_protrusion"].attrs["criterion"] = next(
        (r["ell_protrusion_criterion"] for r in rows if r.get("ell_protrusion_criterion")), ""
    )
    ds["free_pole_distance"] = _per_v(
        [r.get("free_pole_distance") for r in rows],
        "free_pole_distance",
        "pole distance of the free (force-free) vesicle",
    )
    ds["ell_capped_cylinder"] = _per_v(
        [limits.capped_cylinder_ell(v) for v in vs],
        "ell_capped_cylinder",
        "length of the capped cylinder, v = 3/ell - 4/ell^3",
    )
    inits = list(ds["init"].values)
    if {"symmetric", "asymmetric"} <= set(inits):
        good = (ds["status"] == _GOOD).all("init")
        g = ds["free_energy"] if "free_energy" in ds else ds["energy"]
        de = g.sel(init="asymmetric") - g.sel(init="symmetric")
        ds["energy_difference"] = de.where(good).assign_attrs(var_attrs("energy_difference"))
    return ds


def _stable_range(changes: list[dict], r0, lo, hi) -> tuple:
    """The interval of r around the force-free radius r0 bounded by the nearest
    stability changes of either sector on the first pass (else the ends lo, hi)."""
    if r0 is None:
        return None, None
    cuts = [c["r"] for c in changes if c.get("segment", 0) == 0 and c.get("r") is not None]
    below = [c for c in cuts if c < r0]
    above = [c for c in cuts if c > r0]
    return (max(below) if below else lo), (min(above) if above else hi)


def _derive_ring(ds: xr.Dataset, points: Mapping[float, dict]) -> xr.Dataset:
    r"""Ring phase diagram (Fig. 3c).

    ``state_init`` / ``branch_min``: the init and the shape (prolate/oblate) of the
    lowest-energy converged mirror-symmetric state at each (v, r) (the init
    ``asymmetric`` left out: Fig. 3c as the paper drew it); ``energy_prolate`` and
    ``energy_oblate``: the lowest converged energy of each shape (by the ``branch`` label,
    whatever the init); ``energy_asymmetric``: that of the asymmetric states (init
    ``asymmetric``, if the sweep has it); ``state_stable_min``: the lowest-energy
    converged state that is linearly stable (``stable`` = 1) among the prolate, oblate
    and asymmetric states (−1 where none is, or where a state is unresolved);
    per v, from the special points (:mod:`vesicle.filaments.special_points`): ``r_c`` (the crossing,
    also as ``r_cross``), the folds and force zeros, ``r_<init>_start`` and
    ``r_<init>_end`` (the ends of each branch's first pass: past them it is lost),
    ``r_<init>_stable_start``/``_end`` (the range around its force-free shape bounded by
    its nearest stability changes of either mirror sector), ``r_free_<init>`` (the
    force-free radius), and the geometric limits ``r_min_geom``, ``r_max_geom``.
    """
    inits = [str(i) for i in ds["init"].values]
    symmetric = [i for i in inits if i != "asymmetric"]
    # the symmetric inits come first (the family's order): an index among them is one
    # along the whole init dimension
    idx = _lowest(ds.sel(init=symmetric))
    ds["state_init"] = idx.assign_attrs(
        units="1",
        long_name="index along init of the lowest-energy converged state (-1: none)",
        comment="among the mirror-symmetric inits (prolate, oblate), as Fig. 3c",
    )
    good = ds["status"] == _GOOD
    if "branch" in ds:
        shape = ds["branch"]
    else:  # the init's own shape
        shape = (ds["init"] == "oblate").astype(np.int8).broadcast_like(ds["status"])
    shape = shape.where(ds["init"] != "asymmetric", -1)
    ds["branch_min"] = (
        _pick(shape.sel(init=symmetric), idx, -1)
        .astype(np.int8)
        .assign_attrs(
            units="1",
            long_name="shape branch of the lowest-energy converged mirror-symmetric state",
            flag_values=np.array([-1, 0, 1], np.int8),
            flag_meanings="none prolate oblate",
        )
    )
    for code, name in ((0, "prolate"), (1, "oblate")):
        sel = good & (shape == code)
        ds[f"energy_{name}"] = (
            ds["energy"]
            .where(sel)
            .min("init")
            .assign_attrs(
                units="8 pi kappa", long_name=f"lowest converged energy of the {name} shapes"
            )
        )
    if "asymmetric" in inits:
        ds["energy_asymmetric"] = (
            ds["energy"]
            .sel(init="asymmetric")
            .where(good.sel(init="asymmetric"))
            .assign_attrs(var_attrs("energy_asymmetric"))
        )
    ds["state_stable_min"] = _stable_min(ds, shape).assign_attrs(
        var_attrs(
            "state_stable_min",
            flag_values=np.array([-1, 0, 1, 2], np.int8),
            flag_meanings="none prolate oblate asymmetric",
            comment="among the converged states with stable = 1 (the second variation's "
            "growth rates all <= 0: of both mirror sectors for a symmetric state, of the "
            "whole space for an asymmetric one) the lowest in energy; prolate/oblate by "
            "the branch label",
        )
    )
    vs = [float(v) for v in ds["v"].values]
    rows = [points.get(v, {}) for v in vs]
    for name, long_name in FAMILIES["ring"].boundaries:
        ds[name] = _per_v([r.get(name) for r in rows], name, long_name)
    ds["r_cross"] = _per_v([r.get("r_c") for r in rows], "r_cross", VARIABLES["r_cross"][1])
    lims = np.array([limits.ring_limits(v) for v in vs])
    for init in ("prolate", "oblate"):
        lo = [r.get(f"{init}_lower_end") for r in rows]
        hi = [r.get(f"{init}_upper_end") for r in rows]
        if init == "oblate":
            lo = [r.get("oblate_end") for r in rows]
        stable = [
            _stable_range(
                r.get("stability_changes", {}).get(init, []), r.get(f"{init}_free_r"), a, b
            )
            for r, a, b in zip(rows, lo, hi)
        ]
        ds[f"r_{init}_start"] = _per_v(lo, "", f"smallest r of the first pass of the {init}")
        ds[f"r_{init}_end"] = _per_v(hi, "", f"largest r of the first pass of the {init}")
        ds[f"r_{init}_stable_start"] = _per_v(
            [s[0] for s in stable], "", f"smallest r of the linearly stable {init} states"
        )
        ds[f"r_{init}_stable_end"] = _per_v(
            [s[1] for s in stable], "", f"largest r of the linearly stable {init} states"
        )
        ds[f"r_free_{init}"] = _per_v(
            [r.get(f"{init}_free_r") for r in rows], "", f"ring radius of the force-free {init}"
        )
    ds["r_min_geom"] = ("v", lims[:, 0], var_attrs("r_min_geom"))
    ds["r_max_geom"] = ("v", lims[:, 1], var_attrs("r_max_geom"))
    return ds


def _stable_min(ds: xr.Dataset, shape: xr.DataArray) -> xr.DataArray:
    """At each (v, r) the code (0 prolate, 1 oblate, 2 asymmetric) of the lowest-energy
    converged state with ``stable`` = 1; −1 where there is none or a state is
    ``unresolved``."""
    good = ds["status"] == _GOOD
    stable = (ds["stable"] == 1) if "stable" in ds else xr.zeros_like(good)
    ok = good & stable & np.isfinite(ds["energy"])
    energy = ds["energy"].where(ok)
    has = ok.any("init") & ~(ds["status"] == status_code("unresolved")).any("init")
    idx = energy.fillna(np.inf).argmin("init")
    code = shape.where(ds["init"] != "asymmetric", 2)
    return _pick(code, idx.where(has, -1), -1).astype(np.int8)


def phase_dataset(
    family: str,
    files: Sequence[xr.Dataset],
    grid: Sequence[float],
    inits: Sequence[str] | None = None,
) -> xr.Dataset:
    """The phase dataset of a family from its branch files (any number of v and c0): per
    c0 (:func:`branch_c0`) the grid pieces assembled and derived (:func:`grid_piece`,
    :func:`assemble`, :func:`derive`), the c0 joined by :func:`stack_c0`."""
    by_c0: dict[float, list[xr.Dataset]] = {}
    for f in files:
        by_c0.setdefault(branch_c0(f), []).append(f)
    parts = {}
    for c0, group in by_c0.items():
        pieces = [grid_piece(family, f, grid, inits) for f in group]
        ds = assemble(pieces, family)
        points = {float(f.attrs["v"]): special_points_of(family, f) for f in group}
        parts[c0] = derive(ds, family, points)
    vs = {tuple(float(v) for v in p["v"].values) for p in parts.values()}
    if len(vs) > 1:
        raise ValueError(f"the c0 of a {family} sweep have different v: {sorted(vs)}")
    return stack_c0(parts)


def special_points_of(family: str, branches: xr.Dataset) -> dict:
    """The special points of a branch file ({} for a failed one)."""
    from vesicle.filaments import special_points

    if is_failed(branches):
        return {}
    return (
        special_points.rod_points(branches)
        if family == "rod"
        else special_points.ring_points(branches)
    )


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


def ring_options(family: str, ring_model: str | None) -> dict:
    """The ``model`` option of a ring's branch computation (none for the default), a
    ParameterError for another family or an unknown model."""
    if ring_model is None:
        return {}
    from vesicle.errors import ParameterError
    from vesicle.model.ring_models import check_model

    if family != "ring":
        raise ParameterError("ring_model", ring_model, "applies to the ring only")
    return {"model": check_model(ring_model)}


def _grid_arg(text: str):
    if ":" in text:
        start, stop, step = (float(x) for x in text.split(":"))
        return {"start": start, "stop": stop, "step": step}
    return [float(x) for x in text.split(",")]


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m vesicle.pipeline.sweep {rod,ring} --v ... --grid start:stop:step
    --out file.nc``."""
    from vesicle.model.datasets import write_netcdf

    p = argparse.ArgumentParser(
        prog="python -m vesicle.pipeline.sweep", description=__doc__.split("\n")[0]
    )
    p.add_argument("family", choices=sorted(FILAMENTS))
    p.add_argument("--v", type=float, nargs="+", required=True, help="reduced volumes")
    p.add_argument(
        "--grid",
        type=_grid_arg,
        required=True,
        help="rod lengths / ring radii: start:stop:step or a comma-separated list",
    )
    p.add_argument("--inits", nargs="+", default=None, help="initial shapes (default: all)")
    p.add_argument("--n", type=int, default=120, help="grid intervals N")
    p.add_argument("--tol", type=float, default=1e-8)
    p.add_argument(
        "--c0", type=float, nargs="+", default=[0.0], help="spontaneous curvatures (default 0)"
    )
    p.add_argument("--max-wall", type=float, default=1800.0, help="seconds per branch file")
    p.add_argument("--scheduler-address", default=None, help="dask.distributed scheduler")
    p.add_argument(
        "--scheduler", default="threads", choices=("threads", "processes", "synchronous")
    )
    p.add_argument("--workers", type=int, default=1)
    p.add_argument(
        "--ring-model",
        default=None,
        help="ring: pinned (default), area or sliding (vesicle.model.ring_models)",
    )
    p.add_argument("--out", required=True, help="netCDF file to write")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    ds = sweep(
        args.family,
        args.v,
        args.grid,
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
    ds.attrs["command"] = json.dumps(list(sys.argv))
    write_netcdf(ds, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
