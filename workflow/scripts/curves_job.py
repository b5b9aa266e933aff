"""One curves job: the boundaries of one family traced in v (results/<family>_curves.nc,
at c0 = 0; results/<family>_curves_c0~<c0>.nc at another c0) or in c0 at one v
(results/<family>_c0_curves.nc).

Called by the ``curves`` rule (``snakemake.params.job``: family, N, tol, the range and
grid of the boundaries' volumes, the start v, the wall budget, c0 where it is not 0;
``snakemake.input.branches``: the branch files of the start and of the grid volumes, at
that c0) or by the ``c0_curves`` rule (the job names ``v``, ``c0_min``, ``c0_max``, the
grid of the family's c0 and ``c0_start``; the branch files of each c0 at that v).  The
curves start from the start's branch file and are checked against the others
(:func:`vesicle.pipeline.traced_boundaries.traced_boundaries`,
:func:`vesicle.pipeline.traced_boundaries.
traced_in_c0`); a tracing that raises is written as a curves file without points and with
its message (``failed`` = 1), so that the figures go on.
"""

import json
import logging

from vesicle.model.datasets import logged, write_netcdf
from vesicle.pipeline import traced_boundaries as tb


def _in_c0(job, paths):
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
    trace = _in_c0 if "c0_min" in job else _in_v
    ds = trace(job, smk.input.branches)
    ds.attrs["job"] = json.dumps(job)
    ds.attrs["branch_files"] = json.dumps(list(smk.input.branches))
    write_netcdf(ds, smk.output[0])
    for i, name in enumerate(ds["boundary"].values):
        k = int(ds["curve_points"].values[i])
        logging.info(
            "%s: %d points, %.2f s; ends: %s | %s; fallback: %s",
            name,
            k,
            float(ds["wall_time"].values[i]),
            ds["lower_end_reason"].values[i],
            ds["upper_end_reason"].values[i],
            ds["curve_fallback"].values[i],
        )
    logging.info("wall time %.1f s", float(ds.attrs["wall_time_total"]))


def _in_v(job, paths):
    """The curves in v of a ``curves`` job (a failed tracing: a failed curves file)."""
    c0 = float(job.get("c0", 0.0))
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


if __name__ == "__main__":
    smk = snakemake  # noqa: F821 (provided by Snakemake's script directive)
    with logged(smk.log[0], "curves job"):
        main(smk)
