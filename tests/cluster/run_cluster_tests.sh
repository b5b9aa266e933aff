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
    if [[ -n $RUN_PID ]]; then
        kill -TERM "$RUN_PID" 2>/dev/null
        timeout 40 tail --pid="$RUN_PID" -f /dev/null 2>/dev/null
    fi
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

# three free ports on 127.0.0.1: slurmctld, slurmd, dask scheduler
read -r CTLD_PORT SLURMD_PORT DASK_PORT < <("$PY" - <<'EOF'
import socket

socks = [socket.socket() for _ in range(3)]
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
SMK=("$PY" -m snakemake --snakefile "$ROOT/Snakefile" --show-failed-logs)
read -r -a TARGET_LIST <<<"${TARGETS-results/rod_phase.nc results/ring_phase.nc}"

# run NAME SNAKEMAKE-ARGS...: run the test config with working directory $TMP/runs/NAME
run() {
    local name=$1
    shift
    local t0=$SECONDS rc=0
    log "run '$name' started"
    # in the background, so that a signal to this script is handled at once
    timeout -k 10 "$RUN_TIMEOUT" "${SMK[@]}" --directory "$TMP/runs/$name" \
        "${TARGET_LIST[@]}" "$@" \
        >"$TMP/runs/$name.log" 2>&1 &
    RUN_PID=$!
    wait "$RUN_PID" || rc=$?
    RUN_PID=
    if ((rc == 0)); then
        pass "workflow run '$name' ($((SECONDS - t0)) s)"
    else
        ((rc == 124)) && log "run '$name' timed out after $RUN_TIMEOUT s"
        fail "workflow run '$name' (exit $rc, $((SECONDS - t0)) s; log $TMP/runs/$name.log)"
    fi
    return "$rc"
}

RUNS=()

# 1. SLURM: no slurmdbd here, so squeue reports the job states and no account is used.
jobs_before=$(squeue -h -t all -o %i | wc -l)
if run slurm --configfile "${CONFIGS[@]}" --profile "$ROOT/profiles/slurm" --slurm-no-account \
    --slurm-status-command squeue --slurm-init-seconds-before-status-checks 8 \
    --slurm-keep-successful-logs; then
    n=$(($(squeue -h -t completed -o %i | wc -l) - jobs_before))
    if ((n > 0)) && [[ -d $TMP/runs/slurm/.snakemake/slurm_logs ]]; then
        pass "SLURM ran the jobs ($n SLURM jobs completed)"
        RUNS+=(slurm)
    else
        fail "no completed SLURM jobs: the jobs did not go through SLURM"
    fi
fi

# 2. dask.distributed: a scheduler and two single-threaded workers on 127.0.0.1.
DASK_ADDRESS="tcp://127.0.0.1:$DASK_PORT"
start_daemon "$TMP/dask/scheduler.log" "$PY" -m distributed.cli.dask_scheduler \
    --host 127.0.0.1 --port "$DASK_PORT" --no-dashboard --no-show
for w in 1 2; do
    start_daemon "$TMP/dask/worker$w.log" env OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \
        MKL_NUM_THREADS=1 "$PY" -m distributed.cli.dask_worker "$DASK_ADDRESS" \
        --nthreads 1 --nworkers 1 --no-dashboard --name "worker$w" \
        --local-directory "$TMP/dask/worker$w"
done
if timeout -k 5 90 "$PY" - "$DASK_ADDRESS" <<'EOF'; then
import sys

from distributed import Client

with Client(sys.argv[1], timeout=60) as client:
    client.wait_for_workers(2, timeout=60)
EOF
    pass "dask scheduler $DASK_ADDRESS with 2 workers"
    printf 'dask:\n  scheduler_address: "%s"\n' "$DASK_ADDRESS" >"$TMP/dask/address.yaml"
    if run dask -j 2 --configfile "${CONFIGS[@]}" "$TMP/dask/address.yaml"; then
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
    fi
else
    fail "dask scheduler $DASK_ADDRESS did not get 2 workers"
fi

# 3. the plain local path (the reference)
if run local -j 2 --configfile "${CONFIGS[@]}"; then
    for name in "${RUNS[@]}"; do
        if timeout -k 10 300 "$PY" "$ROOT/tests/cluster/compare_datasets.py" \
            "$TMP/runs/local/results" "$TMP/runs/$name/results" \
            --require rod_phase.nc --require ring_phase.nc; then
            pass "results of '$name' equal those of 'local'"
        else
            fail "results of '$name' differ from those of 'local'"
        fi
    done
fi

((NFAIL == 0))
