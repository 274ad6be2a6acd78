#!/usr/bin/python3
"""Where a study's time goes, by stage, from Linux perf's samples (docs/performance.md#profiles).

    bench/profile_study.py [--stereobs build/apps/stereobs] [--frequency 999] NAME [--set K=V ...]
                           [--config FILE]

Runs `stereobs run` under `perf record` (user and kernel samples of the process and the report
it starts), then sorts every sample's function into the stage it belongs to, and prints a
markdown row: the share of the samples in each stage, the study's own time and images per second
(as it prints them), and the wall time with the report.

Stages: generation (the random voxels: Philox, white noise, lumps, clusters, imaging noise and
blur), rays (padding, corner words, the ray caster), display (the display model), moments (the
training images' mean and scatter, Eigen's rank updates), testing (ROI and cube extraction,
features, templates' statistics), estimation (the estimation task's reference renders, Fisher
information, estimators), report (the Python report and the PNGs), and bookkeeping (threads,
memory, files, bootstrap, the rest).
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

STAGES = [
    ("report", [r"^Py", r"^_Py", r"Imaging", r"PyRenderer", r"agg", r"png_", r"deflate",
                r"^0x0000"]),
    ("estimation", [r"stereobs::study::Estimation", r"stereobs::stats::.*(Fisher|Estimat)",
                    r"EstimationPoint"]),
    ("generation", [r"Philox", r"GenerateWhite", r"RandomStream", r"Lump", r"Cluster",
                    r"ImagingSystem", r"Blur", r"object::.*Generate", r"Background",
                    r"CounterRng", r"NormalAt", r"Poisson", r"object::", r"NormalQuantile",
                    r"PortableLog", r"PortableExp", r"scalbn", r"AddScaledRow", r"AddNoise",
                    r"__expf", r"__frexp"]),
    ("rays", [r"render::", r"Composite", r"CornerWords", r"PadGrid", r"Ray"]),
    ("display", [r"display::"]),
    ("moments", [r"ClassMoments", r"TrainingMoments", r"outer_product", r"rankUpdate",
                 r"selfadjoint", r"gebp", r"gemm", r"general_matrix", r"triangular"]),
    ("testing", [r"ExtractRoi", r"ExtractCube", r"observer::", r"Score", r"Statistic",
                 r"dot_nocheck", r"redux"]),
]
ORDER = ["generation", "rays", "display", "moments", "testing", "estimation", "report",
         "bookkeeping"]


def stage_of(command, symbol):
    if command.startswith("python"):
        return "report"
    for stage, patterns in STAGES:
        if any(re.search(p, symbol) for p in patterns):
            return stage
    return "bookkeeping"


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("name")
    p.add_argument("--stereobs", default=os.path.join(os.path.dirname(__file__), "..", "build",
                                                      "apps", "stereobs"))
    p.add_argument("--frequency", type=int, default=999)
    p.add_argument("--config")
    p.add_argument("--set", action="append", default=[], dest="sets")
    a = p.parse_args()
    work = tempfile.mkdtemp(prefix="stereobs-profile-")
    try:
        data = os.path.join(work, "perf.data")
        run = [a.stereobs, "run", "--out", os.path.join(work, "study")]
        if a.config:
            run += ["--config", a.config]
        for kv in a.sets:
            run += ["--set", kv]
        start = time.monotonic()
        done = subprocess.run(["perf", "record", "-F", str(a.frequency), "-o", data, "--"] + run,
                              capture_output=True, text=True, check=False)
        wall = time.monotonic() - start
        if done.returncode != 0:
            sys.exit(done.stderr[-2000:])
        # The study's own line: "7000 images in 9.8 s (714 images/s, ...)".
        images, seconds = 0, 0.0
        for line in done.stderr.splitlines() + done.stdout.splitlines():
            m = re.search(r"(\d+) images in ([0-9.]+) s", line)
            if m:
                images, seconds = int(m.group(1)), float(m.group(2))
        report = subprocess.run(["perf", "report", "-i", data, "--stdio", "--no-children",
                                 "--sort", "comm,symbol", "-F", "overhead,comm,sym"],
                                capture_output=True, text=True, check=True).stdout
        shares = dict.fromkeys(ORDER, 0.0)
        for line in report.splitlines():
            m = re.match(r"\s*([0-9.]+)%\s+(\S+)\s+\[[.k]\]\s+(.*)$", line)
            if m:
                shares[stage_of(m.group(2), m.group(3))] += float(m.group(1))
        total = sum(shares.values()) or 1.0
        cells = " | ".join(f"{100 * shares[s] / total:.0f} %" for s in ORDER)
        rate = f"{images / seconds:.0f}" if seconds else "-"
        print(f"| {a.name} | {cells} | {seconds:.1f} s | {rate} | {wall:.1f} s |")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
