"""The grid dataset and the located boundaries of one family, read from its branch files.

Called by the ``phase_data`` rule: the branch files of the sweep's (v, c0) give, at each
grid point, the state each init follows (:func:`vesicle.pipeline.sweep.grid_piece`), joined into
``results/<family>_phase.nc`` with the phase-diagram quantities
(:func:`vesicle.pipeline.sweep.phase_dataset`: per c0 :func:`vesicle.pipeline.sweep.derive`, the
special
points of :mod:`vesicle.filaments.special_points`; the c0 along the leading dimension ``c0``); the
branch files of the boundaries' (v, c0) give ``results/<family>_boundaries.nc``
(:func:`vesicle.pipeline.located_boundaries.from_branch_files`, dims ``(c0, v, boundary)``).
Nothing is solved here but a grid value a branch file does not store (one corrector solve
from its nearest state).  A damaged branch file (truncated, not netCDF) fails the job with
one line naming it (:func:`vesicle.filaments.branch_file.open_branch_file`).
"""

import logging

from vesicle.filaments.branch_file import open_branch_file
from vesicle.model.datasets import logged, provenance, write_netcdf
from vesicle.pipeline import located_boundaries as boundary_curves
from vesicle.pipeline import sweep


def main(smk) -> None:
    job = dict(smk.params.job)
    family = job["family"]
    grid = sweep.grid_from_spec(job["grid"])
    files = {path: open_branch_file(path) for path in {*smk.input.sweep, *smk.input.boundaries}}
    sweep_files = [files[p] for p in smk.input.sweep]
    ds = sweep.phase_dataset(family, sweep_files, grid, job["inits"])
    summary = sweep.summarize(ds)
    model = {"ring_model": sweep.ring_model_of(sweep_files)} if family == "ring" else {}
    ds.attrs.update(
        sweep.sweep_attrs(
            family,
            job["n"],
            job["tol"],
            job["max_wall"],
            summary=summary,
            config=smk.config,
            branch_files=list(smk.input.sweep),
            **model,
        )
    )
    ds.attrs["description"] = (
        f"{family} phase diagram of Shibuya, Saito and Hyuga (2000): the states of the "
        f"branch files of each v at the grid of {sweep.FAMILIES[family].parameter}; "
        "status flags per point"
    )
    write_netcdf(ds, smk.output.phase)
    logging.info(sweep.format_summary(summary, f"{family} phase"))

    located = boundary_curves.from_branch_files(family, [files[p] for p in smk.input.boundaries])
    located.attrs.update(
        provenance(
            family=family,
            method=f"vesicle.filaments.special_points of vesicle.{family}_branches.compute",
            N=job["boundary_n"],
            tol=job["tol"],
            max_wall=job["max_wall"],
            branch_files=list(smk.input.boundaries),
        )
    )
    write_netcdf(located, smk.output.boundaries)
    codes = located["status"].values
    logging.info(
        "%s boundaries: %d (v, c0), %d located, %d failed",
        family,
        codes.size,
        int((codes == 0).sum()),
        int((codes == 1).sum()),
    )


if __name__ == "__main__":
    smk = snakemake  # noqa: F821 (provided by Snakemake's script directive)
    with logged(smk.log[0], "phase data job"):
        main(smk)
