r"""The branch jobs of a sweep: one branch computation per (family, v[, c0]), mapped with Dask.

A sweep of a family (:mod:`vesicle.pipeline.families`: ``rod`` in (v, ℓ), ``ring`` in (v, r))
computes, at every reduced volume, the family's branch file once
(:func:`compute_branches`: :func:`vesicle.filaments.rod.branches.compute` or
:func:`vesicle.filaments.ring.branches.compute`, every branch of that v by the continuation engine
with a state solved at each grid value); the branch computations are independent, so they
are the unit of parallel work, mapped by :func:`run_branches` with the local Dask
scheduler (threads, processes or synchronous; one worker by default, so that a
``snakemake -j N`` run does not nest parallelism) or, given a scheduler address, on a
``dask.distributed`` cluster (:mod:`vesicle.pipeline.dask_cluster`), with a progress bar and
one log line per finished branch file.  A computation that raises is recorded as a failed
branch file (:func:`failed_branches`, its message kept) and the sweep goes on.

The spontaneous curvature c0 of Eq. 1 is an option of a :class:`BranchTask` (recorded as the
attribute ``c0`` of its branch file); a ring's model (:mod:`vesicle.model.ring_models`) is
the option ``model`` (:func:`ring_options`).  The grids of the tasks come from a config's
grid spec (:func:`grid_from_spec`).
"""

from __future__ import annotations

import logging
import math
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import xarray as xr

from vesicle.model.datasets import provenance
from vesicle.model.variables import attrs as var_attrs
from vesicle.pipeline.families import FAMILIES, FILAMENTS

__all__ = [
    "BranchTask",
    "compute_branches",
    "describe",
    "failed_branches",
    "grid_from_spec",
    "is_failed",
    "ring_model_of",
    "ring_options",
    "run_branches",
    "tasks_for",
]

#: the sweep's log (one line per finished branch file)
log = logging.getLogger("vesicle.pipeline.sweep")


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
