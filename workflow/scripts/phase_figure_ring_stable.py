"""Fig. 3c's companion, the lowest linearly stable state among the prolate, oblate and
asymmetric ones at each (v, r): the script of the ``phase_figure_ring_stable`` rule
(workflow/rules/phase.smk), drawn by :func:`phase_figures.draw` from
``results/ring_phase.nc``, the located boundaries and the traced curves.
"""

from phase_figures import draw_job

if __name__ == "__main__":
    draw_job(snakemake, "ring_stable")  # noqa: F821 (provided by Snakemake's script directive)
