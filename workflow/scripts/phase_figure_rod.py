"""Fig. 2b, the rod's (v, ell) phase diagram: the script of the ``phase_figure_rod`` rule
(workflow/rules/phase.smk), drawn by :func:`phase_figures.draw` from
``results/rod_phase.nc``, the located boundaries and the traced curves.
"""

from phase_figures import draw_job

if __name__ == "__main__":
    draw_job(snakemake, "rod")  # noqa: F821 (provided by Snakemake's script directive)
