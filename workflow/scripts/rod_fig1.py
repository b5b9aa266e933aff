"""Fig. 1, ell against f at fixed pressure: the script of the ``rod_fig1`` rule
(workflow/rules/rod.smk), :func:`rod_figures.fig1` on the rod's branch file at the
figure's pressure (``fig1.nc`` and the figure).
"""

from rod_figures import fig1
from vesicle.model.datasets import logged

if __name__ == "__main__":
    smk = snakemake  # noqa: F821 (provided by Snakemake's script directive)
    p, o = smk.params, smk.output
    with logged(smk.log[0], "rod figure job"):
        fig1(dict(p.job), smk.input[0], o.data, o.png, o.pdf, p.insets, p.dpi)
