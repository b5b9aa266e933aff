# The ring filament (Sec. 4): Figs. 3a (bending energy against the ring radius) and 3b
# (ring force against the radius, with the force from dE/dr dashed) at one reduced volume,
# from the prolate and the oblate branches, each followed up and down in r from its
# force-free shape. One job computes both branches into results/ring/fig3ab.nc; one job
# draws the two figures from it. Fig. 3c is the (v, r) phase diagram of phase.smk.
#
# Settings: config["ring_figures"] (all optional; defaults below):
#   v            reduced volume (default 0.7, the paper's)
#   r            ring radii: {start, stop, step} or a list (default 0.02 to 1.30 by 0.02)
#   extra_r      more radii, e.g. close to the geometric limits (default 1.305, 1.31,
#                1.315, 1.318); radii outside [r_min(v), r_max(v)] are recorded infeasible
#   N            grid intervals (default: config["N"])
#   insets       shapes drawn above the plots, [{init, r}] (default: six states)
#   energy_ylim  [lo, hi] of Fig. 3a (default [1.5, 3.1]; E diverges at the limits)
#   force_ylim   [lo, hi] of Fig. 3b (default [-10, 12]; f diverges at the limits)
#   dpi          resolution of the PNGs (default: config["figures"]["dpi"])

include: "ring_common.smk"


rule ring_fig3_data:
    output:
        "results/ring/fig3ab.nc",
    log:
        "logs/ring/fig3ab_data.log",
    benchmark:
        "benchmarks/ring/fig3ab_data.tsv"
    params:
        mode="data",
        job=ring_fig_data_params(),
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/ring_figures.py"


rule ring_fig3_figures:
    input:
        "results/ring/fig3ab.nc",
    output:
        a_png=report(
            "results/figures/fig3a.png",
            caption="../report/ring_fig3a.rst",
            category="Ring filament (Sec. 4)",
            labels={"figure": "3a", "quantity": "energy"},
        ),
        a_pdf="results/figures/fig3a.pdf",
        b_png=report(
            "results/figures/fig3b.png",
            caption="../report/ring_fig3b.rst",
            category="Ring filament (Sec. 4)",
            labels={"figure": "3b", "quantity": "force"},
        ),
        b_pdf="results/figures/fig3b.pdf",
    log:
        "logs/ring/fig3ab_figures.log",
    params:
        mode="figures",
        figure=ring_fig_draw_params(),
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/ring_figures.py"


TARGETS += [
    "results/ring/fig3ab.nc",
    "results/figures/fig3a.png",
    "results/figures/fig3a.pdf",
    "results/figures/fig3b.png",
    "results/figures/fig3b.pdf",
]
