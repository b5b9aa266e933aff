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

# mem_mb in MB and runtime in minutes for every job; threads become --cpus-per-task
default-resources:
  - mem_mb=1000
  - runtime=30

# Budgets of the rules in workflow/rules/*.smk, from their wall-clock limits in the
# configs: a branches job continues every branch of one family at one v, at most
# boundaries.<family>.max_wall seconds (config/paper.yaml: 600 s); phase_data assembles
# a grid and its boundaries from the branch files; the figure rules read branch files
# and draw; an impurity run has max_wall (3600 s by default). A rule not listed gets
# default-resources.
set-resources:
  branches:
    mem_mb: 2000
    runtime: 30
  phase_data:
    mem_mb: 2000
    runtime: 15
  phase_figure_rod:
    mem_mb: 2000
    runtime: 15
  phase_figure_ring:
    mem_mb: 2000
    runtime: 15
  rod_fig1:
    mem_mb: 2000
    runtime: 15
  rod_fig2:
    mem_mb: 2000
    runtime: 15
  ring_fig3:
    mem_mb: 2000
    runtime: 15
  impurity_run:
    mem_mb: 2000
    runtime: 75
  impurity_fig4:
    mem_mb: 2000
    runtime: 30
  impurity_figure:
    mem_mb: 2000
    runtime: 15
  impurity_summary:
    mem_mb: 1000
    runtime: 15
  # a curves job traces the boundaries of one family in v, each curve within
  # curves.<family>.max_wall (120 s by default; about 15 s each at N = 120)
  curves:
    mem_mb: 2000
    runtime: 15
