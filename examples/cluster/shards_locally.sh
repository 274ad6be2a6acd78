#!/bin/bash
# The array-job workflow of docs/cluster.md on one machine, to try it (or to check a cluster's
# result): a study split into shards both ways, merged, and compared with one run.
#   bash examples/cluster/shards_locally.sh [OUT] [--set key=value ...]
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${1:-out/shards}
shift || true
STEREOBS=${STEREOBS:-build/apps/stereobs}
N=3
rm -rf "$OUT"
mkdir -p "$OUT"

# 1. By sweep points: shard K runs points K-1, K-1+N, ...
for K in $(seq 1 $N); do
  "$STEREOBS" run --config examples/crosstalk_sweep.toml "$@" --shard "$K/$N" \
    --out "$OUT/points-$K" > /dev/null
done
# (--no-report: the check below reads the results; stereobs report DIR draws a report.)
"$STEREOBS" merge --no-report "$OUT/merged-points" "$OUT"/points-* > /dev/null

# 2. By images, in two passes (for a study with fewer points than shards).
for K in $(seq 1 $N); do
  "$STEREOBS" run --config examples/crosstalk_sweep.toml "$@" --shard "$K/$N" --pass train \
    --out "$OUT/train-$K" > /dev/null
done
for K in $(seq 1 $N); do
  "$STEREOBS" run --config examples/crosstalk_sweep.toml "$@" --shard "$K/$N" --pass test \
    --training "$OUT"/train-* --out "$OUT/test-$K" > /dev/null
done
"$STEREOBS" merge --no-report "$OUT/merged-images" "$OUT"/test-* > /dev/null

# 3. One run, and the check: the same results, timings aside.
"$STEREOBS" run --no-report --config examples/crosstalk_sweep.toml "$@" --out "$OUT/single" \
  > /dev/null
/usr/bin/python3 scripts/same_results.py "$OUT/single" "$OUT/merged-points" "$OUT/merged-images"
