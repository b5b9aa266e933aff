"""A sweep killed with SIGKILL midway and rerun recomputes only what was unfinished and ends
with the same datasets as an uninterrupted run; the same config gives identical datasets
(the wall-time variables aside)."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile")]
TARGET = "results/rod_phase.nc"
CONFIG = ROOT / ".test" / "config" / "config.yaml"
# attributes that legitimately differ between runs
VOLATILE_ATTRS = ("summary", "history", "date_created")


def snakemake(workdir, *extra, check=True, timeout=600):
    cmd = [
        *SNAKEMAKE,
        "--directory",
        str(workdir),
        "-j",
        "1",
        TARGET,
        "--configfile",
        str(CONFIG),
        *extra,
    ]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=check)


def _without_timings(text):
    try:
        info = json.loads(text)
    except (TypeError, ValueError):
        return text
    return json.dumps({k: v for k, v in info.items() if "wall" not in k}, sort_keys=True)


def comparable(path):
    """The dataset without what measures time (wall-time variables and entries)."""
    ds = xr.load_dataset(path)
    ds = ds.drop_vars([k for k in ds.variables if "wall_time" in k])
    if "branch_info" in ds:
        info = ds["branch_info"]
        cleaned = [_without_timings(str(x)) for x in info.values.ravel()]
        ds["branch_info"] = info.copy(data=np.array(cleaned, dtype=object).reshape(info.shape))
    for key in VOLATILE_ATTRS:
        ds.attrs.pop(key, None)
    return ds


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    work = tmp_path_factory.mktemp("uninterrupted")
    snakemake(work)
    return work


def test_same_config_gives_identical_datasets(reference, tmp_path):
    snakemake(tmp_path)
    a, b = comparable(reference / TARGET), comparable(tmp_path / TARGET)
    xr.testing.assert_identical(a, b)


def test_killed_sweep_reruns_only_the_unfinished_part(reference, tmp_path):
    cmd = [*SNAKEMAKE, "--directory", str(tmp_path), "-j", "1", TARGET, "--configfile", str(CONFIG)]
    log = tmp_path / "snakemake.log"
    with open(log, "w") as out:
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
    pieces = tmp_path / "results" / "branches" / "rod"
    deadline = time.time() + 300
    # kill as soon as Snakemake has registered one finished branch job
    while time.time() < deadline and proc.poll() is None:
        text = log.read_text()
        if re.search(r"\b[1-9]\d* of \d+ steps", text) and any(pieces.rglob("*.nc")):
            break
        time.sleep(0.1)
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = sorted(p.name for p in pieces.rglob("*.nc"))
    assert done, "no piece finished before the kill"
    assert not (tmp_path / TARGET).exists()
    # no half-written file is left under a final name
    for p in pieces.rglob("*.nc"):
        xr.load_dataset(p)
    mtimes = {p: p.stat().st_mtime_ns for p in pieces.rglob("*.nc")}

    snakemake(tmp_path, "--unlock")
    res = snakemake(tmp_path, "--rerun-incomplete")
    assert res.returncode == 0
    for path, mtime in mtimes.items():  # finished pieces were not recomputed
        assert path.stat().st_mtime_ns == mtime, path
    xr.testing.assert_identical(comparable(reference / TARGET), comparable(tmp_path / TARGET))
