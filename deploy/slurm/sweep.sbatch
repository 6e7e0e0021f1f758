#!/bin/bash
# One task of a dicycle sweep on Slurm (docs/studies.md, "On a cluster").
#
# As an array task it runs its slice of the study, I = SLURM_ARRAY_TASK_ID - MIN of
# SLURM_ARRAY_TASK_COUNT, into $RUN/shard-I; with DICYCLE_STEP=merge (one task that
# depends on the array) it merges every shard into $RUN/merged. deploy/slurm/submit.sh
# submits both:
#
#   bash deploy/slurm/submit.sh studies/table5-iteration2.toml /shared/runs/t5 4
#
# or by hand:
#
#   export STUDY=$PWD/studies/table5-iteration2.toml RUN=/shared/runs/t5
#   array=$(sbatch --parsable --array=0-3 deploy/slurm/sweep.sbatch)
#   sbatch --dependency=afterok:${array%%;*} --export=ALL,DICYCLE_STEP=merge deploy/slurm/sweep.sbatch
#
# $RUN must be on a filesystem every node sees. A task that is requeued (preempted, a
# node lost) resumes its shard from the rows it had written (--resume).
#SBATCH --job-name=dicycle-sweep
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=01:00:00
#SBATCH --requeue
set -euo pipefail
: "${STUDY:?set STUDY to the study file (a path every node sees)}"
: "${RUN:?set RUN to the run folder (on a filesystem every node sees)}"
DICYCLE=${DICYCLE:-dicycle}
# One rayon thread per CPU Slurm gave the task, not per CPU of the node.
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}

if [ "${DICYCLE_STEP:-shard}" = merge ]; then
    exec "$DICYCLE" merge "$RUN"/shard-*/ --out "$RUN/merged"
fi
: "${SLURM_ARRAY_TASK_ID:?submit as a job array: sbatch --array=0-N-1}"
exec "$DICYCLE" sweep "$STUDY" ${DICYCLE_SETS:-} --shard-from-env \
    --out "$RUN/shard-$SLURM_ARRAY_TASK_ID" --resume
