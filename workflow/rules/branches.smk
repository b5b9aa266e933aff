# The branch jobs: one per (family, N, ensemble), each computing every branch of that
# ensemble once by the continuation engine (vesicle.pipeline.sweep.compute_branches), with the
# stability of every state, the special points located and a state at every parameter
# value that a sweep or a figure asks for there (the job's targets, common.smk).  Their
# files, results/branches/<family>/N<N>/v~<v>.nc (p~<p>.nc: the rod at fixed pressure;
# v~<v>_c0~<c0>.nc at a spontaneous curvature c0 other than 0, one job per (family, v, c0)),
# are what the grid datasets, the boundary datasets and the figures read.


rule branches:
    priority: PRIORITY["sweep"]
    output:
        "results/branches/{family}/N{n}/{ensemble}.nc",
    log:
        "logs/branches/{family}/N{n}/{ensemble}.log",
    benchmark:
        "benchmarks/branches/{family}/N{n}/{ensemble}.tsv"
    resources:
        mem_mb=1000,
        runtime=lambda wildcards: budget_runtime(19, branch_job_params(wildcards)["max_wall"]),
    wildcard_constraints:
        family="|".join(FILAMENTS),
        n=r"[0-9]+",
        ensemble=r"[vp]~[0-9.eE+-]+(_c0~[0-9.eE+-]+)?",
    params:
        job=branch_job_params,
    threads: SWEEP_THREADS
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/branches_job.py"
