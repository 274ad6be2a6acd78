#!/usr/bin/python3
"""The default study from Python: its table of SNR and AUC per observer, then the stereo and
one-eye SNR against crosstalk (examples/crosstalk_sweep.toml's display) plotted with matplotlib.

    ./dev python examples/python/default_study.py            # out/python/: table + snr.png
    ./dev python examples/python/default_study.py --quick    # 64^3 volumes, fewer images

Each call below is one line of the API (docs/python.md): Config, run, and the results dict
that results.json holds.
"""

import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt  # noqa: E402

import stereobs  # noqa: E402

here = os.path.dirname(os.path.abspath(__file__))
parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="out/python", help="where the table and plot go")
parser.add_argument("--quick", action="store_true", help="a small study (tests, a first look)")
args = parser.parse_args()
os.makedirs(args.out, exist_ok=True)

quick = {"volume.size": 64, "observer.roi_size": 8, "observer.volume_roi_size": 4,
         "study.images_per_class": 400, "compare.resamples": 200} if args.quick else {}


def replace_atomically(path, write):
    """write(temporary name), then the rename: a reader never sees half a file."""
    temporary = os.path.join(os.path.dirname(path), "." + os.path.basename(path) + ".tmp")
    write(temporary)
    os.replace(temporary, path)


def write_text(text):
    def write(name):
        with open(name, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
    return write


def table(results):
    lines = [f"{'observer':18} {'SNR':>7} {'95% CI':>17} {'AUC':>7} {'95% CI':>17}"]
    for o in results["points"][0]["observers"]:
        s, a = o["snr"], o["auc"]
        lines.append(f"{o['name']:18} {s['corrected']:7.3f} [{s['ci'][0]:6.3f}, {s['ci'][1]:6.3f}]"
                     f" {a['value']:7.3f} [{a['ci'][0]:6.3f}, {a['ci'][1]:6.3f}]")
    return "\n".join(lines)


def progress(done, total):
    print(f"\r{done}/{total} images", end="", file=sys.stderr, flush=True)


# 1. The default study (the paper's): the same numbers as `stereobs run`.
default = stereobs.run(stereobs.Config(overrides=quick), progress=progress)
print(file=sys.stderr)
print(table(default))
replace_atomically(os.path.join(args.out, "default_table.txt"), write_text(table(default) + "\n"))

# 2. SNR against crosstalk: the example sweep's display, each point a whole study.
sweep = stereobs.Config(os.path.join(here, "..", "crosstalk_sweep.toml"), overrides=quick)
results = stereobs.run(sweep, progress=progress)
print(file=sys.stderr)
crosstalk = [p["parameters"]["display.crosstalk"] for p in results["points"]]
fig, ax = plt.subplots(figsize=(5, 3.5))
for name in ("hotelling:stereo", "hotelling:left", "cho:stereo"):
    snr = [next(o for o in p["observers"] if o["name"] == name)["snr"] for p in results["points"]]
    mid = [s["corrected"] for s in snr]
    err = [[m - s["ci"][0] for m, s in zip(mid, snr)], [s["ci"][1] - m for m, s in zip(mid, snr)]]
    ax.errorbar(crosstalk, mid, yerr=err, marker="o", capsize=3, label=name)
ax.set_xlabel("crosstalk beta")
ax.set_ylabel("SNR (bias-corrected, 95% CI)")
ax.legend()
fig.tight_layout()
plot = os.path.join(args.out, "snr_against_crosstalk.png")
replace_atomically(plot, lambda name: fig.savefig(name, dpi=120, format="png"))
print(f"wrote {plot} ({len(crosstalk)} crosstalk values)")
