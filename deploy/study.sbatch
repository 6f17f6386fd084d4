#!/usr/bin/env bash
# deploy/study.sbatch: one task of the study's Slurm array job
# (docs/experiments.md, "The study on many machines"):
#
#   sbatch --array=1-T deploy/study.sbatch JOBS.TXT [L]
#
# Array task i runs lines (i-1)*L+1 .. i*L of JOBS.TXT (L = 1 by default), one
# after the other, each a command of `iac-experiment study --jobs` that writes
# its result file; it stops at the first that fails, with its exit status.
# deploy/study-jobs slurm OUT submits it for OUT/jobs.txt and waits.
#SBATCH --job-name=iac-study
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
set -euo pipefail
jobs=${1:?usage: sbatch --array=1-T study.sbatch JOBS.TXT [L]}
per=${2:-1}
task=${SLURM_ARRAY_TASK_ID:?not a Slurm array task (no SLURM_ARRAY_TASK_ID)}
first=$(((task - 1) * per + 1))
last=$((task * per))
mapfile -t lines < <(sed -n "${first},${last}p" "$jobs")
for line in "${lines[@]}"; do
  echo "task $task: $line" >&2
  bash -c "$line" </dev/null
done
