# The phase boundaries of Figs. 2b and 3c located at each reduced volume by the
# continuation engine (vesicle.boundary_curves): one job per (family, v) writes
# results/boundaries/<family>/v~<v>.nc, one job per family joins them into
# results/<family>_boundaries.nc, drawn as curves on the phase diagrams (phase.smk).
#
# Settings: config["boundaries"][family] (workflow/schemas/config.schema.yaml):
#   v         reduced volumes (null: those of the family's sweep)
#   N, tol    grid intervals and tolerance (null: the top-level N and tol)
#   max_wall  wall budget of the continuation of one branch, in seconds
# The parameter space and the per-job parameters are in common.smk.


rule boundaries_point:
    priority: PRIORITY["sweep"]
    output:
        f"results/boundaries/{{family}}/{SWEEP_PATTERN}.nc",
    log:
        f"logs/boundaries/{{family}}/{SWEEP_PATTERN}.log",
    benchmark:
        f"benchmarks/boundaries/{{family}}/{SWEEP_PATTERN}.tsv"
    wildcard_constraints:
        family="rod|ring",
        v=r"[0-9.eE+-]+",
    params:
        mode="point",
        job=boundary_job_params,
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/boundaries_job.py"


rule boundaries_assemble:
    input:
        lambda wildcards: boundary_pieces(wildcards.family),
    priority: PRIORITY["sweep"]
    output:
        "results/{family}_boundaries.nc",
    log:
        "logs/boundaries/{family}_assemble.log",
    wildcard_constraints:
        family="rod|ring",
    params:
        mode="assemble",
        job=lambda wildcards: {"family": wildcards.family},
    conda:
        "../envs/vesicle.yaml"
    script:
        "../scripts/boundaries_job.py"


TARGETS += ["results/rod_boundaries.nc", "results/ring_boundaries.nc"]
