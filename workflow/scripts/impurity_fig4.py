"""Fig. 4, the growth rates of Eq. 26 with the rates measured in simulations: the script of
the ``impurity_fig4`` rule (workflow/rules/impurity.smk), :func:`impurity_figures.fig4`.
"""

from impurity_figures import fig4
from vesicle.model.datasets import logged

if __name__ == "__main__":
    smk = snakemake  # noqa: F821 (provided by Snakemake's script directive)
    with logged(smk.log[0], "impurity job"):
        fig4(dict(smk.params.job), smk.output.png, smk.output.pdf, smk.output.rates)
