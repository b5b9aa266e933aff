"""The digest of the impurity runs: the script of the ``impurity_summary`` rule
(workflow/rules/impurity.smk), :func:`impurity_figures.summary` of the runs' files ->
results/impurity/summary.json and summary.md.
"""

from impurity_figures import summary
from vesicle.model.datasets import logged

if __name__ == "__main__":
    smk = snakemake  # noqa: F821 (provided by Snakemake's script directive)
    with logged(smk.log[0], "impurity job"):
        summary(
            list(smk.input),
            list(smk.params.job["figures"]),
            smk.output.json,
            smk.output.table,
        )
