#!/usr/bin/env python3
"""Results stay the same bytes: small studies' statistics, covariances, templates and mean
signals against the SHA-256 recorded in pinned_results.json.

usage: pinned.py STEREOBS CASE WORKDIR
"""
import hashlib
import json
import os
import shutil
import subprocess
import sys

stereobs, case, work = sys.argv[1], sys.argv[2], sys.argv[3]
here = os.path.dirname(os.path.abspath(__file__))
with open(os.path.join(here, "pinned_results.json"), encoding="utf-8") as f:
    pinned = json.load(f)["cases"][case]
out = os.path.join(work, "pinned_" + case)
shutil.rmtree(out, ignore_errors=True)
args = [stereobs, "run", "--no-report", "--out", out, "--threads", "2"]
for s in pinned["set"]:
    args += ["--set", s]
done = subprocess.run(args, capture_output=True, text=True, check=False)
if done.returncode != 0:
    sys.exit(f"{case}: stereobs run failed ({done.returncode}): {done.stderr}")
point = os.path.join(out, "points", "000")
written = sorted(f for f in os.listdir(point) if f.endswith(".npy"))
if written != sorted(pinned["sha256"]):
    sys.exit(f"{case}: the files differ: wrote {written}, pinned {sorted(pinned['sha256'])}")
changed = []
for name, digest in pinned["sha256"].items():
    with open(os.path.join(point, name), "rb") as f:
        if hashlib.sha256(f.read()).hexdigest() != digest:
            changed.append(name)
if changed:
    sys.exit(f"{case}: these results changed: {', '.join(changed)}")
print(f"{case}: {len(written)} files identical to the pinned results")
