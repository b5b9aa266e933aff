# The ring filament (Sec. 4): Figs. 3a (bending energy against the ring radius) and 3b
# (ring force against the radius, with the force from dE/dr dashed) at one reduced volume,
# from the prolate and the oblate branches, each followed up and down in r from its
# force-free shape. One job computes both branches on the grid of radii into
# results/ring/fig3ab.nc; one job follows both whole branches through their folds by
# pseudo-arclength continuation, with their located special points and r_c, into
# results/ring/fig3a_full.nc; one job draws the two figures from them (Fig. 3a: the whole
# branches). Fig. 3c is the (v, r) phase diagram of phase.smk.
#
# Settings: config["ring_figures"] (defaults: workflow/schemas/config.schema.yaml;
# config/README.md): v, r ({start, stop, step} or a list), extra_r (radii outside
# [r_min(v), r_max(v)] are recorded infeasible), N (null: config N), insets,
# energy_ylim, force_ylim, dpi (null: config figures.dpi). The whole branches use
# boundaries.ring.max_wall as the wall budget of one branch.

include: "ring_common.smk"


rule ring_fig3_data:
    priority: PRIORITY["long_data"]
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


rule ring_fig3a_full:
    priority: PRIORITY["long_data"]
    output:
        "results/ring/fig3a_full.nc",
    log:
        "logs/ring/fig3a_full.log",
    benchmark:
        "benchmarks/ring/fig3a_full.tsv"
    params:
        mode="full",
        job=ring_fig_full_params(),
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/ring_figures.py"


rule ring_fig3_figures:
    priority: PRIORITY["drawing"]
    input:
        grid="results/ring/fig3ab.nc",
        full="results/ring/fig3a_full.nc",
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
    "results/ring/fig3a_full.nc",
    "results/figures/fig3a.png",
    "results/figures/fig3a.pdf",
    "results/figures/fig3b.png",
    "results/figures/fig3b.pdf",
]
