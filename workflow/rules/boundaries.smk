# The phase boundaries of Figs. 2b and 3c located at each reduced volume by the
# continuation engine (vesicle.boundary_curves): one job per (family, v) writes
# results/boundaries/<family>/v~<v>.nc, one job per family joins them into
# results/<family>_boundaries.nc, drawn as curves on the phase diagrams (phase.smk).
#
# Settings: config["boundaries"][family] (workflow/schemas/config.schema.yaml):
#   v         reduced volumes (null: those of the family's sweep)
#   N, tol    grid intervals and tolerance (null: the top-level N and tol)
#   max_wall  wall budget of the continuation of one branch, in seconds


BOUNDARY_DEFAULTS = {"max_wall": 300.0}


def boundary_setting(family, key):
    """A setting of the boundaries of ``family``, the sweep's or the top-level one if null."""
    section = (config.get("boundaries") or {}).get(family) or {}
    value = section.get(key)
    if value is not None:
        return value
    fallback = {"v": config[family]["v"], "N": config["N"], "tol": config["tol"]}
    return fallback[key] if key in fallback else BOUNDARY_DEFAULTS[key]


def boundary_space(family):
    """Paramspace of the reduced volumes of the located boundaries: one job per v."""
    values = [float(v) for v in boundary_setting(family, "v")]
    return Paramspace(pd.DataFrame({"v": values}), filename_params="*")


BOUNDARY_SPACES = {family: boundary_space(family) for family in SWEEP_FAMILIES}


def boundary_pieces(family):
    """The per-v files of the located boundaries of a family."""
    return [
        f"results/boundaries/{family}/{instance}.nc"
        for instance in BOUNDARY_SPACES[family].instance_patterns
    ]


def boundary_job_params(wildcards):
    """What one job computes, and nothing else (so another v or family does not rerun it)."""
    family = wildcards.family
    return {
        "family": family,
        "v": float(BOUNDARY_SPACES[family].instance(wildcards)["v"]),
        "n": int(boundary_setting(family, "N")),
        "tol": float(boundary_setting(family, "tol")),
        "max_wall": float(boundary_setting(family, "max_wall")),
    }


rule boundaries_point:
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
