#!/bin/bash
# Collects a study after its job array (submitted by scripts/slurm/submit with
# --dependency=afterany on the array, so it also runs when a task failed: a
# dependency on a failed job would stay pending for ever). Prints the state of
# every case, writes OUTPUT_DIR/collect/study.csv and the figures, and exits 1
# when some case is not done.
#SBATCH --job-name=sparge-collect
#SBATCH --output=slurm-%j-collect.out
#SBATCH --cpus-per-task=1
set -u
study="${1:?usage: sbatch collect.sbatch STUDY.yaml [--set KEY=VALUE ...]}"
shift
bin="${SPARGE_PIPE:-sparge-pipe}"
# "$@": the submission's --sets, as its tasks ran them.
"$bin" study collect "$study" "$@" || exit $?
status_line=$("$bin" study status "$study" "$@") || exit $?
echo "$status_line"
case "$(echo "$status_line" | head -1)" in
*" 0 paused, 0 running, 0 failed, 0 changed, 0 missing"*) exit 0 ;;
*) exit 1 ;;
esac
