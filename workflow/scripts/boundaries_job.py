"""The located phase boundaries of one reduced volume, or their assembly.

``point`` mode (rule ``boundaries_point``): :func:`vesicle.boundary_curves.boundaries_at`
at ``snakemake.params.job["v"]``, written to ``results/boundaries/<family>/v~<v>.nc``; a v
whose locating fails is written with status ``failed`` and its message (the job succeeds,
so the other volumes and the figures go on).  ``assemble`` mode (rule
``boundaries_assemble``): the per-v files joined into ``results/<family>_boundaries.nc``
with the provenance.
"""

import json
import logging

import xarray as xr

from vesicle import boundary_curves
from vesicle.io import logged, provenance, write_netcdf


def point(smk) -> None:
    job = dict(smk.params.job)
    logging.info("job %s: %s", smk.output[0], json.dumps(job))
    ds = boundary_curves.boundaries_at(
        job["family"], job["v"], job["n"], tol=job["tol"], max_wall=job["max_wall"]
    )
    ds.attrs.update(
        provenance(
            family=job["family"],
            method=f"vesicle.boundaries.{job['family']}_boundaries",
            N=job["n"],
            tol=job["tol"],
            max_wall=job["max_wall"],
            job=job,
        )
    )
    write_netcdf(ds, smk.output[0])
    status = boundary_curves.STATUS[int(ds["status"].values[0])]
    logging.info("%s: %s %s", smk.output[0], status, str(ds["message"].values[0]))


def assemble(smk) -> None:
    family = smk.params.job["family"]
    pieces = []
    for path in smk.input:
        with xr.open_dataset(path) as piece:
            pieces.append(piece.load())
    ds = boundary_curves.assemble(pieces, family)
    ds.attrs.update(
        provenance(
            family=family,
            method=f"vesicle.boundaries.{family}_boundaries",
            history="per-v files joined by workflow/scripts/boundaries_job.py",
            config=smk.config.get("boundaries", {}).get(family),
        )
    )
    ds.attrs.pop("job", None)
    write_netcdf(ds, smk.output[0])
    codes = ds["status"].values
    logging.info(
        "%s boundaries: %d volumes, %d located, %d failed",
        family,
        codes.size,
        int((codes == 0).sum()),
        int((codes == 1).sum()),
    )


if __name__ == "__main__":
    smk = snakemake  # noqa: F821 (provided by Snakemake's script directive)
    with logged(smk.log[0], "boundaries job"):
        (point if smk.params.mode == "point" else assemble)(smk)
