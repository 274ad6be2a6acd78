#!/usr/bin/env python3
"""The study-level benchmark: whole studies through `stereobs run`, figures side by side.

  python3 bench/study_bench.py [--build build] [--full-frames] [--scaling-images N]
                               [--repeat R] [--backgrounds]

1. The full default study (7000 images, 256^3, ROI observers) on all cores: seconds, images per
   second, peak memory.
2. Scaling: the default study with N images per class (default 1500) on 1 thread and on 2,
   R times each in turn (default 3, since a shared machine's slow moments fall on one run or
   another); prints the median speedup and checks that all give the same results.
3. With --full-frames, the full default study again with study.full_frames=true: every image's
   whole volume generated and both whole frames rendered.

4. With --backgrounds instead: the default study with background.type = white, lumpy and
   clustered_lumpy (N images per class each), R times in turn on all cores; prints each one's
   images per second and the median ratios lumpy / white and clustered / white against their
   targets (1/3 and 1/5).

Each run's seconds and peak memory come from its results.json (the pipeline's own clock and
getrusage), so start-up and the report are not counted.
"""
import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path


def run(build, out, threads=None, sets=()):
    cmd = [str(Path(build) / "apps" / "stereobs"), "run", "--out", str(out), "--force"]
    if threads:
        cmd += ["--threads", str(threads)]
    for s in sets:
        cmd += ["--set", s]
    # Progress goes to stderr as plain lines when it is not a terminal: kept out of the table.
    p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stderr}")
    r = json.loads((Path(out) / "results.json").read_text())
    images = sum(p["images"] for p in r["points"])
    return r, images


def observers(r):
    """Every observer's figures, without the timing fields."""
    return [[(o["name"], o["snr"], o["auc"]) for o in p["observers"]] for p in r["points"]]


def row(label, r, images):
    s = r["seconds"]
    mib = r["peak_memory_bytes"] / 2**20
    print(f"{label:<44} {images:>6} {s:>9.1f} {images / s:>10.1f} {mib:>9.0f} {r['threads']:>7}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default="build")
    ap.add_argument("--full-frames", action="store_true")
    ap.add_argument("--scaling-images", type=int, default=1500)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--backgrounds", action="store_true")
    a = ap.parse_args()
    if a.backgrounds:
        return backgrounds(a)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        print(f"{'study':<44} {'images':>6} {'seconds':>9} {'images/s':>10} {'peak MiB':>9} "
              f"{'threads':>7}")
        r, n = run(a.build, tmp / "default")
        row("default (ROI pixels, region volumes)", r, n)
        scaling = [f"study.images_per_class={a.scaling_images}"]
        speedups, same_threads = [], True
        for k in range(a.repeat):
            r1, n1 = run(a.build, tmp / "t1", 1, scaling)
            row(f"scaling {k + 1}: 1 thread", r1, n1)
            r2, n2 = run(a.build, tmp / "t2", 2, scaling)
            row(f"scaling {k + 1}: 2 threads", r2, n2)
            speedups.append(r1["seconds"] / r2["seconds"])
            same_threads = same_threads and observers(r1) == observers(r2)
        if a.full_frames:
            rf, nf = run(a.build, tmp / "full", None, ["study.full_frames=true"])
            row("full frames (whole volumes, whole frames)", rf, nf)
            same = observers(rf) == observers(r)
            print(f"full frames give the default study's results: {'yes' if same else 'NO'}")
        speedups.sort()
        print(f"speedup 1 -> 2 threads: median {speedups[len(speedups) // 2]:.2f}x "
              f"(runs: {', '.join(f'{x:.2f}' for x in speedups)}); "
              f"identical results: {'yes' if same_threads else 'NO'}")
        if not same_threads or (a.full_frames and not same):
            sys.exit(1)


def backgrounds(a):
    """White, lumpy and clustered lumpy studies side by side, in turn, R times."""
    kinds = ["white", "lumpy", "clustered_lumpy"]
    rates = {k: [] for k in kinds}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        print(f"{'study':<44} {'images':>6} {'seconds':>9} {'images/s':>10} {'peak MiB':>9} "
              f"{'threads':>7}")
        for k in range(a.repeat):
            for kind in kinds:
                r, n = run(a.build, tmp / kind, None, [f"background.type={kind}",
                                                       f"study.images_per_class={a.scaling_images}"])
                row(f"{kind} {k + 1}", r, n)
                rates[kind].append(n / r["seconds"])
    ok = True
    for kind, target in (("lumpy", 1 / 3), ("clustered_lumpy", 1 / 5)):
        ratios = sorted(x / w for x, w in zip(rates[kind], rates["white"]))
        median = ratios[len(ratios) // 2]
        ok = ok and median >= target
        print(f"{kind} / white images per second: median {median:.2f} (runs: "
              f"{', '.join(f'{x:.2f}' for x in ratios)}); target at least {target:.2f}: "
              f"{'met' if median >= target else 'NOT MET'}")
    if not ok:
        sys.exit(1)


if __name__ == "__main__":
    main()
