# Curvature-coupled impurities (Sec. 5): Fig. 4 from the linear theory (Eq. 26) with
# simulated rates overlaid, and the runs of Figs. 5-9 from a noisy sphere (one job and one
# file per figure), each drawn as shapes at three times and as a kymograph, and one
# summary of the five runs.
#
# Settings: config["impurity"] (defaults: workflow/schemas/config.schema.yaml; the
# paper's setting in docs/impurities.md; config/README.md): n, t_end, n_frames, seed,
# l_noise, amplitude, rtol, max_wall, snapshots (null: automatic), fig4_n (0: no
# simulated rates on Fig. 4), fig4_l_max, and runs: the parameter sets {b, a2, a4, lam,
# d, c0, p} of Figs. 5-9 (and of any other figure name given).

IMPURITY_SET = config["impurity"]
IMPURITY_RUNS = {fig: dict(prm) for fig, prm in IMPURITY_SET["runs"].items()}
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
        "dpi": config["figures"]["dpi"],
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
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        job={
            "n": IMPURITY_SET["fig4_n"],
            "l_max": IMPURITY_SET["fig4_l_max"],
            "dpi": config["figures"]["dpi"],
        },
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/impurity_fig4.py"


rule impurity_run:
    priority: PRIORITY["impurity_run"]
    output:
        "results/impurity/{fig}.nc",
    log:
        "logs/impurity/{fig}_run.log",
    benchmark:
        "benchmarks/impurity/{fig}_run.tsv"
    resources:
        mem_mb=1000,
        runtime=lambda wildcards: budget_runtime(5, IMPURITY_JOBS[wildcards.fig]["max_wall"]),
    wildcard_constraints:
        fig=IMPURITY_FIG_RE,
    params:
        job=lambda wildcards: IMPURITY_JOBS[wildcards.fig],
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/impurity_run.py"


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
    benchmark:
        "benchmarks/impurity/{fig}_figure.tsv"
    resources:
        mem_mb=1000,
        runtime=5,
    wildcard_constraints:
        fig=IMPURITY_FIG_RE,
    params:
        job=lambda wildcards: IMPURITY_PLOTS[wildcards.fig],
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/impurity_figure.py"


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
    benchmark:
        "benchmarks/impurity/summary.tsv"
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        job={"figures": IMPURITY_FIGS},
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/impurity_summary.py"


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
