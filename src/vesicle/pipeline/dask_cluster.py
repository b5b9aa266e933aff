"""Tasks on a dask.distributed cluster, and what a job does when the cluster fails.

:func:`run_tasks` connects to the scheduler of ``dask.scheduler_address``, submits one
task per argument and yields the results as they finish, watching the cluster in
between (every :data:`POLL` seconds):

- the scheduler does not answer within ``connect_timeout`` (config key
  ``dask.connect_timeout``, :data:`CONNECT_TIMEOUT` by default): :class:`SchedulerError`
  at once, one line naming the address and the config key;
- a worker leaves (killed, its node lost): a log line names it and the tasks it was
  running; the scheduler gives those tasks to the remaining workers, and the line of
  each when it finishes says that it was redone and after which worker's loss;
- no worker at all for ``worker_timeout`` seconds (``dask.worker_timeout``,
  :data:`WORKER_TIMEOUT`) while tasks are unfinished: :class:`SchedulerError` naming the
  scheduler and the unfinished tasks, instead of waiting for ever;
- a task the scheduler gives up on (it was on every worker that died, dask's
  ``distributed.scheduler.allowed-failures``), or a connection to the scheduler lost:
  :class:`SchedulerError`.  A lost task is never turned into a result: the job fails and
  a rerun computes it (docs/cluster.md).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterator, Sequence

from vesicle.errors import SchedulerError

log = logging.getLogger("vesicle.pipeline.dask_cluster")

#: seconds a job waits for the scheduler to answer (config ``dask.connect_timeout``)
CONNECT_TIMEOUT = 30.0
#: seconds a job waits with no worker on the scheduler (config ``dask.worker_timeout``)
WORKER_TIMEOUT = 300.0
#: seconds between two looks at the cluster's workers
POLL = 1.0

_KEY = "config key dask.scheduler_address"


def connect(address: str, connect_timeout: float = CONNECT_TIMEOUT):
    """A :class:`distributed.Client` of the scheduler at ``address``, or
    :class:`SchedulerError` within ``connect_timeout`` seconds.  The client is not made
    the process's default scheduler (:func:`run_tasks` makes it current only while it
    waits), so that dask and xarray code elsewhere in the process computes as before, also
    after a connect that failed."""
    from distributed import Client

    try:
        return Client(address, timeout=connect_timeout, set_as_default=False)
    except OSError as exc:  # TimeoutError included
        raise SchedulerError(
            f"the dask.distributed scheduler {address} ({_KEY}) did not answer within "
            f"{connect_timeout:g} s (dask.connect_timeout): {_first_line(exc)}"
        ) from None
    except (ValueError, TypeError) as exc:
        raise SchedulerError(
            f"the dask.distributed scheduler address {address!r} ({_KEY}) is not valid: "
            f"{_first_line(exc)}"
        ) from None


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}".rstrip(": ")


def _workers(client) -> dict[str, str]:
    """The scheduler's workers: {address: name}."""
    info = client.scheduler_info(n_workers=-1)
    return {addr: str(w.get("name", addr)) for addr, w in info["workers"].items()}


def _suspicious(client, keys) -> dict:
    """How many workers died while running each of ``keys``, as the scheduler counts them
    ({} where the scheduler does not run functions sent to it)."""

    def count(dask_scheduler, keys=tuple(keys)):
        tasks = dask_scheduler.tasks
        return {k: tasks[k].suspicious for k in keys if k in tasks}

    try:
        return client.run_on_scheduler(count)
    except Exception:
        return {}


def run_tasks(
    fn: Callable,
    args: Sequence,
    labels: Sequence[str],
    address: str,
    *,
    connect_timeout: float = CONNECT_TIMEOUT,
    worker_timeout: float = WORKER_TIMEOUT,
    **kwargs,
) -> Iterator[tuple[int, object, str]]:
    """``fn(arg, **kwargs)`` for each of ``args`` on the scheduler at ``address``; yields
    ``(index, result, note)`` in the order the tasks finish, ``note`` empty or telling
    that the task was redone after the loss of a worker.  Raises :class:`SchedulerError`
    as the module's docstring says."""
    from distributed import wait

    with connect(address, connect_timeout) as client:
        log.info("dask.distributed client: %s (dashboard %s)", address, client.dashboard_link)
        futures = client.map(fn, args, pure=False, **kwargs)
        index = {f.key: i for i, f in enumerate(futures)}
        pending = set(futures)
        workers = _workers(client)
        where: dict = {}  # task key -> address of the worker last seen running it
        redone: dict = {}  # task key -> name of the lost worker it was on
        suspicious: dict = {}  # task key -> workers lost under it, as last counted
        idle_since = None
        while pending:
            try:
                with client.as_current():  # current only for the wait (connect)
                    done, pending = wait(pending, timeout=POLL, return_when="FIRST_COMPLETED")
            except TimeoutError:
                done = set()
            except Exception as exc:  # the futures were cancelled: the scheduler is gone
                raise SchedulerError(
                    f"lost the dask.distributed scheduler {address} ({_KEY}) with "
                    f"{len(pending)} task(s) unfinished: {_first_line(exc)}"
                ) from None
            for fut in done:
                i = index[fut.key]
                try:
                    result = fut.result()
                except Exception as exc:
                    raise SchedulerError(
                        f"{labels[i]}: lost on the dask.distributed cluster of {address} "
                        f"({_KEY}): {_first_line(exc)}"
                    ) from None
                note = (
                    f" (redone after the loss of worker {redone[fut.key]})"
                    if fut.key in redone
                    else ""
                )
                yield i, result, note
            if not pending:
                break
            try:
                now = _workers(client)
                processing = client.processing()
            except Exception as exc:
                raise SchedulerError(
                    f"lost the dask.distributed scheduler {address} ({_KEY}) with "
                    f"{len(pending)} task(s) unfinished: {_first_line(exc)}"
                ) from None
            open_keys = {f.key for f in pending}
            gone = sorted(set(workers) - set(now))
            # the tasks each lost worker ran: as the scheduler counts them (a task running
            # on a worker that dies is "suspicious"), else as last seen here
            hit = _suspicious(client, open_keys) if gone else {}
            for addr in gone:
                keys = {k for k, a in where.items() if a == addr and k in open_keys}
                if len(gone) == 1:
                    keys |= {k for k, count in hit.items() if count > suspicious.get(k, 0)}
                suspicious.update(hit)
                lost = sorted(index[k] for k in keys)
                for k in keys:
                    redone[k] = f"{workers[addr]} ({addr})"
                log.warning(
                    "dask.distributed worker %s (%s) lost; %s",
                    workers[addr],
                    addr,
                    (
                        f"its task(s) {', '.join(labels[i] for i in lost)} are redone on "
                        "the remaining workers"
                        if lost
                        else "it ran none of this job's tasks"
                    ),
                )
            for addr in sorted(set(now) - set(workers)):
                log.info("dask.distributed worker %s (%s) joined", now[addr], addr)
            for addr, keys in processing.items():
                for k in keys:
                    if k in open_keys:
                        where[k] = addr
            workers = now
            if workers:
                idle_since = None
            elif idle_since is None:
                idle_since = time.monotonic()
                log.warning(
                    "no worker on the dask.distributed scheduler %s: waiting up to %g s "
                    "(dask.worker_timeout)",
                    address,
                    worker_timeout,
                )
            elif time.monotonic() - idle_since > worker_timeout:
                names = ", ".join(labels[index[f.key]] for f in pending)
                raise SchedulerError(
                    f"no worker on the dask.distributed scheduler {address} ({_KEY}) for "
                    f"{worker_timeout:g} s (dask.worker_timeout); unfinished: {names}"
                )
