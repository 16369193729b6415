#!/usr/bin/env bash
# Submits an rrcf batch to Slurm as an array of N shards, and its merge after
# them (afterany: it runs once every task ended, however; rrcf merge refuses
# unfinished or missing shards, so a cancelled task only delays the result).
#
#   examples/slurm/submit.sh --spec S --policy P --seeds F --out DIR --tasks N [batch flags...]
#
# Shards go to DIR/shard-K, the merged batch to DIR/merged. Prints the two job
# ids. Rerun a shard K with:   sbatch --array=K <the same --export> examples/slurm/rrcf.sbatch
# then the merge again:        rm -r DIR/merged; rrcf merge DIR/shard-* --out DIR/merged
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
usage() { echo "usage: $0 --spec S --policy P --seeds F --out DIR --tasks N [rrcf batch flags...]" >&2; exit 2; }
spec= policy= seeds= out= tasks= flags=()
while [ $# -gt 0 ]; do
  case $1 in
    --spec) spec=${2:?}; shift 2 ;;
    --policy) policy=${2:?}; shift 2 ;;
    --seeds) seeds=${2:?}; shift 2 ;;
    --out) out=${2:?}; shift 2 ;;
    --tasks) tasks=${2:?}; shift 2 ;;
    -h|--help) usage ;;
    *) flags+=("$1"); shift ;;
  esac
done
[ -n "$spec" ] && [ -n "$policy" ] && [ -n "$seeds" ] && [ -n "$out" ] && [ -n "$tasks" ] || usage
case $tasks in ''|*[!0-9]*|0) echo "$0: --tasks must be a positive number, not '$tasks'" >&2; exit 2 ;; esac
for file in "$spec" "$seeds"; do [ -r "$file" ] || { echo "$0: $file: no such file" >&2; exit 2; }; done
RRCF=${RRCF:-rrcf}
command -v "$RRCF" >/dev/null || { echo "$0: $RRCF is not on PATH (set RRCF=/path/to/rrcf)" >&2; exit 2; }
mkdir -p "$out"
abs() { case $1 in /*|exec:*) printf '%s' "$1" ;; *) printf '%s/%s' "$PWD" "$1" ;; esac; }
export RRCF RRCF_SPEC=$(abs "$spec") RRCF_POLICY=$(abs "$policy") RRCF_SEEDS=$(abs "$seeds") \
  RRCF_OUT=$(abs "$out") RRCF_TASKS=$tasks RRCF_FLAGS="${flags[*]:-}"
array=$(sbatch --parsable --array="0-$((tasks - 1))" --export=ALL "$here/rrcf.sbatch")
array=${array%%;*}
merge=$(sbatch --parsable --job-name=rrcf-merge --dependency="afterany:$array" --export=ALL \
  --output="$RRCF_OUT/merge-%j.log" \
  --wrap "\"$RRCF\" merge \"$RRCF_OUT\"/shard-* --out \"$RRCF_OUT/merged\"")
merge=${merge%%;*}
echo "array job $array ($tasks shards in $RRCF_OUT/shard-*), merge job $merge (into $RRCF_OUT/merged)"
