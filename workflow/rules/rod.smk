# Rod filament figures of Sec. 3: Fig. 1 (ell against f at fixed pressure p = -80,
# symmetric shapes), Fig. 2a (E_asym - E_sym against ell at v = 0.7, with the special
# lengths located by continuation: from results/rod_boundaries.nc, see below) and Fig. 2c
# (f against ell at v = 0.7, symmetric and asymmetric starts), each with shape insets.
#
# Settings: config["rod_figures"] (workflow/schemas/config.schema.yaml, which holds the
# defaults; config/README.md):
#   N                   grid intervals (null: the N of the rod sweep)
#   tol                 steady-state tolerance (null: config tol)
#   max_wall_per_point  seconds per point (null: config max_wall_per_point)
#   fig1: {pressure, ell, insets}   Fig. 1 (ell: {start, stop, step} or a list)
#   fig2: {v, ell, insets}          Figs. 2a and 2c


_ROD_SECTION = config["rod_figures"]
ROD_FIG = {
    "n": int(setting(_ROD_SECTION["N"], sweep_n("rod"))),
    "tol": float(setting(_ROD_SECTION["tol"], config["tol"])),
    "max_wall_per_point": float(
        setting(_ROD_SECTION["max_wall_per_point"], config["max_wall_per_point"])
    ),
    "fig1": {
        "pressure": float(_ROD_SECTION["fig1"]["pressure"]),
        "ell": _ROD_SECTION["fig1"]["ell"],
        "insets": [float(x) for x in _ROD_SECTION["fig1"]["insets"]],
    },
    "fig2": {
        "v": float(_ROD_SECTION["fig2"]["v"]),
        "ell": _ROD_SECTION["fig2"]["ell"],
        "insets": [float(x) for x in _ROD_SECTION["fig2"]["insets"]],
    },
    "dpi": int(config["figures"]["dpi"]),
}
# The located special lengths of Fig. 2a (vesicle.boundaries.rod_boundaries): read from
# the v row of results/rod_boundaries.nc (boundaries.smk) when the figure's v and N are
# those of a boundaries job, else located in the Fig. 2a data job itself.
_ROD_BOUNDARY_V = [float(x) for x in boundary_setting("rod", "v")]
ROD_FIG2A_BOUNDARIES = {
    "source": (
        "file"
        if any(abs(x - ROD_FIG["fig2"]["v"]) < 1e-12 for x in _ROD_BOUNDARY_V)
        and int(boundary_setting("rod", "N")) == ROD_FIG["n"]
        else "compute"
    ),
    "n": ROD_FIG["n"],
    "tol": float(boundary_setting("rod", "tol")),
    "max_wall": float(boundary_setting("rod", "max_wall")),
}
# what a data job depends on: the figure's own settings and the numerics
ROD_JOBS = {
    fig: {
        "figure": fig,
        **{k: ROD_FIG[k] for k in ("n", "tol", "max_wall_per_point")},
        **ROD_FIG[fig],
    }
    for fig in ("fig1", "fig2")
}


rule rod_fig1_data:
    priority: PRIORITY["long_data"]
    output:
        "results/rod/fig1.nc",
    log:
        "logs/rod/fig1_data.log",
    benchmark:
        "benchmarks/rod/fig1_data.tsv"
    params:
        task="fig1_data",
        job=ROD_JOBS["fig1"],
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/rod_figures.py"


rule rod_fig2c_data:
    priority: PRIORITY["long_data"]
    output:
        "results/rod/fig2c.nc",
    log:
        "logs/rod/fig2c_data.log",
    benchmark:
        "benchmarks/rod/fig2c_data.tsv"
    params:
        task="fig2c_data",
        job=ROD_JOBS["fig2"],
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/rod_figures.py"


rule rod_fig2a_data:
    input:
        branches="results/rod/fig2c.nc",
        boundaries=(
            ["results/rod_boundaries.nc"] if ROD_FIG2A_BOUNDARIES["source"] == "file" else []
        ),
    priority: PRIORITY["sweep"]
    output:
        "results/rod/fig2a.nc",
    log:
        "logs/rod/fig2a_data.log",
    params:
        task="fig2a_data",
        job={**ROD_JOBS["fig2"], "boundaries": ROD_FIG2A_BOUNDARIES},
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/rod_figures.py"


rule rod_fig1_plot:
    priority: PRIORITY["drawing"]
    input:
        "results/rod/fig1.nc",
    output:
        png=report(
            "results/figures/fig1.png",
            caption="../report/rod_fig1.rst",
            category="Rod filament (Sec. 3)",
            labels={"figure": "1"},
        ),
        pdf="results/figures/fig1.pdf",
    log:
        "logs/rod/fig1_plot.log",
    params:
        task="plot",
        dpi=ROD_FIG["dpi"],
        insets=ROD_FIG["fig1"]["insets"],
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/rod_figures.py"


rule rod_fig2a_plot:
    priority: PRIORITY["sweep"]
    input:
        "results/rod/fig2a.nc",
    output:
        png=report(
            "results/figures/fig2a.png",
            caption="../report/rod_fig2a.rst",
            category="Rod filament (Sec. 3)",
            labels={"figure": "2a"},
        ),
        pdf="results/figures/fig2a.pdf",
    log:
        "logs/rod/fig2a_plot.log",
    params:
        task="plot",
        dpi=ROD_FIG["dpi"],
        insets=ROD_FIG["fig2"]["insets"],
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/rod_figures.py"


rule rod_fig2c_plot:
    priority: PRIORITY["drawing"]
    input:
        "results/rod/fig2c.nc",
    output:
        png=report(
            "results/figures/fig2c.png",
            caption="../report/rod_fig2c.rst",
            category="Rod filament (Sec. 3)",
            labels={"figure": "2c"},
        ),
        pdf="results/figures/fig2c.pdf",
    log:
        "logs/rod/fig2c_plot.log",
    params:
        task="plot",
        dpi=ROD_FIG["dpi"],
        insets=ROD_FIG["fig2"]["insets"],
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/rod_figures.py"


TARGETS += [
    "results/rod/fig1.nc",
    "results/rod/fig2a.nc",
    "results/rod/fig2c.nc",
    *[f"results/figures/{fig}.{ext}" for fig in ("fig1", "fig2a", "fig2c") for ext in ("png", "pdf")],
]
