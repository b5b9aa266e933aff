# The ring filament (Sec. 4): Figs. 3a (bending energy against the ring radius) and 3b
# (ring force against the radius, with the force from dE/dr dashed) at one reduced volume,
# read from the ring's branch file of that v (branches.smk): the prolate and oblate
# branches, each followed through its folds, with their located special points and r_c.
# One job writes results/ring/fig3ab.nc (the states at the figure's radii) and draws both
# figures.  Fig. 3c is the (v, r) phase diagram of phase.smk.
#
# Settings: config["ring_figures"] (defaults: workflow/schemas/config.schema.yaml;
# config/README.md): v, r ({start, stop, step} or a list), extra_r (radii outside
# [r_min(v), r_max(v)] are recorded infeasible), N (null: config N), insets,
# energy_ylim, force_ylim, dpi (null: config figures.dpi).


rule ring_fig3:
    input:
        branch_path("ring", ring_fig_n(), float(RING_FIG["v"])),
    priority: PRIORITY["drawing"]
    output:
        data="results/ring/fig3ab.nc",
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
        "logs/ring/fig3.log",
    benchmark:
        "benchmarks/ring/fig3.tsv"
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        radii=ring_fig_radii(),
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
