#!/bin/bash
# One pass of a render split into N, as one task of a Slurm array job; submit.sh submits it:
#
#   sbatch --array=1-N [--cpus-per-task=C] render-passes.sbatch SCENE SPP N OUT [render options...]
#
# Task I renders pass I/N to OUT/pass-I.exr, keeping its exact sums in OUT/pass-I.exr.state
# (which `skyport merge` needs for a bit-exact result) and resuming that file when it runs again.
#
# Preemption: a TERM'd pass finishes its rows in flight, writes image + checkpoint and exits 130.
# This script then requeues its own task (`scontrol requeue`), so the task runs again, resumes,
# and ends COMPLETED: the merge job's afterok dependency waits for it instead of never being
# satisfied. Any other non-zero exit is a real failure and fails the task.
#
# skyport is $SKYPORT if set (submit.sh sets it), else the one on PATH.
#SBATCH --job-name=skyport-pass
#SBATCH --requeue
#SBATCH --open-mode=append
set -u

if [ $# -lt 4 ]; then
    echo "usage: sbatch --array=1-N render-passes.sbatch SCENE SPP N OUT [skyport render options...]" >&2
    exit 2
fi
scene=$1 spp=$2 n=$3 out=$4
shift 4
i=${SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch --array=1-N}
if [ "$i" -lt 1 ] || [ "$i" -gt "$n" ]; then
    echo "pass $i of $n: array index outside 1-$n" >&2
    exit 2
fi
skyport=${SKYPORT:-skyport}
cpus=${SLURM_CPUS_PER_TASK:-1}

# Signals that reach the whole job (a plain scancel, preemption) also reach this shell: trapped,
# it waits for skyport to save instead of dying first (bash runs the trap after srun returns).
trap 'echo "pass $i/$n: batch shell got SIGTERM; waiting for the pass to save"' TERM

echo "pass $i/$n: job ${SLURM_JOB_ID} (${SLURM_ARRAY_JOB_ID}_$i), run $((${SLURM_RESTART_COUNT:-0} + 1)), $(hostname -s), $(date -Is)"
# The pass is a job step: `scancel --signal=TERM <job>` and `--signal=TERM@<secs>` signal steps,
# so skyport gets exactly one TERM (a second one would make it quit without saving). Never send
# TERM to srun itself: srun answers it with SIGKILL to the step.
rc=0
srun --ntasks=1 --cpus-per-task="$cpus" "$skyport" render "$scene" --spp "$spp" --pass "$i/$n" \
    --threads "$cpus" --quiet -o "$out/pass-$i.exr" --resume "$out/pass-$i.exr.state" \
    --checkpoint-interval 5m "$@" || rc=$?

case $rc in
0)
    echo "pass $i/$n: done, $(date -Is)"
    exit 0
    ;;
130)
    echo "pass $i/$n: interrupted, image and checkpoint saved (exit 130): requeueing to resume"
    if scontrol requeue "$SLURM_JOB_ID"; then
        exit 0 # the job is requeued already; this run's exit status no longer counts
    fi
    echo "pass $i/$n: cannot requeue ${SLURM_JOB_ID}; resubmit this index to resume it" >&2
    exit 130
    ;;
*)
    echo "pass $i/$n: skyport failed with exit status $rc" >&2
    exit "$rc"
    ;;
esac
