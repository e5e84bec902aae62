#!/bin/bash
# One shard of a `bearing sweep` per array task (run by .ci/slurm-test on a one-node cluster).
#
#   sbatch examples/slurm/sweep.sbatch SWEEP.ron OUT_DIR        # the array below: 16 shards
#   sbatch --array=0-3 examples/slurm/sweep.sbatch SWEEP.ron OUT_DIR   # or any other size
#
# Task K of an array of N tasks runs the cases i with i % N == K and writes
# OUT_DIR/results.shard-K-of-N.csv; K and N come from SLURM_ARRAY_TASK_ID/MIN/MAX/STEP/COUNT:
# K = (ID - MIN) / STEP and N = COUNT for any array A-B or A-B:S. A list that is not an arithmetic
# progression (--array=1,3,7) is refused. All tasks must write into the same OUT_DIR (a shared
# file system); a rerun skips the cases already in OUT_DIR/cases/. Arguments after OUT_DIR go to
# `bearing sweep`, e.g. to rerun only shard 2 of 4 after it failed or was cancelled:
#
#   sbatch --array=2 examples/slurm/sweep.sbatch SWEEP.ron OUT_DIR --shard 2/4
#
# (`--shard` is needed there: a one-task array alone says nothing about the other shards.)
# With `records: true` in SWEEP.ron every task also writes its cases' records to
# OUT_DIR/records/ and OUT_DIR/records/manifest.shard-K-of-N.ron; merge.sbatch joins the manifests.
# BEARING names the binary (default: `bearing` on PATH).
#SBATCH --job-name=bearing-sweep
#SBATCH --array=0-15
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=bearing-sweep-%A_%a.out
set -euo pipefail
sweep=${1:?usage: sbatch sweep.sbatch SWEEP.ron OUT_DIR [bearing sweep options]}
out=${2:?usage: sbatch sweep.sbatch SWEEP.ron OUT_DIR [bearing sweep options]}
shift 2
exec "${BEARING:-bearing}" sweep "$sweep" -o "$out" --jobs "${SLURM_CPUS_PER_TASK:-1}" -q "$@"
