# Phase diagrams of Secs. 3-4: the rod sweep in (v, ell) (Fig. 2b) and the ring sweep in
# (v, r) (Fig. 3c). One job per (family, v) computes every init's branch of that v; the
# pieces are assembled into one file per family, and the figures are drawn from it with
# the boundaries located by continuation (boundaries.smk) as curves.


rule phase_branch:
    priority: PRIORITY["sweep"]
    output:
        f"results/sweep/{{family}}/{SWEEP_PATTERN}.nc",
    log:
        f"logs/sweep/{{family}}/{SWEEP_PATTERN}.log",
    benchmark:
        f"benchmarks/sweep/{{family}}/{SWEEP_PATTERN}.tsv"
    wildcard_constraints:
        family="rod|ring",
        v=r"[0-9.eE+-]+",
    params:
        job=sweep_job_params,
    threads: SWEEP_THREADS
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/phase_point_job.py"


rule phase_assemble:
    input:
        lambda wildcards: sweep_pieces(wildcards.family),
    priority: PRIORITY["sweep"]
    output:
        "results/{family}_phase.nc",
    log:
        "logs/phase/{family}_assemble.log",
    wildcard_constraints:
        family="rod|ring",
    params:
        job=sweep_assemble_params,
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/phase_assemble.py"


rule phase_figure_rod:
    input:
        phase="results/rod_phase.nc",
        boundaries="results/rod_boundaries.nc",
    priority: PRIORITY["sweep"]
    output:
        png=report(
            "results/figures/fig2b_rod_phase.png",
            caption="../report/phase_rod.rst",
            category="Phase diagrams",
            subcategory="Rod (Sec. 3)",
            labels={"figure": "2b", "family": "rod"},
        ),
        pdf="results/figures/fig2b_rod_phase.pdf",
    log:
        "logs/phase/fig2b_rod_phase.log",
    params:
        family="rod",
        figure=figure_params("rod"),
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/phase_figures.py"


rule phase_figure_ring:
    input:
        phase="results/ring_phase.nc",
        boundaries="results/ring_boundaries.nc",
    priority: PRIORITY["sweep"]
    output:
        png=report(
            "results/figures/fig3c_ring_phase.png",
            caption="../report/phase_ring.rst",
            category="Phase diagrams",
            subcategory="Ring (Sec. 4)",
            labels={"figure": "3c", "family": "ring"},
        ),
        pdf="results/figures/fig3c_ring_phase.pdf",
    log:
        "logs/phase/fig3c_ring_phase.log",
    params:
        family="ring",
        figure=figure_params("ring"),
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/phase_figures.py"


TARGETS.extend(PHASE_TARGETS)
