# Shibuya, Saito and Hyuga (2000): vesicles with filaments and impurities.
#   snakemake -j 2                                   default run (config/config.yaml)
#   snakemake -j 2 --configfile config/paper.yaml    the paper's resolution
#   snakemake -j 2 --directory .test                 the test config
#   snakemake results/settings.json -j 1             what a config runs
#   snakemake --report report.html                   figures and captions
# See docs/pipeline.md and config/README.md.

from snakemake.utils import min_version, validate

min_version("8.0")


# The config of a run: the files given with --configfile (merged in their order, as asked),
# or else config/config.yaml of the working directory (`--directory .test` runs
# .test/config/config.yaml), never config/config.yaml under another file. Every key the
# config leaves out gets its default from the schema, and from nowhere else
# (config/README.md).
if not workflow.overwrite_configfiles:

    configfile: "config/config.yaml"


validate(config, schema="workflow/schemas/config.schema.yaml")
# then what the schema cannot check (vesicle.pipeline.config.validate_config): in
# workflow/rules/common.smk, the first include, also before any job

# each rule file appends the files it produces
TARGETS = []


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/branches.smk"
include: "workflow/rules/phase.smk"
include: "workflow/rules/rod.smk"
include: "workflow/rules/ring.smk"
include: "workflow/rules/impurity.smk"


rule all:
    default_target: True
    input:
        TARGETS,


# `snakemake results/settings.json -j 1 [--configfile ...]`: what this config runs
# (run_settings in common.smk; config/README.md)
rule settings:
    localrule: True
    output:
        "results/settings.json",
    log:
        "logs/settings.log",
    benchmark:
        "benchmarks/settings.tsv"
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        settings=run_settings(),
    run:
        write_settings(params.settings, output[0], log[0])


onsuccess:
    for line in sweep_summaries():
        print(line)
    print(f"workflow wall time {time.perf_counter() - WORKFLOW_START:.0f} s")
