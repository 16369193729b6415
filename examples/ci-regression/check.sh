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
"$RRCF" batch --quiet --spec configs/taxi-v3.yaml --policy "$POLICY" --seeds "$here/seeds.csv" --out "$out/batch" || [ $? -eq 3 ]
if [ "${UPDATE:-}" = 1 ]; then
  rm -rf "$here/golden" && cp -r "$out/batch" "$here/golden" && echo "golden explanations updated"
  exit 0
fi
exec "$RRCF" diff "$here/golden" "$out/batch"
