# Shibuya, Saito and Hyuga (2000): vesicles with filaments and impurities.
#   snakemake -j 2                                   default run (config/config.yaml)
#   snakemake -j 2 --configfile config/paper.yaml    the paper's resolution
#   snakemake --report report.html                   figures and captions
# See docs/pipeline.md.

from snakemake.utils import min_version, validate

min_version("8.0")


configfile: "config/config.yaml"


validate(config, schema="workflow/schemas/config.schema.yaml")
# then what the schema cannot check (vesicle.config.validate_config): in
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


onsuccess:
    for line in sweep_summaries():
        print(line)
    print(f"workflow wall time {time.perf_counter() - WORKFLOW_START:.0f} s")
