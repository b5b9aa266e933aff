#!/usr/bin/env bash
# Run the workflow's test configuration (.test/config/config.yaml) three ways and check that the
# results agree:
#   1. through a real single-node SLURM cluster (munged, slurmctld, slurmd) with the
#      profile profiles/slurm (snakemake-executor-plugin-slurm);
#   2. locally, with the sweeps sent to a real dask.distributed cluster (one scheduler,
#      two workers on 127.0.0.1);
#   3. locally, on the plain local path.
# Every netCDF file of the local run must equal its counterpart in runs 1 and 2 (wall
# times and run-dependent attributes aside: tests/cluster/compare_datasets.py).
#
# On the way, the faults of docs/cluster.md's table, each on the real engines:
#   - SLURM: a branch job cancelled (scancel) while it runs; the same command again runs
#     that job and the phase dataset that reads it, nothing else;
#   - dask: a scheduler address where nothing listens (the branch job fails within
#     dask.connect_timeout with one line naming the address and the key, no output
#     left); worker1's process killed (SIGKILL) while it solves a branch task (the run
#     finishes, the job's log names the lost worker and the task redone, the results
#     equal the local run's); every worker killed (the job fails within
#     dask.worker_timeout naming the scheduler, no output left);
#   - a second run in the working directory of the running local run (stops at once
#     with Snakemake's lock message; the first finishes and equals the others);
#   - a branch file of the local run truncated, then replaced by text (the assembling
#     job fails naming the file and what is wrong, one line, no dataset left); deleted,
#     the same command rebuilds it and the phase dataset that reads it, nothing else,
#     equal to the SLURM run's.
# Waits are for events (a SLURM job running, a task on a worker, a lock file), polled.
#
# Needs root (apt-get, daemons as root). Everything the daemons write (keys, sockets,
# state, spool, logs, pid files) goes under one temporary folder; the runs use their own
# working directories there, so the repository's results/ is never touched. Every daemon
# started here is stopped on exit.
#
# Environment:
#   VENV              virtual environment with the project installed (default: .venv
#                     at the repository root; a relative path is taken from the current
#                     folder)
#   RUN_TIMEOUT       seconds allowed to each workflow run (default 600)
#   MAX_WALL          wall-clock budget of one branch job (every branch of one family
#                     at one v) and of one traced boundary curve in the three runs
#                     (default 600 s; empty: the test config's own)
#   TARGETS           what each run builds (default: the two phase datasets,
#                     results/rod_phase.nc results/ring_phase.nc, the rules that use
#                     SLURM jobs and the dask scheduler; empty: the whole workflow)
#   KEEP_TMP=1        keep the temporary folder (logs of the daemons and runs)
#   SKIP_APT=1        do not install slurm-wlm and munge (they must be there already)
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
VENV=${VENV:-$ROOT/.venv}
[[ -x $VENV/bin/python ]] || { echo "FAIL: no Python in VENV=$VENV"; exit 1; }
VENV=$(cd "$VENV" && pwd)
cd "$ROOT"
PY="$VENV/bin/python"
RUN_TIMEOUT=${RUN_TIMEOUT:-600}
# the plugin release this profile was tested with (installed only when missing)
SLURM_PLUGIN_REQ="snakemake-executor-plugin-slurm==2.8.0"

TMP=$(mktemp -d "${TMPDIR:-/tmp}/vesicle-cluster.XXXXXX")
PIDS=()
RUN_PID=
OTHER_PID=
NPASS=0
NFAIL=0
START=$SECONDS

log() { printf '[cluster %4ds] %s\n' "$((SECONDS - START))" "$*"; }
pass() {
    printf 'PASS: %s\n' "$*"
    NPASS=$((NPASS + 1))
}
fail() {
    printf 'FAIL: %s\n' "$*"
    NFAIL=$((NFAIL + 1))
}

# Print the tail of the daemons' and runs' logs (after a failure; the run logs hold the
# logs of failed jobs, --show-failed-logs).
show_logs() {
    local f
    for f in "$TMP"/munge/munged.log "$TMP"/slurm/log/*.log "$TMP"/dask/*.log \
        "$TMP"/runs/*.log; do
        [[ -s $f ]] || continue
        echo "----- tail of ${f#"$TMP"/}"
        tail -n 60 "$f"
    done
}

cleanup() {
    local rc=$?
    set +e
    # a workflow run still going (interrupted): Snakemake cancels its SLURM jobs
    local run_pid
    for run_pid in $RUN_PID ${OTHER_PID:-}; do
        kill -TERM "$run_pid" 2>/dev/null
        timeout 40 tail --pid="$run_pid" -f /dev/null 2>/dev/null
    done
    if [[ -n ${SLURM_CONF:-} ]] && command -v scancel >/dev/null; then
        timeout 10 scancel --user=root >/dev/null 2>&1
    fi
    # stop the daemons started here, last first: each one's process group
    local i pid
    for ((i = ${#PIDS[@]} - 1; i >= 0; i--)); do
        kill -TERM -- "-${PIDS[i]}" 2>/dev/null || kill -TERM "${PIDS[i]}" 2>/dev/null
    done
    for ((i = ${#PIDS[@]} - 1; i >= 0; i--)); do
        pid=${PIDS[i]}
        # give each one up to 10 s, then kill what is left of its group
        timeout 10 tail --pid="$pid" -f /dev/null 2>/dev/null
        kill -KILL -- "-$pid" 2>/dev/null
    done
    if ((rc == 130)); then
        fail "interrupted"
    elif ((rc != 0 && NFAIL == 0)); then
        fail "unexpected error (exit $rc)"
    fi
    if ((NFAIL)); then
        show_logs
        rc=1
    fi
    if [[ ${KEEP_TMP:-0} == 1 ]]; then
        log "kept $TMP"
    else
        rm -rf "$TMP"
    fi
    log "stopped everything; total $((SECONDS - START)) s"
    echo "cluster: $NPASS passed, $NFAIL failed"
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# Start a daemon in the foreground of a background job, in a process group of its own
# (its id is the daemon's), logging to $1.
start_daemon() {
    local logfile=$1
    shift
    setsid "$@" >"$logfile" 2>&1 </dev/null &
    PIDS+=($!)
}

# Wait up to $1 seconds for the command "${@:2}" to succeed.
wait_for() {
    local seconds=$1
    shift
    local deadline=$((SECONDS + seconds))
    until "$@" >/dev/null 2>&1; do
        ((SECONDS < deadline)) || return 1
        sleep 0.5
    done
}

# ------------------------------------------------------------------ packages
NEEDED=(munged mungekey munge unmunge slurmctld slurmd sbatch srun squeue sinfo scontrol scancel)
missing() {
    local cmd
    for cmd in "${NEEDED[@]}"; do
        command -v "$cmd" >/dev/null || echo "$cmd"
    done
}
if [[ -n $(missing) && ${SKIP_APT:-0} != 1 ]]; then
    log "installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    if ! { timeout -k 10 300 apt-get update -qq &&
        timeout -k 10 600 apt-get install -y -qq --no-install-recommends slurm-wlm munge
    } >"$TMP/apt.log" 2>&1; then
        tail -n 30 "$TMP/apt.log"
        fail "apt-get install slurm-wlm munge"
        exit 1
    fi
fi
if [[ -n $(missing) ]]; then
    fail "not found: $(missing | tr '\n' ' ')"
    exit 1
fi
if ! "$PY" -c "import snakemake_executor_plugin_slurm" 2>/dev/null; then
    log "installing $SLURM_PLUGIN_REQ (not in $VENV)"
    timeout -k 10 300 "$PY" -m pip install -q "$SLURM_PLUGIN_REQ"
fi
log "$(slurmctld -V), snakemake $("$PY" -m snakemake --version)"

# four free ports on 127.0.0.1: slurmctld, slurmd, dask scheduler, and one where nothing
# listens (an unreachable scheduler)
read -r CTLD_PORT SLURMD_PORT DASK_PORT CLOSED_PORT < <("$PY" - <<'EOF'
import socket

socks = [socket.socket() for _ in range(4)]
for s in socks:
    s.bind(("127.0.0.1", 0))
print(*(s.getsockname()[1] for s in socks))
EOF
)

mkdir -p "$TMP/bin" "$TMP/runs" "$TMP/dask"

# ------------------------------------------------------------------ munge
M="$TMP/munge"
mkdir -p "$M/etc" "$M/run" "$M/lib"
chmod 700 "$M/etc" "$M/lib"
chmod 755 "$M/run"
mungekey --create --keyfile="$M/etc/munge.key"
chmod 400 "$M/etc/munge.key"
MUNGE_SOCKET="$M/run/munge.socket"
start_daemon "$M/munged.out" munged --foreground --force \
    --key-file="$M/etc/munge.key" --socket="$MUNGE_SOCKET" --pid-file="$M/run/munged.pid" \
    --seed-file="$M/lib/munged.seed" --log-file="$M/munged.log"
if wait_for 15 test -S "$MUNGE_SOCKET" &&
    wait_for 5 bash -c "munge -n -S '$MUNGE_SOCKET' | unmunge -S '$MUNGE_SOCKET'"; then
    pass "munged is up"
else
    fail "munged did not start"
    exit 1
fi

# ------------------------------------------------------------------ SLURM
S="$TMP/slurm"
mkdir -p "$S/state" "$S/spool" "$S/log" "$S/run"
NCPU=$(nproc)
MEM_MB=$(awk '/MemTotal/ {m = int($2 / 1024) - 1024; print (m > 8000 ? 8000 : m)}' /proc/meminfo)
cat >"$S/slurm.conf" <<EOF
ClusterName=vesicle-ci
SlurmctldHost=localhost
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$MUNGE_SOCKET
CredType=cred/munge
StateSaveLocation=$S/state
SlurmdSpoolDir=$S/spool
SlurmctldPidFile=$S/run/slurmctld.pid
SlurmdPidFile=$S/run/slurmd.pid
SlurmctldLogFile=$S/log/slurmctld.log
SlurmdLogFile=$S/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SlurmdParameters=config_overrides
ReturnToService=2
MinJobAge=900
KillWait=5
InactiveLimit=0
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$NCPU RealMemory=$MEM_MB State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$S/slurm.conf"
# The plugin's job step drops SLURM_CONF before its inner srun: restore it on the way.
cat >"$TMP/bin/srun" <<EOF
#!/bin/sh
export SLURM_CONF="$SLURM_CONF"
exec $(command -v srun) "\$@"
EOF
chmod +x "$TMP/bin/srun"
export PATH="$TMP/bin:$PATH"

start_daemon "$S/log/slurmctld.out" slurmctld -D -i -f "$SLURM_CONF"
wait_for 30 scontrol ping || { fail "slurmctld did not answer"; exit 1; }
start_daemon "$S/log/slurmd.out" slurmd -D -N localhost -f "$SLURM_CONF"
node_idle() { [[ $(sinfo -h -n localhost -o %T) == idle* ]]; }
if wait_for 40 node_idle; then
    pass "SLURM is up ($(sinfo -h -o '%P %D %T %c CPUs'))"
else
    fail "SLURM node not idle: $(sinfo -h -o '%T %E' 2>&1)"
    exit 1
fi
if [[ $(timeout -k 5 30 srun -N1 -n1 -t 1 hostname 2>&1) == "$(hostname)" ]]; then
    pass "srun runs a job step"
else
    fail "srun could not run a job step"
    exit 1
fi

# ------------------------------------------------------------------ workflow runs
# The test config, with one change made alike in the three runs: a wall-clock budget per
# branch job and per traced curve high enough that a busy machine cannot cut one short
# (a branch or curve cut short ends where its budget ran out, so the results would
# depend on the load rather than on where the jobs ran). MAX_WALL= keeps the test
# config's.
CONFIGS=("$ROOT/.test/config/config.yaml")
if [[ -n ${MAX_WALL-600} ]]; then
    printf 'boundaries:\n  rod: {max_wall: %s}\n  ring: {max_wall: %s}\n' \
        "${MAX_WALL-600}" "${MAX_WALL-600}" >"$TMP/budget.yaml"
    printf 'curves:\n  rod: {max_wall: %s}\n  ring: {max_wall: %s}\n' \
        "${MAX_WALL-600}" "${MAX_WALL-600}" >>"$TMP/budget.yaml"
    CONFIGS+=("$TMP/budget.yaml")
fi
# The faults met here are those of the executors, not of the ring's physics: the ring's
# mirror-symmetric branches only (its asymmetric branches, most of a ring branch job's
# time, run in the test suite's own run of the test config). RING_INITS= keeps the
# test config's.
if [[ -n ${RING_INITS-prolate, oblate} ]]; then
    printf 'ring:\n  inits: [%s]\n' "${RING_INITS-prolate, oblate}" >"$TMP/ring.yaml"
    CONFIGS+=("$TMP/ring.yaml")
fi
SMK=("$PY" -m snakemake --snakefile "$ROOT/Snakefile" --show-failed-logs)
read -r -a TARGET_LIST <<<"${TARGETS-results/rod_phase.nc results/ring_phase.nc}"

# start_run LOG DIR SNAKEMAKE-ARGS...: start a workflow run in the background (RUN_PID),
# working directory $TMP/runs/DIR, output into $TMP/runs/LOG.log, within RUN_TIMEOUT
start_run() {
    local name=$1 dir=$2
    shift 2
    log "run '$name' started"
    RUN_T0=$SECONDS
    timeout -k 10 "$RUN_TIMEOUT" "${SMK[@]}" --directory "$TMP/runs/$dir" "$@" \
        >"$TMP/runs/$name.log" 2>&1 &
    RUN_PID=$!
}

# finish_run LOG: wait for the run started last; RUN_RC its exit status, RUN_S its seconds
finish_run() {
    RUN_RC=0
    wait "$RUN_PID" || RUN_RC=$?
    RUN_PID=
    RUN_S=$((SECONDS - RUN_T0))
    ((RUN_RC == 124)) && log "run '$1' timed out after $RUN_TIMEOUT s"
    return 0
}

# run NAME SNAKEMAKE-ARGS...: the targets with working directory $TMP/runs/NAME; PASS if it
# succeeds (in the background, so that a signal to this script is handled at once)
run() {
    local name=$1
    shift
    start_run "$name" "$name" "${TARGET_LIST[@]}" "$@"
    finish_run "$name"
    if ((RUN_RC == 0)); then
        pass "workflow run '$name' ($RUN_S s)"
    else
        fail "workflow run '$name' (exit $RUN_RC, $RUN_S s; log $TMP/runs/$name.log)"
    fi
    return "$RUN_RC"
}

# attempt LOG DIR SNAKEMAKE-ARGS...: a run that may fail, waited for (RUN_RC, RUN_S)
attempt() {
    start_run "$@"
    finish_run "$1"
}

# job_stats LOG: the jobs a run ran, "rule=count ..." sorted (its last "Job stats" table)
job_stats() {
    awk '/^Job stats:/ { table = ""; reading = 1; inside = 0; next }
        reading && /^---/ { inside = 1; next }
        reading && inside && NF == 2 && $1 != "total" { table = table $1 "=" $2 "\n"; next }
        reading && inside { reading = 0; inside = 0 }
        END { printf "%s", table }' "$1" | sort | tr '\n' ' ' | sed 's/ $//'
}

# leftovers DIR: the netCDF and temporary files under DIR/results (none expected)
leftovers() {
    [[ -d $1/results ]] || return 0
    find "$1/results" -type f \( -name '*.nc' -o -name '*.tmp' \) -printf '%P '
}

# log_seconds LOG: seconds from the first to the last time stamp of a job's log
log_seconds() {
    local stamps
    stamps=$(grep -oE '^[0-9]{4}-[0-9]{2}-[0-9]{2} [0-9:]{8}' "$1") || true
    [[ -n $stamps ]] || { echo 9999; return; }
    echo $(($(date -d "$(tail -n 1 <<<"$stamps")" +%s) - $(date -d "$(head -n 1 <<<"$stamps")" +%s)))
}

# check_fault NAME DIR EXPECTED LIMIT [FILE...]: the run NAME in $TMP/runs/DIR (just
# waited for) failed, Snakemake reported the failed job, the line EXPECTED is in the run's
# output and in the failed job's log, that log has one error line and no traceback and
# spans at most LIMIT seconds, and no output is left: none of FILE... (paths in DIR), or
# without FILE no netCDF or temporary file at all under DIR/results
check_fault() {
    local name=$1 dir=$2 expected=$3 limit=$4 job_log left secs=9999 f
    shift 4
    job_log=$(grep -rlF "$expected" "$TMP/runs/$dir/logs" 2>/dev/null | head -n 1) || true
    if (($#)); then
        left=
        for f in "$@"; do
            [[ -e $TMP/runs/$dir/$f ]] && left+="$f "
        done
    else
        left=$(leftovers "$TMP/runs/$dir")
    fi
    [[ -n $job_log ]] && secs=$(log_seconds "$job_log")
    if ((RUN_RC != 0)) && [[ -n $job_log && -z $left ]] &&
        grep -qF "$expected" "$TMP/runs/$name.log" &&
        (($(grep -c "ERROR" "$job_log") == 1)) && ! grep -q Traceback "$job_log" &&
        grep -q "Error in rule" "$TMP/runs/$name.log" && ((secs <= limit)); then
        pass "$name: the job failed ${secs} s after its start (limit $limit s) with one line, no output left: $(grep -ohF "$expected" "$job_log" | head -n 1)..."
        grep -h "ERROR" "$job_log" | sed 's/^/    /'
    else
        fail "$name: exit $RUN_RC, job log '${job_log:-none}' (${secs} s), left '$left', expected: $expected"
    fi
}

RUNS=()

# 1. SLURM: no slurmdbd here, so squeue reports the job states and no account is used.
# One branch job of the rod (the short ones) is cancelled (scancel) while it runs, in a
# run without retries (--retries 0; the profile's one retry would resubmit it): the run
# fails, and the same command run again runs that job and the phase dataset that reads
# it, nothing else.
SLURM_ARGS=("${TARGET_LIST[@]}" --configfile "${CONFIGS[@]}" --profile "$ROOT/profiles/slurm"
    --slurm-no-account --slurm-status-command squeue
    --slurm-init-seconds-before-status-checks 8 --slurm-keep-successful-logs --retries 0)
running_branch_job() {
    squeue -h -t running -o '%i %k' | awk '$2 ~ /^rule_branches_wildcards_rod_/' | head -n 1
}
has_running_branch_job() { [[ -n $(running_branch_job) ]]; }
jobs_before=$(squeue -h -t all -o %i | wc -l)
start_run slurm slurm "${SLURM_ARGS[@]}"
cancelled=
if wait_for "$RUN_TIMEOUT" has_running_branch_job; then
    read -r cancelled cancelled_comment < <(running_branch_job) || true
    if [[ -n $cancelled ]]; then
        scancel "$cancelled" || log "scancel $cancelled failed"
        log "cancelled SLURM job $cancelled ($cancelled_comment)"
    fi
fi
finish_run slurm
if [[ -z $cancelled ]]; then
    fail "no branch job seen running on SLURM (run exit $RUN_RC)"
elif ((RUN_RC == 0)); then
    fail "the run with SLURM job $cancelled cancelled succeeded ($RUN_S s)"
else
    pass "run 'slurm' stopped after SLURM job $cancelled was cancelled (exit $RUN_RC, $RUN_S s)"
    # the cancelled job's wildcards as the plugin's comment spells them (rod_36_v~0.85)
    wildcards=${cancelled_comment#rule_branches_wildcards_}
    attempt slurm-rerun slurm "${SLURM_ARGS[@]}"
    stats=$(job_stats "$TMP/runs/slurm-rerun.log")
    rerun=$(sed -nE 's/^ *wildcards: family=([^,]+), n=([^,]+), ensemble=(.+)$/\1_\2_\3/p' \
        "$TMP/runs/slurm-rerun.log" | sort -u | tr '\n' ' ')
    if ((RUN_RC == 0)) && [[ $stats == "branches=1 phase_data=1" && ${rerun% } == "$wildcards" ]]; then
        pass "the same command again ran the cancelled job ($wildcards) and the phase dataset that reads it, nothing else ($RUN_S s)"
        n=$(($(squeue -h -t completed -o %i | wc -l) - jobs_before))
        if ((n > 0)) && [[ -d $TMP/runs/slurm/.snakemake/slurm_logs ]]; then
            pass "SLURM ran the jobs ($n SLURM jobs completed)"
            RUNS+=(slurm)
        else
            fail "no completed SLURM jobs: the jobs did not go through SLURM"
        fi
    else
        fail "the rerun (exit $RUN_RC) ran '$stats' (branch jobs: $rerun), not the cancelled job ($wildcards) and one phase_data"
    fi
fi

# 2. dask.distributed. First a scheduler address where nothing listens: the branch job
# fails within dask.connect_timeout with one line naming the address and the key.
CONNECT_TIMEOUT=5
printf 'dask:\n  scheduler_address: "tcp://127.0.0.1:%s"\n  connect_timeout: %s\n' \
    "$CLOSED_PORT" "$CONNECT_TIMEOUT" >"$TMP/dask/unreachable.yaml"
attempt dask-unreachable dask-unreachable -j 1 results/rod_phase.nc \
    --configfile "${CONFIGS[@]}" "$TMP/dask/unreachable.yaml"
check_fault dask-unreachable dask-unreachable \
    "the dask.distributed scheduler tcp://127.0.0.1:$CLOSED_PORT (config key dask.scheduler_address) did not answer within $CONNECT_TIMEOUT s" \
    $((CONNECT_TIMEOUT + 10))

# A scheduler and two single-threaded workers on 127.0.0.1 for the sweeps of a run;
# worker1's process is killed (SIGKILL) while it solves a branch task: its nanny starts
# it again, the scheduler redoes the task, the job's log says so, and the results equal
# the local run's.
DASK_ADDRESS="tcp://127.0.0.1:$DASK_PORT"
start_daemon "$TMP/dask/scheduler.log" "$PY" -m distributed.cli.dask_scheduler \
    --host 127.0.0.1 --port "$DASK_PORT" --no-dashboard --no-show
WORKER_PIDS=()
for w in 1 2; do
    start_daemon "$TMP/dask/worker$w.log" env OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \
        MKL_NUM_THREADS=1 "$PY" -m distributed.cli.dask_worker "$DASK_ADDRESS" \
        --nthreads 1 --nworkers 1 --no-dashboard --name "worker$w" \
        --local-directory "$TMP/dask/worker$w"
    WORKER_PIDS+=("${PIDS[-1]}")
done
if timeout -k 5 90 "$PY" - "$DASK_ADDRESS" <<'EOF'; then
import sys

from distributed import Client

with Client(sys.argv[1], timeout=60) as client:
    client.wait_for_workers(2, timeout=60)
EOF
    pass "dask scheduler $DASK_ADDRESS with 2 workers"
    printf 'dask:\n  scheduler_address: "%s"\n' "$DASK_ADDRESS" >"$TMP/dask/address.yaml"
    start_run dask dask -j 2 "${TARGET_LIST[@]}" --configfile "${CONFIGS[@]}" \
        "$TMP/dask/address.yaml"
    # the first task worker1 runs: its worker process is killed
    killed=$(timeout -k 5 "$RUN_TIMEOUT" "$PY" - "$DASK_ADDRESS" <<'EOF'
import os
import signal
import sys
import time

from distributed import Client

with Client(sys.argv[1], timeout=30) as client:
    while True:
        names = {a: w["name"] for a, w in client.scheduler_info()["workers"].items()}
        for addr, keys in client.processing().items():
            if keys and names.get(addr) == "worker1":
                pid = client.run(os.getpid, workers=[addr])[addr]
                os.kill(pid, signal.SIGKILL)
                print(addr, pid)
                sys.exit(0)
        time.sleep(0.2)
EOF
    ) || killed=""
    [[ -n $killed ]] && log "killed the process of dask worker1 (address, pid): $killed"
    finish_run dask
    if ((RUN_RC == 0)); then
        pass "workflow run 'dask' ($RUN_S s)"
        # the tasks the scheduler saw finish, by name
        done_tasks=$(timeout -k 5 60 "$PY" - "$DASK_ADDRESS" <<'EOF'
import sys

from distributed import Client


def finished(dask_scheduler):
    prefixes = dask_scheduler.task_prefixes.items()
    return {name: p.state_counts.get("memory", 0) for name, p in prefixes}


with Client(sys.argv[1], timeout=30) as client:
    counts = client.run_on_scheduler(finished)
print(" ".join(f"{n} x{k}" for n, k in sorted(counts.items()) if k))
EOF
        ) || done_tasks=""
        if [[ -n $done_tasks ]]; then
            pass "the sweeps ran on the dask.distributed cluster (tasks done: $done_tasks)"
            RUNS+=(dask)
        else
            fail "the dask.distributed scheduler ran no task: the sweeps ran locally"
        fi
        lost_addr=${killed%% *}
        lost=$(grep -rh "dask.distributed worker worker1 ($lost_addr) lost; its task(s)" \
            "$TMP/runs/dask/logs/branches" 2>/dev/null | head -n 1) || true
        redone=$(grep -rh "redone after the loss of worker worker1 ($lost_addr)" \
            "$TMP/runs/dask/logs/branches" 2>/dev/null | head -n 1) || true
        if [[ -n $killed && -n $lost && -n $redone ]]; then
            pass "worker1 killed mid-task: the job's log names it and the task redone (${lost#* WARNING }; ${redone#* INFO })"
        else
            fail "worker1 killed ('$killed'): the job logs name the loss '$lost' and the redone task '$redone'"
        fi
    else
        fail "workflow run 'dask' with worker1 killed (exit $RUN_RC, $RUN_S s; log $TMP/runs/dask.log)"
    fi

    # every worker gone: the job fails within dask.worker_timeout, naming the scheduler
    for pid in "${WORKER_PIDS[@]}"; do
        kill -KILL -- "-$pid" 2>/dev/null
        wait "$pid" 2>/dev/null || true
    done
    WORKER_TIMEOUT=5
    printf 'dask:\n  scheduler_address: "%s"\n  worker_timeout: %s\n' \
        "$DASK_ADDRESS" "$WORKER_TIMEOUT" >"$TMP/dask/noworkers.yaml"
    attempt dask-noworkers dask-noworkers -j 1 results/rod_phase.nc \
        --configfile "${CONFIGS[@]}" "$TMP/dask/noworkers.yaml"
    check_fault dask-noworkers dask-noworkers \
        "no worker on the dask.distributed scheduler $DASK_ADDRESS (config key dask.scheduler_address) for $WORKER_TIMEOUT s (dask.worker_timeout)" \
        $((WORKER_TIMEOUT + 15))
else
    fail "dask scheduler $DASK_ADDRESS did not get 2 workers"
fi

# 3. the plain local path (the reference). A second run of the same command in the same
# working directory, started while the first runs, stops at once with Snakemake's lock
# message; the first goes on and its results equal the others'.
LOCAL_ARGS=(-j 2 "${TARGET_LIST[@]}" --configfile "${CONFIGS[@]}")
start_run local local "${LOCAL_ARGS[@]}"
local_pid=$RUN_PID
local_t0=$RUN_T0
locked() { compgen -G "$TMP/runs/local/.snakemake/locks/*" >/dev/null; }
OTHER_PID=$local_pid
if wait_for "$RUN_TIMEOUT" locked; then
    attempt local-second local "${LOCAL_ARGS[@]}"
    if ((RUN_RC != 0)) && grep -q "LockException" "$TMP/runs/local-second.log"; then
        pass "a second run in the same directory stopped at once (exit $RUN_RC, $RUN_S s) with Snakemake's lock message"
    else
        fail "a second run in the same directory: exit $RUN_RC, $RUN_S s, no lock message"
    fi
else
    fail "the local run never locked its directory"
fi
RUN_PID=$local_pid
RUN_T0=$local_t0
OTHER_PID=
finish_run local
if ((RUN_RC == 0)); then
    pass "workflow run 'local' ($RUN_S s), unharmed by the second"
    for name in "${RUNS[@]}"; do
        if timeout -k 10 300 "$PY" "$ROOT/tests/cluster/compare_datasets.py" \
            "$TMP/runs/local/results" "$TMP/runs/$name/results" \
            --require rod_phase.nc --require ring_phase.nc; then
            pass "results of '$name' equal those of 'local'"
        else
            fail "results of '$name' differ from those of 'local'"
        fi
    done

    # 4. a damaged part file: a branch file of the rod cut to half its length, then
    # replaced by text. The job assembling it fails each time naming the file and what is
    # wrong; deleting it and running the same command again rebuilds it and what reads it.
    L=$TMP/runs/local
    damaged=$(cd "$L" && find results/branches/rod -name '*.nc' | sort | tail -n 1)
    truncate -s $(($(stat -c %s "$L/$damaged") / 2)) "$L/$damaged"
    attempt local-truncated local "${LOCAL_ARGS[@]}"
    check_fault local-truncated local "damaged file $damaged: truncated: " "$RUN_TIMEOUT" \
        results/rod_phase.nc results/rod_boundaries.nc
    printf 'not a dataset\n' >"$L/$damaged"
    attempt local-not-netcdf local "${LOCAL_ARGS[@]}"
    check_fault local-not-netcdf local "damaged file $damaged: not a netCDF file" "$RUN_TIMEOUT" \
        results/rod_phase.nc results/rod_boundaries.nc
    rm -f "${L:?}/$damaged"
    attempt local-rebuilt local "${LOCAL_ARGS[@]}"
    stats=$(job_stats "$TMP/runs/local-rebuilt.log")
    rebuilt=$(grep -c "output: $damaged" "$TMP/runs/local-rebuilt.log") || true
    if ((RUN_RC == 0)) && [[ $stats == "branches=1 phase_data=1" ]] && ((rebuilt == 1)); then
        pass "deleted and run again: that branch job and the phase dataset that reads it ran, nothing else ($RUN_S s)"
        for name in "${RUNS[@]:0:1}"; do
            if timeout -k 10 300 "$PY" "$ROOT/tests/cluster/compare_datasets.py" \
                "$L/results" "$TMP/runs/$name/results" \
                --require rod_phase.nc --require ring_phase.nc; then
                pass "the rebuilt results equal those of '$name'"
            else
                fail "the rebuilt results differ from those of '$name'"
            fi
        done
    else
        fail "deleted and run again: exit $RUN_RC, ran '$stats'"
    fi
else
    fail "workflow run 'local' (exit $RUN_RC, $RUN_S s; log $TMP/runs/local.log)"
fi

((NFAIL == 0))
