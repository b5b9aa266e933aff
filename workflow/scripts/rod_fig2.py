"""Figs. 2a and 2c at one reduced volume, both starts: the script of the ``rod_fig2`` rule
(workflow/rules/rod.smk), :func:`rod_figures.fig2` on the rod's branch file at the
figures' v (``fig2a.nc``, ``fig2c.nc`` and both figures).
"""

from rod_figures import fig2
from vesicle.model.datasets import logged

if __name__ == "__main__":
    smk = snakemake  # noqa: F821 (provided by Snakemake's script directive)
    p, o = smk.params, smk.output
    with logged(smk.log[0], "rod figure job"):
        fig2(
            dict(p.job),
            smk.input[0],
            o.a_data,
            o.c_data,
            o.a_png,
            o.a_pdf,
            o.c_png,
            o.c_pdf,
            p.insets,
            p.dpi,
        )
