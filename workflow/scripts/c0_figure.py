"""The (c0, ell) diagram of the rod or the (c0, r) one of the ring at one v: the script of
the ``c0_figure`` rule (workflow/rules/phase.smk), drawn by :func:`phase_figures.draw_c0`
from the boundaries traced in c0 and the located boundaries.
"""

from phase_figures import draw_c0, logged_job

if __name__ == "__main__":
    smk = snakemake  # noqa: F821 (provided by Snakemake's script directive)
    logged_job(
        smk.log[0],
        lambda: draw_c0(
            smk.wildcards.family,
            smk.input.curves,
            smk.input.boundaries,
            smk.output.png,
            smk.output.pdf,
            int(smk.params.dpi),
        ),
    )
