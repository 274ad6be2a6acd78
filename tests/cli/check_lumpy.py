#!/usr/bin/env python3
"""examples/lumpy.toml as a study is neither chance nor certainty, and stereo beats one eye.

usage: check_lumpy.py STEREOBS EXAMPLE WORKDIR
"""
import json
import os
import subprocess
import sys

stereobs, example, work = sys.argv[1:4]
out = os.path.join(work, "lumpy_study")
done = subprocess.run([stereobs, "run", "--no-report", "--config", example,
                       "--set", "study.images_per_class=1100",
                       "--set", "compare.resamples=200", "--out", out, "--force"],
                      capture_output=True, text=True, check=False)
if done.returncode != 0:
    sys.exit(f"the lumpy study failed ({done.returncode}): {done.stderr}")
with open(os.path.join(out, "results.json"), encoding="utf-8") as f:
    results = json.load(f)
auc = {o["name"]: o["auc"]["value"] for o in results["points"][0]["observers"]}
problems = []
if not 0.75 <= auc["hotelling:stereo"] <= 0.97:
    problems.append(f"hotelling:stereo AUC {auc['hotelling:stereo']:.3f} is outside [0.75, 0.97]")
if not 0.6 <= auc["hotelling:left"] < auc["hotelling:stereo"]:
    problems.append(f"hotelling:left AUC {auc['hotelling:left']:.3f} is not in [0.6, stereo)")
# Training error is expected to be warned of (512 dimensions on 550 training images per class);
# nothing else is.
if [w for w in results["warnings"] if "training error" not in w]:
    problems.append(f"unexpected warnings: {results['warnings']}")
if not any("hotelling:stereo (512 dimensions" in w for w in results["warnings"]):
    problems.append(f"no training-error warning for hotelling:stereo: {results['warnings']}")
if results["points"][0]["diagnostics"]["clipped_fraction"] > 0.001:
    problems.append("more than 0.1 % of the voxels clip")
if problems:
    sys.exit("; ".join(problems))
print(f"lumpy study: AUC stereo {auc['hotelling:stereo']:.3f}, left {auc['hotelling:left']:.3f}")
