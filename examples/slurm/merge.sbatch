#!/bin/bash
# Joins the shard tables of a finished job array into OUT_DIR/results.csv, the table an unsharded
# `bearing sweep` writes, byte for byte (run by .ci/slurm-test). Submit it after the array:
#
#   jobid=$(sbatch --parsable examples/slurm/sweep.sbatch SWEEP.ron OUT_DIR)
#   sbatch --dependency=afterok:$jobid examples/slurm/merge.sbatch OUT_DIR
#
# afterok waits for every task of the array. If a task fails or is cancelled, this job can never
# start (squeue: "DependencyNeverSatisfied"): scancel it, rerun the shard (see sweep.sbatch) and
# submit the merge again with --dependency=afterok:<the rerun's job id>. The merge refuses to
# write anything while a case is missing. For a sweep with `records: true` it also writes
# OUT_DIR/records/manifest.ron (score it: cargo xtask diagnose-benchmark --dir OUT_DIR/records). BEARING names the binary (default: `bearing` on PATH).
#SBATCH --job-name=bearing-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
#SBATCH --output=bearing-merge-%j.out
set -euo pipefail
out=${1:?usage: sbatch merge.sbatch OUT_DIR}
exec "${BEARING:-bearing}" sweep merge "$out" -q
