# Phase diagrams of Secs. 3-4: the rod in (v, ell) (Fig. 2b) and the ring in (v, r)
# (Fig. 3c).  One job per family reads the branch files of its v (branches.smk) into the
# grid dataset results/<family>_phase.nc (at each grid point the state each init follows)
# and the located boundaries results/<family>_boundaries.nc (the special points of each
# v); another traces the boundaries in v from the branch file of one v,
# results/<family>_curves.nc (checked against the branch files of the boundaries' v);
# the figures are drawn from them, the traced curves through the located points.


rule phase_data:
    input:
        sweep=lambda wildcards: sweep_branch_files(wildcards.family),
        boundaries=lambda wildcards: boundary_branch_files(wildcards.family),
    priority: PRIORITY["sweep"]
    output:
        phase="results/{family}_phase.nc",
        boundaries="results/{family}_boundaries.nc",
    log:
        "logs/phase/{family}_data.log",
    benchmark:
        "benchmarks/phase/{family}_data.tsv"
    resources:
        mem_mb=1000,
        runtime=5,
    wildcard_constraints:
        family="|".join(FILAMENTS),
    params:
        job=lambda wildcards: phase_params(wildcards.family),
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/phase_data.py"


# the traced boundaries at each c0 of the family (tag: empty at c0 = 0, _c0~<c0> else)
rule curves:
    input:
        branches=lambda wildcards: curve_branch_files(wildcards.family, c0_of_tag(wildcards.tag)),
    priority: PRIORITY["sweep"]
    output:
        "results/{family}_curves{tag}.nc",
    log:
        "logs/phase/{family}_curves{tag}.log",
    benchmark:
        "benchmarks/phase/{family}_curves{tag}.tsv"
    resources:
        mem_mb=1000,
        runtime=5,
    wildcard_constraints:
        family="|".join(FILAMENTS),
        tag=r"(_c0~[0-9.eE+-]+)?",
    params:
        job=lambda wildcards: curve_params(wildcards.family, c0_of_tag(wildcards.tag)),
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/curves_job.py"


rule phase_figure_rod:
    input:
        phase="results/rod_phase.nc",
        boundaries="results/rod_boundaries.nc",
        curves=traced_curves("rod"),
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
    benchmark:
        "benchmarks/phase/fig2b_rod_phase.tsv"
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        figure=figure_params("rod"),
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/phase_figure_rod.py"


rule phase_figure_ring:
    input:
        phase="results/ring_phase.nc",
        boundaries="results/ring_boundaries.nc",
        curves=traced_curves("ring"),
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
    benchmark:
        "benchmarks/phase/fig3c_ring_phase.tsv"
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        figure=figure_params("ring"),
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/phase_figure_ring.py"


# Fig. 3c's companion: the lowest linearly stable state among the prolate, oblate and
# asymmetric ones at each (v, r) (state_stable_min of results/ring_phase.nc), in the
# ring's model, over the same located and traced boundaries.
rule phase_figure_ring_stable:
    input:
        phase="results/ring_phase.nc",
        boundaries="results/ring_boundaries.nc",
        curves=traced_curves("ring"),
    priority: PRIORITY["sweep"]
    output:
        png=report(
            "results/figures/fig3c_ring_phase_stable.png",
            caption="../report/phase_ring_stable.rst",
            category="Phase diagrams",
            subcategory="Ring (Sec. 4)",
            labels={"figure": "3c (stable)", "family": "ring"},
        ),
        pdf="results/figures/fig3c_ring_phase_stable.pdf",
    log:
        "logs/phase/fig3c_ring_phase_stable.log",
    benchmark:
        "benchmarks/phase/fig3c_ring_phase_stable.tsv"
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        figure=figure_params("ring"),
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/phase_figure_ring_stable.py"


# The (c0, ell) and (c0, r) diagrams at one v (c0_curves.<family>, off by default): the
# boundaries traced in c0 from the branch file at c0_start, checked against the branch
# file of every c0 of the family's sweep at that v.
rule c0_curves:
    input:
        branches=lambda wildcards: c0_curve_branch_files(wildcards.family),
    priority: PRIORITY["sweep"]
    output:
        "results/{family}_c0_curves.nc",
    log:
        "logs/phase/{family}_c0_curves.log",
    benchmark:
        "benchmarks/phase/{family}_c0_curves.tsv"
    resources:
        mem_mb=1000,
        runtime=lambda wildcards: budget_runtime(5, c0_curve_params(wildcards.family)["max_wall"]),
    wildcard_constraints:
        family="|".join(FILAMENTS),
    params:
        job=lambda wildcards: c0_curve_params(wildcards.family),
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/c0_curves_job.py"


rule c0_figure:
    input:
        curves="results/{family}_c0_curves.nc",
        boundaries="results/{family}_boundaries.nc",
    priority: PRIORITY["sweep"]
    output:
        png="results/figures/{family}_c0_{x}.png",
        pdf="results/figures/{family}_c0_{x}.pdf",
    log:
        "logs/phase/{family}_c0_{x}.log",
    benchmark:
        "benchmarks/phase/{family}_c0_{x}_figure.tsv"
    resources:
        mem_mb=1000,
        runtime=5,
    wildcard_constraints:
        family="|".join(FILAMENTS),
        x="ell|r",
    params:
        dpi=int(config["figures"]["dpi"]),
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/c0_figure.py"


TARGETS.extend(PHASE_TARGETS)
