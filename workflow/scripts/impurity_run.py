"""One run of the impurity dynamics from a noisy sphere (Figs. 5-9): the script of the
``impurity_run`` rule (workflow/rules/impurity.smk), :func:`impurity_figures.do_run` with
the run's parameter set and settings -> results/impurity/figN.nc.
"""

from impurity_figures import do_run
from vesicle.model.datasets import logged

if __name__ == "__main__":
    smk = snakemake  # noqa: F821 (provided by Snakemake's script directive)
    with logged(smk.log[0], "impurity job"):
        do_run(dict(smk.params.job), smk.output[0])
