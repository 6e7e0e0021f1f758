#!/usr/bin/env bash
# A single-node Slurm cluster on this machine (munged, slurmctld, slurmd, all in a temp
# dir), the Table 5 iteration-2 study submitted as a 4-task job array with
# deploy/slurm/sweep.sbatch (its merge step waits on the array), and the merged
# variants.csv and summary.json compared byte for byte with a local run.
#
#   bash tests/cluster/slurm.sh [path/to/dicycle]      (CI: .ci/run)
#
# Installs Debian's slurm-wlm and munge where missing. Every wait has a timeout; on any
# failure the daemons' logs are printed; the daemons are stopped on every exit.
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
DICYCLE=$(realpath "${1:-${CARGO_TARGET_DIR:-target}/release/dicycle}")
[ -x "$DICYCLE" ] || { echo "slurm.sh: $DICYCLE is not built (cargo build --release)" >&2; exit 1; }

as_root() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null \
    || ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
    as_root apt-get update -qq
    DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq \
        slurmctld slurmd slurm-client munge >/dev/null
fi

T=$(mktemp -d /tmp/dicycle-slurm.XXXXXX)
chmod 755 "$T"
PIDS=()
logs() {
    for f in "$T"/munged.log "$T"/slurmctld.log "$T"/slurmd.log "$T"/run/logs/*.log; do
        [ -f "$f" ] && { echo "----- $f"; tail -n 60 "$f"; }
    done
}
fail() { echo "slurm.sh: FAILED: $*" >&2; logs >&2; exit 1; }
stop() {
    local code=$?
    # Jobs first, then the daemons, each by its own pid; wait so that no daemon outlives us.
    [ -n "${SLURM_CONF:-}" ] && scancel --quiet --user="$(id -un)" 2>/dev/null || true
    for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null || true; done
    for p in "${PIDS[@]}"; do
        for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$p" 2>/dev/null || true
    done
    [ "$code" = 0 ] && rm -rf "$T"
    exit "$code"
}
trap stop EXIT
trap 'fail "interrupted"' INT TERM

# A free TCP port on the loopback (the controller and the node daemon each take one).
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
# wait_for SECONDS WHAT COMMAND...: polls COMMAND every half second.
wait_for() {
    local secs=$1 what=$2; shift 2
    for _ in $(seq $((secs * 2))); do "$@" >/dev/null 2>&1 && return 0; sleep 0.5; done
    fail "$what (no answer in ${secs} s)"
}

# munge: a fresh key and socket of our own, so that a system munged is left alone.
mkdir -p "$T/munge" "$T/state" "$T/spool" "$T/run"
chmod 700 "$T/munge"
dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/munge/munge.key"
munged --foreground --force --key-file="$T/munge/munge.key" --socket="$T/munge/munge.sock" \
    --pid-file="$T/munge/munged.pid" --log-file="$T/munged.log" --seed-file="$T/munge/seed" &
PIDS+=($!)
wait_for 20 "munged did not start" munge -S "$T/munge/munge.sock" -n

HOST=$(hostname -s)
CPUS=$(nproc)
MEM=$(awk '/MemTotal/ { print int($2 / 1024 * 0.8) }' /proc/meminfo)
export SLURM_CONF="$T/slurm.conf"
cat >"$SLURM_CONF" <<EOF
ClusterName=dicycle-ci
SlurmctldHost=$HOST(127.0.0.1)
SlurmUser=$(id -un)
SlurmdUser=root
SlurmctldPort=$(free_port)
SlurmdPort=$(free_port)
AuthType=auth/munge
AuthInfo=socket=$T/munge/munge.sock
CredType=cred/munge
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
SlurmdTimeout=60
InactiveLimit=0
KillWait=5
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=ci Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF

slurmctld -D -i -f "$SLURM_CONF" &
PIDS+=($!)
wait_for 30 "slurmctld did not answer" scontrol ping
slurmd -D -f "$SLURM_CONF" -N "$HOST" &
PIDS+=($!)
node_up() { sinfo -h -N -o '%T' | grep -qE '^(idle|mixed|allocated)'; }
wait_for 60 "slurmd did not register the node as idle" node_up

# The study on the cluster: 4 array tasks and the merge step (deploy/slurm/sweep.sbatch).
STUDY="$ROOT/studies/table5-iteration2.toml"
RUN="$T/run"
export DICYCLE STUDY RUN
MERGE_JOB=$(bash "$ROOT/deploy/slurm/submit.sh" "$STUDY" "$RUN" 4) \
    || fail "submitting the array and its merge"
echo "slurm.sh: merge job $MERGE_JOB waits on the 4-task array"
done_() { ! squeue -h -j "$MERGE_JOB" 2>/dev/null | grep -q .; }
wait_for 300 "the jobs did not finish" done_
state=$(scontrol show job "$MERGE_JOB" 2>/dev/null | grep -o 'JobState=[A-Z]*' || echo "JobState=gone")
[ -f "$RUN/merged/summary.json" ] || fail "the merge step wrote no summary.json ($state)"

"$DICYCLE" sweep "$STUDY" --out "$T/local" >/dev/null 2>"$T/local.log" \
    || fail "the local run: $(cat "$T/local.log")"
for f in variants.csv variants.csv.sha256 study.json summary.json; do
    cmp "$T/local/$f" "$RUN/merged/$f" || fail "$f: the cluster's merge differs from the local run"
done
echo "slurm.sh: 4 array tasks merged: variants.csv, checksums, study.json and summary.json match the local run byte for byte"
echo "1 passed, 0 failed"
