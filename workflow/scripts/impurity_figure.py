"""The figures of one impurity run: the script of the ``impurity_figure`` rule
(workflow/rules/impurity.smk), the shapes at three times
(:func:`impurity_figures.shapes_figure`) and the kymograph
(:func:`impurity_figures.kymograph_figure`) from results/impurity/figN.nc.
"""

import xarray as xr

from impurity_figures import kymograph_figure, shapes_figure
from vesicle.model.datasets import logged


def main(smk) -> None:
    job = dict(smk.params.job)
    with xr.open_dataset(smk.input[0]) as ds:
        ds = ds.load()
    name, dpi = job["figure"], int(job["dpi"])
    shapes_figure(ds, job["snapshots"], smk.output.png, smk.output.pdf, dpi, name)
    kymograph_figure(ds, smk.output.kymograph, dpi, name)


if __name__ == "__main__":
    smk = snakemake  # noqa: F821 (provided by Snakemake's script directive)
    with logged(smk.log[0], "impurity job"):
        main(smk)
