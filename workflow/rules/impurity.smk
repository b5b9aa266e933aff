# Curvature-coupled impurities (Sec. 5): Fig. 4 from the linear theory (Eq. 26) with
# simulated rates overlaid, and the runs of Figs. 5-9 from a noisy sphere (one job and one
# file per figure), each drawn as shapes at three times and as a kymograph, and one
# summary of the five runs.
#
# Settings: config["impurity"] (all optional; defaults below, the paper's setting in
# docs/impurities.md):
#   n            grid intervals (default 64; the paper used 120)
#   t_end        simulated time of every run (default 1.0, in eta R0^4/kappa)
#   n_frames     frames stored, t = 0 and geometric in [1e-3 t_end, t_end] (default 121)
#   seed         seed of the random Legendre amplitudes of phi (default 0)
#   l_noise      largest l of the noise (default 32)
#   amplitude    bound of the uniform noise amplitudes (default 1e-3)
#   rtol         local error tolerance of the adaptive integrator (default 1e-3)
#   max_wall     wall-clock budget of one run, seconds (default 3600)
#   snapshots    three times for the shape figures, or null: the early stage, the
#                geometric mean of early and end, and t_end (default null)
#   fig4_n       N of the simulated growth rates drawn on Fig. 4, or 0 for none (default 32)
#   fig4_l_max   largest l drawn on Fig. 4 (default 10)
#   runs         {figN: {b, a2, a4, lam, d, c0, p}} to override the parameter sets

IMPURITY = config.get("impurity", {}) or {}

# The parameter sets of Figs. 5-9 (REFERENCE.md; a4 = 1, d = 1, c0 = 0 in all).
IMPURITY_RUNS = {
    "fig5": {"b": 0.1, "a2": -1.0, "a4": 1.0, "lam": 3.0, "d": 1.0, "c0": 0.0, "p": 0.0},
    "fig6": {"b": 0.1, "a2": 1.0, "a4": 1.0, "lam": 3.0, "d": 1.0, "c0": 0.0, "p": 0.0},
    "fig7": {"b": 0.1, "a2": 1.0, "a4": 1.0, "lam": 2.5, "d": 1.0, "c0": 0.0, "p": 0.0},
    "fig8": {"b": 0.05, "a2": 1.0, "a4": 1.0, "lam": 3.0, "d": 1.0, "c0": 0.0, "p": 0.0},
    "fig9": {"b": 0.1, "a2": 1.0, "a4": 1.0, "lam": 3.0, "d": 1.0, "c0": 0.0, "p": -40.0},
}
for _fig, _prm in (IMPURITY.get("runs") or {}).items():
    IMPURITY_RUNS[_fig] = {**IMPURITY_RUNS.get(_fig, IMPURITY_RUNS["fig6"]), **_prm}

IMPURITY_DEFAULTS = {
    "n": 64,
    "t_end": 1.0,
    "n_frames": 121,
    "seed": 0,
    "l_noise": 32,
    "amplitude": 1.0e-3,
    "rtol": 1.0e-3,
    "max_wall": 3600.0,
    "snapshots": None,
    "fig4_n": 32,
    "fig4_l_max": 10,
}


# the settings in use: the config's value where given, else the default
IMPURITY_SET = {
    k: (v if IMPURITY.get(k) is None else IMPURITY[k]) for k, v in IMPURITY_DEFAULTS.items()
}
_RUN_KEYS = ("n", "t_end", "n_frames", "seed", "l_noise", "amplitude", "rtol", "max_wall")
# what each run depends on: its parameter set and the run settings only
IMPURITY_JOBS = {
    fig: {"figure": fig, "params": prm, **{k: IMPURITY_SET[k] for k in _RUN_KEYS}}
    for fig, prm in IMPURITY_RUNS.items()
}
IMPURITY_PLOTS = {
    fig: {
        "figure": fig,
        "snapshots": IMPURITY_SET["snapshots"],
        "dpi": config.get("figures", {}).get("dpi", 150),
    }
    for fig in IMPURITY_RUNS
}

IMPURITY_FIGS = sorted(f for f in IMPURITY_RUNS if f != "fig4")
IMPURITY_FIG_RE = "|".join(IMPURITY_FIGS)


rule impurity_fig4:
    priority: PRIORITY["impurity_fig4"]
    output:
        png=report(
            "results/figures/fig4.png",
            caption="../report/impurity_fig4.rst",
            category="Impurities",
            subcategory="Linear stability (Fig. 4)",
            labels={"figure": "4"},
        ),
        pdf="results/figures/fig4.pdf",
        rates="results/impurity/fig4_rates.json",
    log:
        "logs/impurity/fig4.log",
    benchmark:
        "benchmarks/impurity/fig4.tsv"
    params:
        kind="fig4",
        job={
            "n": IMPURITY_SET["fig4_n"],
            "l_max": IMPURITY_SET["fig4_l_max"],
            "dpi": config.get("figures", {}).get("dpi", 150),
        },
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/impurity_figures.py"


rule impurity_run:
    priority: PRIORITY["impurity_run"]
    output:
        "results/impurity/{fig}.nc",
    log:
        "logs/impurity/{fig}_run.log",
    benchmark:
        "benchmarks/impurity/{fig}_run.tsv"
    wildcard_constraints:
        fig=IMPURITY_FIG_RE,
    params:
        kind="run",
        job=lambda wildcards: IMPURITY_JOBS[wildcards.fig],
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/impurity_figures.py"


rule impurity_figure:
    priority: PRIORITY["drawing"]
    input:
        "results/impurity/{fig}.nc",
    output:
        png=report(
            "results/figures/{fig}.png",
            caption="../report/impurity_shapes.rst",
            category="Impurities",
            subcategory="Simulations (Figs. 5-9)",
            labels={"figure": "{fig}", "plot": "shapes"},
        ),
        pdf="results/figures/{fig}.pdf",
        kymograph=report(
            "results/figures/{fig}_kymograph.png",
            caption="../report/impurity_kymograph.rst",
            category="Impurities",
            subcategory="Simulations (Figs. 5-9)",
            labels={"figure": "{fig}", "plot": "kymograph"},
        ),
    log:
        "logs/impurity/{fig}_figure.log",
    wildcard_constraints:
        fig=IMPURITY_FIG_RE,
    params:
        kind="figure",
        job=lambda wildcards: IMPURITY_PLOTS[wildcards.fig],
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/impurity_figures.py"


rule impurity_summary:
    priority: PRIORITY["drawing"]
    input:
        expand("results/impurity/{fig}.nc", fig=IMPURITY_FIGS),
    output:
        json="results/impurity/summary.json",
        table=report(
            "results/impurity/summary.md",
            caption="../report/impurity_summary.rst",
            category="Impurities",
            subcategory="Summary",
        ),
    log:
        "logs/impurity/summary.log",
    params:
        kind="summary",
        job={"figures": IMPURITY_FIGS},
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/impurity_figures.py"


TARGETS += [
    "results/figures/fig4.png",
    "results/figures/fig4.pdf",
    "results/impurity/summary.json",
    "results/impurity/summary.md",
]
TARGETS += expand("results/impurity/{fig}.nc", fig=IMPURITY_FIGS)
TARGETS += expand(
    "results/figures/{fig}{suffix}",
    fig=IMPURITY_FIGS,
    suffix=[".png", ".pdf", "_kymograph.png"],
)
