"""One job of a phase-diagram sweep: every init's branch at one reduced volume.

Called by the ``phase_branch`` rule (``snakemake.params.job`` holds what the job computes,
``snakemake.config["dask"]`` how it is run).  Writes ``results/sweep/<family>/v~<v>.nc``
with dims ``(v, <grid>, init[, s])``, v of length one.
"""

import json
import logging

from vesicle import sweep
from vesicle.io import logged, write_netcdf


def main(smk) -> None:
    job = dict(smk.params.job)
    dask_cfg = smk.config["dask"]
    family = job["family"]
    options = {k: job[k] for k in ("n", "tol", "max_wall_per_point")}
    branches = sweep.branches_for(family, [job["v"]], job["grid"], job["inits"], **options)
    logging.info("job %s: %s", smk.output[0], json.dumps(job))
    pieces = sweep.run_branches(
        branches,
        scheduler_address=dask_cfg["scheduler_address"],
        scheduler=dask_cfg["scheduler"],
        workers=dask_cfg["workers"],
    )
    ds = sweep.assemble(pieces, family)
    ds.attrs.update(
        sweep.sweep_attrs(
            family,
            job["n"],
            job["tol"],
            job["max_wall_per_point"],
            job=job,
            config=smk.config,
        )
    )
    write_netcdf(ds, smk.output[0])
    logging.info(sweep.format_summary(sweep.summarize(ds), f"{family} v={job['v']:g}"))


if __name__ == "__main__":
    smk = snakemake  # noqa: F821 (provided by Snakemake's script directive)
    with logged(smk.log[0], "job"):
        main(smk)
