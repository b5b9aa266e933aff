import importlib.util
import os
from pathlib import Path

# one BLAS thread per test process: the dense eigenvalue problems of the stability are small
# and many, and a shared machine oversubscribed by threaded BLAS runs them 30 times slower
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import matplotlib  # noqa: E402  (after the BLAS thread setting)
import numpy as np  # noqa: E402
import pytest  # noqa: E402

matplotlib.use("Agg")


@pytest.fixture(autouse=True)
def _strict_floats():
    """A NaN or an overflow fails loudly."""
    old = np.seterr(all="raise", under="ignore")
    yield
    np.seterr(**old)


def dry_run_jobs(dry_run_output: str) -> dict[str, int]:
    """Job counts per rule from the 'Job stats' table of a Snakemake dry run."""
    counts = {}
    lines = dry_run_output.splitlines()
    if "Job stats:" not in lines:
        return counts
    for line in lines[lines.index("Job stats:") + 3 :]:
        parts = line.split()
        if len(parts) != 2 or parts[0] == "total":
            break
        counts[parts[0]] = int(parts[1])
    return counts


def load_workflow_script(name: str):
    """A script of workflow/scripts imported as a module (its functions, not its main)."""
    path = Path(__file__).resolve().parents[1] / "workflow" / "scripts" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def job_counts():
    """:func:`dry_run_jobs`, for the tests of the workflow's DAG."""
    return dry_run_jobs
