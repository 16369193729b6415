#!/bin/bash
# One shard of an rrcf batch per array task. Submitted by submit.sh, which sets
# the array (--array=0-(N-1)) and exports what the task needs:
#   RRCF_SPEC, RRCF_POLICY, RRCF_SEEDS, RRCF_OUT, RRCF_TASKS, RRCF_FLAGS (extra batch flags)
# Rerun one shard: sbatch --array=K --export=ALL,... rrcf.sbatch (it keeps shard K of N,
# since --shard-count N makes the task ID the shard), or by hand:
#   rrcf batch ... --out "$RRCF_OUT/shard-K" --shard K/N --resume
#SBATCH --job-name=rrcf
#SBATCH --requeue                 # preempted or failed nodes: the task starts again and resumes
#SBATCH --open-mode=append        # a requeued task appends to its log instead of truncating it
#SBATCH --output=%x-%A_%a.log
set -euo pipefail
: "${RRCF_SPEC:?} ${RRCF_POLICY:?} ${RRCF_SEEDS:?} ${RRCF_OUT:?} ${RRCF_TASKS:?}"
RRCF=${RRCF:-rrcf}                # rrcf on PATH, or the path of the binary
out="$RRCF_OUT/shard-${SLURM_ARRAY_TASK_ID}"
# shellcheck disable=SC2086 # RRCF_FLAGS holds several flags
"$RRCF" batch --spec "$RRCF_SPEC" --policy "$RRCF_POLICY" --seeds "$RRCF_SEEDS" --out "$out" \
  --shard auto --shard-count "$RRCF_TASKS" --jobs "${SLURM_CPUS_PER_TASK:-1}" --resume ${RRCF_FLAGS:-} ||
  { status=$?; [ $status -eq 3 ] || exit $status; }   # 3: some seeds failed; recorded, the shard is done
