"""Assemble the per-v files of a sweep into ``results/<family>_phase.nc``.

Joins the pieces with xarray (dims ``v, <grid>, init[, s]``), adds the phase-diagram
quantities of :func:`vesicle.sweep.derive` and the provenance, and logs the point count,
the count per status and the median wall time per point.
"""

import logging

import xarray as xr

from vesicle import sweep
from vesicle.io import logged, write_netcdf


def main(smk) -> None:
    job = dict(smk.params.job)
    family = job["family"]
    cfg = smk.config
    pieces = []
    for path in smk.input:
        with xr.open_dataset(path) as piece:
            pieces.append(piece.load())
    ds = sweep.assemble(pieces, family)
    ds = sweep.derive(ds, family, job["force_zero_tol"])
    summary = sweep.summarize(ds)
    ds.attrs.update(
        sweep.sweep_attrs(
            family,
            job["n"],
            cfg["tol"],
            cfg["max_wall_per_point"],
            force_zero_tol=job["force_zero_tol"],
            summary=summary,
            config=cfg,
            history="per-v sweep files joined by workflow/scripts/phase_assemble.py",
        )
    )
    ds.attrs["description"] = (
        f"{family} phase diagram of Shibuya, Saito and Hyuga (2000): one branch per (v, init), "
        f"followed by continuation in {sweep.FAMILIES[family].grid}; status flags per point"
    )
    write_netcdf(ds, smk.output[0])
    logging.info(sweep.format_summary(summary, f"{family} phase"))


if __name__ == "__main__":
    smk = snakemake  # noqa: F821 (provided by Snakemake's script directive)
    with logged(smk.log[0], "assembly"):
        main(smk)
