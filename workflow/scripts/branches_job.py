"""One branch job: the branch file of one family at one v (or pressure).

Called by the ``branches`` rule (``snakemake.params.job``: family, v or pressure, N, tol,
the targets, the wall budget, the spontaneous curvature c0 where it is not 0, a ring's
model and whether it also follows the ring's asymmetric branches;
``snakemake.config["dask"]``: where it
runs).  The computation (:func:`vesicle.pipeline.sweep.compute_branches`) is submitted through Dask,
locally or to a ``dask.distributed`` scheduler; a computation that fails is written as a failed
branch file with its message, so that the grids and the boundaries record the failure
and go on.  A fault of the cluster (a scheduler that does not answer, no worker left, a
task lost: :mod:`vesicle.pipeline.dask_cluster`) fails the job with one line, and no branch file is
written.
"""

import json
import logging

from vesicle.model.datasets import logged, write_netcdf
from vesicle.pipeline import sweep


def main(smk) -> None:
    job = dict(smk.params.job)
    dask_cfg = smk.config["dask"]
    logging.info("job %s: %s", smk.output[0], json.dumps(job))
    options = {"n": job["n"], "tol": job["tol"], "max_wall": job["max_wall"]}
    if job.get("pressure") is not None:
        options["pressure"] = job["pressure"]
    if job.get("c0"):
        options["c0"] = float(job["c0"])
    if job.get("ring_model") is not None:
        options["model"] = job["ring_model"]
    if job.get("asymmetric"):
        options["asymmetric"] = True
    task = sweep.BranchTask(
        job["family"],
        job["v"],
        tuple(job["targets"]),
        tuple(sorted(options.items())),
    )
    (ds,) = sweep.run_branches(
        [task],
        scheduler_address=dask_cfg["scheduler_address"],
        scheduler=dask_cfg["scheduler"],
        workers=dask_cfg["workers"],
        connect_timeout=dask_cfg["connect_timeout"],
        worker_timeout=dask_cfg["worker_timeout"],
    )
    ds.attrs["job"] = json.dumps(job)
    write_netcdf(ds, smk.output[0])
    logging.info("%s: %s", smk.output[0], sweep.describe(ds))


if __name__ == "__main__":
    smk = snakemake  # noqa: F821 (provided by Snakemake's script directive)
    with logged(smk.log[0], "branch job"):
        main(smk)
