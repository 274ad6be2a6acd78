#!/usr/bin/env bash
# The full default study (7000 images) timed end to end: prints images per second and the total.
#   bash bench/study_bench.sh [build dir] [extra stereobs run arguments...]
set -euo pipefail
build=${1:-build}
shift || true
out=$(mktemp -d)
start=$(date +%s.%N)
"$build/apps/stereobs" run --out "$out" --force "$@" | tail -n 12
end=$(date +%s.%N)
/usr/bin/env python3 - "$out/results.json" "$start" "$end" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
total = float(sys.argv[3]) - float(sys.argv[2])
print(f"study: {r['images']} images, pipeline {r['seconds']:.1f} s "
      f"({r['images'] / r['seconds']:.1f} images/s), {total:.1f} s including start-up, "
      f"{r['threads']} threads")
PY
rm -rf "$out"
