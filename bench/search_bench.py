#!/usr/bin/env python3
"""The search task's speed beside the detection task's, in the same run.

  /usr/bin/python3 bench/search_bench.py [--build build] [--repeat R] [--threads 2]

Runs the default study (7000 images, ROI observers) and the default scene's search study
(examples/search.toml: 7000 test and training images, a 9 x 9 x 5 candidate grid, which renders
15750 images: each present training image at every candidate depth, and the absent training
images again for the normalization) in turn, R times each (default 3), and prints each run's
seconds (results.json's own clock), the medians and ranges, and the search's time over the
detection's. The target of docs/search.md: the search study under 60 s on 2 cores.
"""
import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def seconds(build, out, threads, extra):
    cmd = [str((Path(build) / "apps" / "stereobs").resolve()), "run", "--out", str(out), "--force",
           "--threads", str(threads)] + extra
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stderr[-3000:]}")
    r = json.loads((Path(out) / "results.json").read_text())
    return r["seconds"], r["images"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default="build")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    runs = {"detection": [], "search": []}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(a.repeat):
            for name, extra in (("detection", []),
                                ("search", ["--config", str(ROOT / "examples" / "search.toml")])):
                s, images = seconds(a.build, Path(tmp) / name, a.threads, extra)
                runs[name].append(s)
                print(f"run {k + 1} {name}: {s:.1f} s, {images} images, {images / s:.0f} images/s",
                      flush=True)
    for name, v in runs.items():
        print(f"{name}: median {statistics.median(v):.1f} s (range {min(v):.1f} - {max(v):.1f})")
    ratio = [s / d for s, d in zip(runs["search"], runs["detection"])]
    print(f"search / detection: median {statistics.median(ratio):.2f} "
          f"(range {min(ratio):.2f} - {max(ratio):.2f})")


main()
