# Snakemake profile: every job of the workflow as one SLURM job, through
# snakemake-executor-plugin-slurm (see docs/cluster.md).
#
#   snakemake --profile profiles/slurm                              default config
#   snakemake --profile profiles/slurm --configfile config/paper.yaml
#
# Run it on a login node (in tmux or screen: Snakemake submits and watches the jobs until
# the last one ends). The jobs run the same Python as the submitting Snakemake, so the
# environment must be on a file system the compute nodes share.
#
# Site settings are best given on the command line (or in a profile of your own), e.g.
#   --default-resources slurm_account=myproject slurm_partition=compute
# (that replaces the whole default-resources list below, so repeat mem_mb and runtime),
# or per rule: --set-resources branches:slurm_partition=long.
# After a failure (a job cancelled, a node lost) run the same command again: the failed
# jobs and what depends on them run, nothing else (docs/cluster.md, the fault table).
# Without slurmdbd (no sacct): --slurm-status-command squeue.

executor: slurm
jobs: 100
# submission and status queries, per second
max-jobs-per-second: 5
max-status-checks-per-second: 1
# output files written on a compute node may reach the login node late
latency-wait: 60
# a failed job (a node lost, a time limit) is submitted once more
retries: 1
keep-going: true
rerun-incomplete: true
printshellcmds: true
show-failed-logs: true

# mem_mb in MB and runtime in minutes of every job: each rule declares its own, measured
# on the paper config with a margin (workflow/rules/common.smk, docs/cluster.md "Memory and
# time of the jobs"); these apply only to a rule that declares none. threads become
# --cpus-per-task. One rule's limit: --set-resources branches:runtime=120.
default-resources:
  - mem_mb=1000
  - runtime=30
