"""Fig. 3c, the ring's (v, r) phase diagram of the mirror-symmetric states: the script of
the ``phase_figure_ring`` rule (workflow/rules/phase.smk), drawn by
:func:`phase_figures.draw` from ``results/ring_phase.nc``, the located boundaries and the
traced curves.
"""

from phase_figures import draw_job

if __name__ == "__main__":
    draw_job(snakemake, "ring")  # noqa: F821 (provided by Snakemake's script directive)
