#!/usr/bin/env python3
"""The MPI benchmark: the default study through `mpirun -np N stereobs run`, 1 thread a rank.

  python3 bench/cluster_bench.py [--build build] [--images N] [--repeat R] [--ranks 1 2]

Runs the default study with N images per class (default 1500) on 1 rank and on 2 ranks (or the
--ranks given), 1 thread each, R times each in turn (default 3: a shared machine's slow moments
fall on one run or another). Prints each run's images per second and the bytes each rank sent
per point, the median speedup of every rank count over 1 rank, and checks that every run gave
the same results. Seconds come from results.json (the run's own clock): start-up and the report
are not counted.
"""
import argparse
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

TIMINGS = ("seconds", "threads", "ranks", "peak_memory_bytes", "saved_at")


def run(build, out, ranks, images):
    cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "--bind-to", "none", "-np",
           str(ranks), str((Path(build) / "apps" / "stereobs").resolve()), "run", "--out", str(out),
           "--force", "--threads", "1", "--set", f"study.images_per_class={images}"]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stderr[-3000:]}")
    r = json.loads((Path(out) / "results.json").read_text())
    sent = [0] * ranks
    for line in p.stdout.splitlines():
        if line.startswith("bytes sent per rank:"):
            sent = [int(b) for b in line.split(":")[1].split("(")[0].split()]
    points = len(r["points"])
    for k in TIMINGS:
        r.pop(k, None)
    for pt in r["points"]:
        pt.pop("seconds", None)
    return r, json.loads((Path(out) / "results.json").read_text())["seconds"], \
        [s / points for s in sent]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--images", type=int, default=1500)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    a = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="stereobs-cluster-bench-"))
    rates = {n: [] for n in a.ranks}
    reference = None
    images = 2 * a.images  # both classes' images, training and test
    try:
        for rep in range(a.repeat):
            for n in a.ranks:
                r, seconds, sent = run(a.build, work / f"r{n}", n, a.images)
                if reference is None:
                    reference = r
                elif r != reference:
                    sys.exit(f"{n} ranks gave other results than {a.ranks[0]}")
                rates[n].append(images / seconds)
                per_rank = ", ".join(f"{s / 2**20:.1f}" for s in sent)
                print(f"round {rep + 1}: {n} rank(s) x 1 thread: {images / seconds:7.1f} images/s"
                      f" ({seconds:.2f} s); MiB sent per point by each rank: {per_rank}")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    base = statistics.median(rates[a.ranks[0]])
    for n in a.ranks[1:]:
        ratios = sorted(x / base for x in rates[n])
        print(f"{n} ranks / {a.ranks[0]}: median speedup {statistics.median(ratios):.2f} "
              f"(rounds: {', '.join(f'{x:.2f}' for x in ratios)}; target 1.8 for 2 ranks)")
    print("results identical on every rank count")


if __name__ == "__main__":
    main()
