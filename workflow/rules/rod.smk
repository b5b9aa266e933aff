# Rod filament figures of Sec. 3, read from the rod's branch files (branches.smk):
# Fig. 1 (ell against f at fixed pressure p = -80, symmetric shapes, with the located force
# maximum and the ranges unstable to an antisymmetric mode), Fig. 2a (E_asym - E_sym
# against ell at v = 0.7, with the special lengths located on the branches) and Fig. 2c
# (f against ell at v = 0.7, both starts), each with shape insets.
#
# Settings: config["rod_figures"] (defaults: workflow/schemas/config.schema.yaml;
# config/README.md):
#   N                   grid intervals (null: the N of the rod sweep)
#   fig1: {pressure, ell, insets}   Fig. 1 (ell: {start, stop, step} or a list)
#   fig2: {v, ell, insets}          Figs. 2a and 2c


rule rod_fig1:
    input:
        branch_path("rod", ROD_FIG["n"], pressure=ROD_FIG["fig1"]["pressure"]),
    priority: PRIORITY["drawing"]
    output:
        data="results/rod/fig1.nc",
        png=report(
            "results/figures/fig1.png",
            caption="../report/rod_fig1.rst",
            category="Rod filament (Sec. 3)",
            labels={"figure": "1"},
        ),
        pdf="results/figures/fig1.pdf",
    log:
        "logs/rod/fig1.log",
    benchmark:
        "benchmarks/rod/fig1.tsv"
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        job={"ell": canonical_grid(ROD_FIG["fig1"]["ell"])},
        insets=ROD_FIG["fig1"]["insets"],
        dpi=ROD_FIG["dpi"],
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/rod_fig1.py"


rule rod_fig2:
    input:
        branch_path("rod", ROD_FIG["n"], ROD_FIG["fig2"]["v"]),
    priority: PRIORITY["drawing"]
    output:
        a_data="results/rod/fig2a.nc",
        c_data="results/rod/fig2c.nc",
        a_png=report(
            "results/figures/fig2a.png",
            caption="../report/rod_fig2a.rst",
            category="Rod filament (Sec. 3)",
            labels={"figure": "2a"},
        ),
        a_pdf="results/figures/fig2a.pdf",
        c_png=report(
            "results/figures/fig2c.png",
            caption="../report/rod_fig2c.rst",
            category="Rod filament (Sec. 3)",
            labels={"figure": "2c"},
        ),
        c_pdf="results/figures/fig2c.pdf",
    log:
        "logs/rod/fig2.log",
    benchmark:
        "benchmarks/rod/fig2.tsv"
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        job={"ell": canonical_grid(ROD_FIG["fig2"]["ell"])},
        insets=ROD_FIG["fig2"]["insets"],
        dpi=ROD_FIG["dpi"],
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/rod_fig2.py"


TARGETS += [
    "results/rod/fig1.nc",
    "results/rod/fig2a.nc",
    "results/rod/fig2c.nc",
    *[f"results/figures/{fig}.{ext}" for fig in ("fig1", "fig2a", "fig2c") for ext in ("png", "pdf")],
]
