"""The faults of a dask.distributed cluster a job meets (vesicle.pipeline.dask_cluster): a scheduler
that does not answer and a scheduler without workers stop the job within their stated
timeouts with one line naming the address and the config key; a job that runs reports
its results in input order.  Killing a worker process of a real cluster mid-task is in
tests/cluster/run_cluster_tests.sh."""

import json
import math
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from vesicle.errors import RunError, SchedulerError
from vesicle.model.datasets import logged
from vesicle.pipeline import dask_cluster

ROOT = Path(__file__).resolve().parents[1]

distributed = pytest.importorskip("distributed")


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _square(x):
    return x * x


def _no_default_client() -> bool:
    """No dask.distributed client is the process's default scheduler."""
    import dask
    from distributed.client import _get_global_client

    return dask.config.get("scheduler", None) is None and _get_global_client() is None


def _start(args, scheduler_file=None, wait=120.0):
    """A dask scheduler or worker as its own process (its event loop is not a thread of
    the test process, which a loaded machine may start too late for an in-process
    cluster's 10 s limit); the scheduler's address once its file is written."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli." + args[0], *args[1:]],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    if scheduler_file is None:
        return proc, None
    deadline = time.monotonic() + wait
    while time.monotonic() < deadline:
        if scheduler_file.exists():
            try:
                return proc, json.loads(scheduler_file.read_text())["address"]
            except (ValueError, KeyError):
                pass
        if proc.poll() is not None:
            break
        time.sleep(0.2)
    proc.kill()
    pytest.fail(f"the dask scheduler did not start within {wait:g} s")


@pytest.fixture
def scheduler(tmp_path):
    """The address of a scheduler with no workers, and a function that adds one."""
    scheduler_file = tmp_path / "scheduler.json"
    procs = []
    proc, address = _start(
        [
            "dask_scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
            "--no-dashboard",
            "--scheduler-file",
            str(scheduler_file),
        ],
        scheduler_file,
    )
    procs.append(proc)

    def add_worker():
        worker, _ = _start(
            [
                "dask_worker",
                "--nthreads",
                "1",
                "--nworkers",
                "1",
                "--no-dashboard",
                "--scheduler-file",
                str(scheduler_file),
            ]
        )
        procs.append(worker)

    yield address, add_worker
    for proc in reversed(procs):
        proc.terminate()
    for proc in procs:
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()


def test_an_unreachable_scheduler_fails_within_the_connect_timeout():
    address = f"tcp://127.0.0.1:{_closed_port()}"
    t0 = time.monotonic()
    with pytest.raises(SchedulerError) as err:
        list(dask_cluster.run_tasks(_square, [1], ["one"], address, connect_timeout=1.0))
    elapsed = time.monotonic() - t0
    message = str(err.value)
    assert address in message and "dask.scheduler_address" in message
    assert "dask.connect_timeout" in message and "\n" not in message
    assert isinstance(err.value, RunError)
    # 1 s asked, plus the client's set-up on a loaded machine; below the default's 30 s
    assert elapsed < dask_cluster.CONNECT_TIMEOUT
    # a failed connect leaves no default scheduler behind
    assert _no_default_client()


def test_a_malformed_address_names_the_key():
    with pytest.raises(SchedulerError, match=r"dask\.scheduler_address"):
        dask_cluster.connect("tcp://127.0.0.1:notaport", connect_timeout=1.0)


def test_a_scheduler_without_workers_fails_within_the_worker_timeout(scheduler):
    address, _ = scheduler
    t0 = time.monotonic()
    with pytest.raises(SchedulerError) as err:
        list(
            dask_cluster.run_tasks(
                math.factorial, [2, 3], ["two", "three"], address, worker_timeout=1.0
            )
        )
    elapsed = time.monotonic() - t0
    message = str(err.value)
    assert address in message and "dask.worker_timeout" in message
    assert "two" in message and "three" in message and "\n" not in message
    assert 1.0 <= elapsed < 60  # 1 s asked, plus the client's set-up on a loaded machine
    assert _no_default_client()


def test_results_come_with_their_index(scheduler):
    address, add_worker = scheduler
    add_worker()
    assert _no_default_client()
    tasks = dask_cluster.run_tasks(math.factorial, [2, 3, 4], ["a", "b", "c"], address)
    first = next(tasks)
    # while the job's client is open (between two results, where a job writes what it
    # got) it is not the process's default scheduler: xarray and dask code there computes
    # as it would without the cluster
    assert _no_default_client()
    got = dict(r[:2] for r in [first, *tasks])
    assert got == {0: 2, 1: 6, 2: 24}
    assert _no_default_client()


def test_the_workflow_defaults_are_the_modules():
    schema = yaml.safe_load((ROOT / "workflow/schemas/config.schema.yaml").read_text())
    dask = schema["properties"]["dask"]["properties"]
    assert dask["connect_timeout"]["default"] == dask_cluster.CONNECT_TIMEOUT
    assert dask["worker_timeout"]["default"] == dask_cluster.WORKER_TIMEOUT


def test_a_job_reports_a_fault_as_one_line(tmp_path, capfd):
    """vesicle.model.datasets.logged: a RunError ends the job with status 1 and one line, in its log
    and on stderr, no traceback."""
    log_path = tmp_path / "job.log"
    with pytest.raises(SystemExit) as stop, logged(log_path, "branch job"):
        raise SchedulerError("the scheduler tcp://h:1 (config key dask.scheduler_address)")
    assert stop.value.code == 1
    lines = [line for line in log_path.read_text().splitlines() if line.strip()]
    assert len(lines) == 1 and "branch job failed: the scheduler tcp://h:1" in lines[0]
    assert "Traceback" not in capfd.readouterr().err


def _slow_times_ten(x):
    time.sleep(3.0)
    return 10 * x


@pytest.mark.slow
def test_a_killed_worker_is_named_and_its_task_redone(caplog):
    """A worker process killed (SIGKILL) while it runs a task: the task is redone on the
    other worker, its result is the same, and the log names the lost worker and the task
    (two worker processes and a restart: about 20 s; the branch jobs of the test config
    meet the same fault in tests/cluster/run_cluster_tests.sh)."""
    import os
    import signal
    import threading

    def kill_the_first_busy_worker(address, killed):
        with distributed.Client(address) as client:
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                busy = [a for a, keys in client.processing().items() if keys]
                if busy:
                    pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
                    os.kill(pid, signal.SIGKILL)
                    killed.append(busy[0])
                    return
                time.sleep(0.1)

    caplog.set_level("INFO", logger="vesicle.pipeline.dask_cluster")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as cluster:
        killed = []
        killer = threading.Thread(
            target=kill_the_first_busy_worker, args=(cluster.scheduler_address, killed)
        )
        killer.start()
        out = list(
            dask_cluster.run_tasks(
                _slow_times_ten, [1, 2], ["one", "two"], cluster.scheduler_address
            )
        )
        killer.join()
    assert killed
    assert sorted((i, r) for i, r, _ in out) == [(0, 10), (1, 20)]
    notes = {i: note for i, _, note in out}
    lost = [r.message for r in caplog.records if "lost;" in r.message]
    assert len(lost) == 1 and killed[0] in lost[0] and "are redone" in lost[0]
    redone = [i for i, note in notes.items() if killed[0] in note]
    assert len(redone) == 1 and ("one", "two")[redone[0]] in lost[0]
