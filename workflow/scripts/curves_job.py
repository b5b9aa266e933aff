"""One curves job: the boundaries of one family traced in v (results/<family>_curves.nc,
at c0 = 0; results/<family>_curves_c0~<c0>.nc at another c0).

The script of the ``curves`` rule (``snakemake.params.job``: family, N, tol, the range and
grid of the boundaries' volumes, the start v, the wall budget, c0 where it is not 0;
``snakemake.input.branches``: the branch files of the start and of the grid volumes, at
that c0).  The curves start from the start's branch file and are checked against the
others (:func:`vesicle.pipeline.traced_boundaries.traced_boundaries`); a tracing that
raises is written as a curves file without points and with its message (``failed`` = 1),
so that the figures go on.  The boundaries traced in c0 are the ``c0_curves`` rule's
(c0_curves_job.py).
"""

import json
import logging

from vesicle.model.datasets import logged
from vesicle.pipeline import traced_boundaries as tb
from vesicle.pipeline.curves_dataset import write_curves_file


def traced_in_v(job, paths):
    """The curves in v of a ``curves`` job (a failed tracing: a failed curves file)."""
    c0 = float(job.get("c0", 0.0))  # a param only where it is not 0 (common.smk)
    v_range = (job["v_min"], job["v_max"])
    try:
        ds = tb.traced_boundaries(
            job["family"],
            v_range,
            job["n"],
            job["tol"],
            v_start=job["v_start"],
            grid=job["grid"],
            max_wall=job["max_wall"],
            branches=tb.read_branch_files(paths),
            c0=c0,
        )
    except (ArithmeticError, ValueError) as exc:  # (ParameterError is a ValueError)
        message = f"{type(exc).__name__}: {exc}"
        logging.exception("tracing failed")
        ds = tb.failed_curves(
            job["family"],
            v_range,
            job["n"],
            job["tol"],
            message,
            v_start=job["v_start"],
            grid=job["grid"],
        )
        ds.attrs["c0"] = c0
    return ds


def main(smk) -> None:
    job = dict(smk.params.job)
    logging.info("job %s: %s", smk.output[0], json.dumps(job))
    ds = traced_in_v(job, smk.input.branches)
    write_curves_file(ds, smk.output[0], job, smk.input.branches)


if __name__ == "__main__":
    smk = snakemake  # noqa: F821 (provided by Snakemake's script directive)
    with logged(smk.log[0], "curves job"):
        main(smk)
