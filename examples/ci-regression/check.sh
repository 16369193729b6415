#!/usr/bin/env bash
# A CI regression check: explain the seed list with the current policy and
# compare with the golden explanations. Exit 0 when every explanation is the
# same, 1 when one changed (the differences are printed), 2 on an error.
#
#   examples/ci-regression/check.sh                         # the shipped policy
#   POLICY=path/to/retrained.onnx examples/ci-regression/check.sh
#   UPDATE=1 examples/ci-regression/check.sh                # accept the new explanations
set -euo pipefail
cd "$(dirname "$0")/../.."
RRCF=${RRCF:-build/rrcf}
POLICY=${POLICY:-policies/taxi-v3/mlp-100.onnx}
here=examples/ci-regression
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# Exit 3 (some seeds failed) still leaves explanations to compare; any other
# failure of rrcf (2: a missing policy or binary, bad input) is passed on as is,
# never read as a regression.
"$RRCF" batch --quiet --spec configs/taxi-v3.yaml --policy "$POLICY" --seeds "$here/seeds.csv" --out "$out/batch" ||
  { status=$?; [ $status -eq 3 ] || exit $status; }
[ "${UPDATE:-}" = 1 ] || exec "$RRCF" diff "$here/golden" "$out/batch"

# UPDATE=1 rewrites a golden file only when its explanation changed (rrcf diff
# sees a difference) or the tool now writes other keys, so that timings never
# make a change to commit.
shopt -s nullglob
golden=$here/golden new=$out/batch updated=0
keys() { grep -o '"[^"]*":' "$1" | sort -u; }  # every key name in a JSON file
same_keys() { [ -f "$1" ] && [ "$(keys "$1")" = "$(keys "$2")" ]; }
take() { cp "$1" "$2" && echo "updated $2" && updated=$((updated + 1)); }
mkdir -p "$golden/reports"
for report in "$new"/reports/*.json; do
  old=$golden/reports/${report##*/}
  if ! { same_keys "$old" "$report" && "$RRCF" diff "$old" "$report" >/dev/null 2>&1; }; then take "$report" "$old"; fi
done
for old in "$golden"/reports/*.json; do
  [ -e "$new/reports/${old##*/}" ] || { rm "$old" && echo "removed $old" && updated=$((updated + 1)); }
done
# The manifest and the summaries hold timings too: they follow the explanations,
# and are rewritten when a report was, when the batches differ or on new keys.
if [ $updated -gt 0 ] || ! "$RRCF" diff "$golden" "$new" >/dev/null 2>&1 ||
   ! same_keys "$golden/batch.json" "$new/batch.json" || ! same_keys "$golden/summary.jsonl" "$new/summary.jsonl" ||
   [ "$(head -n 1 "$golden/summary.csv" 2>/dev/null)" != "$(head -n 1 "$new/summary.csv")" ]; then
  for file in batch.json summary.csv summary.jsonl; do take "$new/$file" "$golden/$file"; done
fi
echo "golden explanations: $updated files updated"
