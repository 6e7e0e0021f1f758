#!/usr/bin/env bash
# Submits a dicycle sweep to Slurm as an N-task job array and a merge job that runs
# once every task has succeeded (--dependency=afterok). Prints the merge job's id.
#
#   bash deploy/slurm/submit.sh STUDY RUN N [sbatch options...]
#
# STUDY and RUN must be paths every node sees. Set DICYCLE to the binary's path if it is
# not on the nodes' PATH, and DICYCLE_SETS to pass --set options ("--set model=nonlinear").
# The merged run is RUN/merged (variants.csv, study.json, summary.json); each task's log
# is RUN/logs/shard-I.log, the merge's RUN/logs/merge.log.
set -euo pipefail
[ $# -ge 3 ] || { echo "usage: submit.sh STUDY RUN N [sbatch options...]" >&2; exit 2; }
STUDY=$(realpath "$1") RUN=$(realpath -m "$2") N=$3
shift 3
case $N in ''|*[!0-9]*|0) echo "submit.sh: N = '$N': a whole number ≥ 1" >&2; exit 2 ;; esac
here=$(dirname "$(realpath "$0")")
mkdir -p "$RUN/logs"
export STUDY RUN
array=$(sbatch --parsable --array="0-$((N - 1))" --output="$RUN/logs/shard-%a.log" "$@" \
    "$here/sweep.sbatch")
array=${array%%;*}
merge=$(sbatch --parsable --dependency="afterok:$array" --kill-on-invalid-dep=yes \
    --job-name=dicycle-merge --output="$RUN/logs/merge.log" --export=ALL,DICYCLE_STEP=merge "$@" \
    "$here/sweep.sbatch")
echo "${merge%%;*}"
