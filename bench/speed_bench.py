#!/usr/bin/env python3
"""The speed targets: each study on a baseline build and on this one, in turn, in the same run.

  python3 bench/speed_bench.py --baseline OLD/stereobs [--build build] [--repeat R]
                               [--only NAME ...] [--images N]

OLD/stereobs is the previous commit's `stereobs` (build it from a clean checkout of that
commit). Each round runs every study once on each build, the two builds in alternating order, so
that the machine's slow moments fall on both alike; R rounds (default 3). For each study it
prints the median and range of each build's seconds (the pipeline's own clock, from
results.json: start-up and the report are not counted), the median speedup, and checks that
the two builds wrote the same results: results.json equal apart from its timings, every other
file byte for byte. The lumpy rows also print their images per second against white noise's of
the same build and round (the targets are ratios to white).

Studies (N images per class where it says N, default 1500; the others as their issue states):
  default          the default study (7000 images)
  white            the default study at N
  lumpy            background.type = lumpy, imaging.noise_stddev = 16, at N
  clustered        background.type = clustered_lumpy, imaging.noise_stddev = 16, at N
  estimation       examples/estimation.toml (28000 images)
  full_frames      the default study with study.full_frames = true (7000 images; long)

Exits 1 when any study's results differ between the builds.
"""
import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TIMING = {"seconds", "saved_at", "peak_memory_bytes"}


def studies(n):
    per_class = f"study.images_per_class={n}"
    return {
        "default": [],
        "white": ["--set", per_class],
        "lumpy": ["--set", "background.type=lumpy", "--set", "imaging.noise_stddev=16",
                  "--set", per_class],
        "clustered": ["--set", "background.type=clustered_lumpy",
                      "--set", "imaging.noise_stddev=16", "--set", per_class],
        "estimation": ["--config", str(ROOT / "examples" / "estimation.toml")],
        "full_frames": ["--set", "study.full_frames=true"],
    }


def run(binary, out, args):
    cmd = [str(binary), "run", "--out", str(out), "--force"] + args
    p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stderr[-4000:]}")
    r = json.loads((Path(out) / "results.json").read_text())
    return r["seconds"], sum(p["images"] for p in r["points"])


def strip(x):
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if k not in TIMING}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x


def differences(a, b):
    """The files of study directories a and b that differ (results.json apart from timings)."""
    skip = {"report.html", ".stereobs-lock"}
    fa = {p.relative_to(a): p for p in Path(a).rglob("*") if p.is_file()}
    fb = {p.relative_to(b): p for p in Path(b).rglob("*") if p.is_file()}
    bad = []
    for k in sorted(set(fa) | set(fb)):
        if k.name in skip:
            continue
        if k not in fa or k not in fb:
            bad.append(f"{k} (only in one)")
        elif k.name == "results.json":
            if strip(json.loads(fa[k].read_text())) != strip(json.loads(fb[k].read_text())):
                bad.append(str(k))
        elif fa[k].read_bytes() != fb[k].read_bytes():
            bad.append(str(k))
    return bad, len(fa)


def spread(xs):
    return f"{statistics.median(xs):7.2f} ({min(xs):.2f}-{max(xs):.2f})"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--baseline", required=True, help="the previous commit's stereobs")
    ap.add_argument("--build", default=str(ROOT / "build"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--images", type=int, default=1500)
    ap.add_argument("--only", nargs="*", default=["default", "white", "lumpy", "clustered",
                                                  "estimation"])
    a = ap.parse_args()
    binaries = {"baseline": Path(a.baseline).resolve(), "new": Path(a.build) / "apps" / "stereobs"}
    chosen = {k: v for k, v in studies(a.images).items() if k in a.only}
    seconds = {(s, b): [] for s in chosen for b in binaries}
    rates = {(s, b): [] for s in chosen for b in binaries}
    differ = False
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for round_ in range(a.repeat):
            order = list(binaries) if round_ % 2 == 0 else list(reversed(binaries))
            for s, args in chosen.items():
                for b in order:
                    t, images = run(binaries[b], tmp / f"{s}-{b}", args)
                    seconds[(s, b)].append(t)
                    rates[(s, b)].append(images / t)
                    print(f"round {round_ + 1} {s:<12} {b:<9} {images:>6} images {t:8.2f} s",
                          flush=True)
                bad, count = differences(tmp / f"{s}-baseline", tmp / f"{s}-new")
                if bad:
                    differ = True
                    print(f"  {s}: the builds' results DIFFER: {', '.join(bad[:10])}")
                else:
                    print(f"  {s}: identical results ({count} files)")
    print(f"\n{'study':<12} {'baseline s, median (range)':>28} {'new s, median (range)':>28} "
          f"{'speedup':>8}")
    for s in chosen:
        old, new = seconds[(s, "baseline")], seconds[(s, "new")]
        speedups = [o / n for o, n in zip(old, new)]
        print(f"{s:<12} {spread(old):>28} {spread(new):>28} {statistics.median(speedups):7.2f}x")
    for s, target in (("lumpy", 1 / 3), ("clustered", 1 / 5)):
        if s not in chosen or "white" not in chosen:
            continue
        for b in binaries:
            ratios = [x / w for x, w in zip(rates[(s, b)], rates[("white", b)])]
            print(f"{s} / white images per second, {b}: median {statistics.median(ratios):.3f} "
                  f"(runs {', '.join(f'{x:.3f}' for x in ratios)}; target {target:.3f})")
    if differ:
        sys.exit(1)


if __name__ == "__main__":
    main()
