#!/bin/bash
# One task of a study as a SLURM job array: task i runs case i of the study file.
#
#   scripts/slurm/submit STUDY.yaml [--set KEY=VALUE ...] [SBATCH OPTIONS...]
#   (array + dependent collect)
# or by hand:
#   sbatch --array=0-$((N-1)) scripts/slurm/study.sbatch STUDY.yaml [--set KEY=VALUE ...]
#   (N: the first line of `sparge-pipe study plan STUDY.yaml [--set ...]`)
#
# Five minutes before the time limit SLURM sends SIGTERM to this script (--signal),
# which passes it on: the running stage pauses with a periodic checkpoint and
# sparge-pipe exits with status 75; the task is then requeued and continues where
# it stopped. A finished case exits 0; a failure keeps its status (and the case's
# FAILED file says why). Environment: SPARGE_PIPE (the binary; default
# sparge-pipe on PATH), SPARGE_STUDY_ARGS (extra `study run` arguments).
#SBATCH --job-name=sparge-study
#SBATCH --signal=B:TERM@300
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=slurm-%A_%a.out
#SBATCH --cpus-per-task=1
set -u
study="${1:?usage: sbatch --array=0-N study.sbatch STUDY.yaml [--set KEY=VALUE ...]}"
shift
bin="${SPARGE_PIPE:-sparge-pipe}"
task="${SLURM_ARRAY_TASK_ID:?not an array task: submit with --array}"
# "$@": the submission's --sets, the same for every study command of it.
# shellcheck disable=SC2086 # SPARGE_STUDY_ARGS is a list of words
"$bin" --threads "${SLURM_CPUS_PER_TASK:-1}" study run "$study" --task "$task" "$@" ${SPARGE_STUDY_ARGS:-} &
pid=$!
trap 'kill -TERM "$pid" 2>/dev/null' TERM
wait "$pid"
status=$?
# A trapped signal ends the first wait early: wait for sparge-pipe's own exit.
while kill -0 "$pid" 2>/dev/null; do
    wait "$pid"
    status=$?
done
if [ "$status" -eq 75 ]; then
    # This task only: the array's last task has SLURM_JOB_ID = SLURM_ARRAY_JOB_ID,
    # which names the whole array.
    me="${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}"
    echo "task $task paused (status 75): requeueing $me"
    scontrol requeue "$me"
    exit 0
fi
exit "$status"
