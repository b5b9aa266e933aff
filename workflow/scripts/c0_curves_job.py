"""One c0-curves job: the boundaries of one family traced in c0 at one v
(results/<family>_c0_curves.nc), the (c0, ell) or (c0, r) diagram.

The script of the ``c0_curves`` rule (``snakemake.params.job``: family, N, tol, the v,
``c0_min``, ``c0_max``, the grid of the family's c0, ``c0_start`` and the wall budget;
``snakemake.input.branches``: the branch files of each c0 at that v).  The curves start
from the branch file at ``c0_start`` and are checked against the others
(:func:`vesicle.pipeline.traced_boundaries.traced_in_c0`); a tracing that raises is
written as a curves file without points and with its message (``failed`` = 1), so that
the figure goes on.
"""

import json
import logging

from vesicle.model.datasets import logged
from vesicle.pipeline import traced_boundaries as tb
from vesicle.pipeline.curves_dataset import write_curves_file


def traced_in_c0(job, paths):
    """The curves in c0 of a ``c0_curves`` job (a failed tracing: a failed curves file)."""
    c0_range = (job["c0_min"], job["c0_max"])
    try:
        return tb.traced_in_c0(
            job["family"],
            job["v"],
            c0_range,
            job["n"],
            job["tol"],
            c0_start=job["c0_start"],
            grid=job["grid"],
            max_wall=job["max_wall"],
            branches=tb.read_branch_files(paths, by="c0"),
        )
    except (ArithmeticError, ValueError) as exc:  # (ParameterError is a ValueError)
        logging.exception("tracing in c0 failed")
        return tb.failed_c0_curves(
            job["family"],
            job["v"],
            c0_range,
            job["n"],
            job["tol"],
            f"{type(exc).__name__}: {exc}",
            c0_start=job["c0_start"],
            grid=job["grid"],
        )


def main(smk) -> None:
    job = dict(smk.params.job)
    logging.info("job %s: %s", smk.output[0], json.dumps(job))
    ds = traced_in_c0(job, smk.input.branches)
    write_curves_file(ds, smk.output[0], job, smk.input.branches)


if __name__ == "__main__":
    smk = snakemake  # noqa: F821 (provided by Snakemake's script directive)
    with logged(smk.log[0], "c0 curves job"):
        main(smk)
