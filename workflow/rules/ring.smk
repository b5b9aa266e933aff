# The ring filament (Sec. 4): Figs. 3a (bending energy against the ring radius) and 3b
# (ring force against the radius, with the force from dE/dr dashed) at one reduced volume,
# read from the ring's branch file of that v (branches.smk): the prolate and oblate
# branches, each followed through its folds, with their located special points and r_c.
# One job writes results/ring/fig3ab.nc (the states at the figure's radii) and draws both
# figures.  Fig. 3c is the (v, r) phase diagram of phase.smk.
#
# Settings: config["ring_figures"] (all optional; defaults in common.smk):
#   v            reduced volume (default 0.7, the paper's)
#   r            ring radii: {start, stop, step} or a list (default 0.02 to 1.30 by 0.02)
#   extra_r      more radii, e.g. close to the geometric limits (default 1.305, 1.31,
#                1.315, 1.318); radii outside [r_min(v), r_max(v)] are recorded infeasible
#   N            grid intervals (default: config["N"])
#   insets       shapes drawn above the plots, [{init, r}] (default: seven states)
#   energy_ylim  [lo, hi] of Fig. 3a (default [1.5, 4.6]: the parts past the folds; E
#                diverges at the limits)
#   force_ylim   [lo, hi] of Fig. 3b (default [-10, 12]; f diverges at the limits)
#   dpi          resolution of the PNGs (default: config["figures"]["dpi"])


rule ring_fig3:
    input:
        branch_path("ring", ring_fig_n(), float(ring_fig_setting("v"))),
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
    params:
        radii=ring_fig_radii(),
        figure={
            "insets": [dict(x) for x in ring_fig_setting("insets")],
            "energy_ylim": ring_fig_setting("energy_ylim"),
            "force_ylim": ring_fig_setting("force_ylim"),
            "dpi": int(
                config["figures"]["dpi"]
                if ring_fig_setting("dpi") is None
                else ring_fig_setting("dpi")
            ),
        },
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
