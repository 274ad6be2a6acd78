"""A study's results as a table, and the SNR and AUC of your own ratings beside the observers'.

    ./dev python examples/python/own_ratings.py [--out DIR]

Runs a small study (64^3 volumes, a few seconds), prints its table (pandas), then scores a
simulated reader who rates each test image on a 5-point scale from the stereo Hotelling
observer's statistic plus internal noise, with stereobs.score(): the same SNR and AUC, with
intervals, that the study gives its observers.
"""
import argparse
import os

import numpy as np

import stereobs

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="out/python")
args = parser.parse_args()
os.makedirs(args.out, exist_ok=True)

results = stereobs.run({"volume.size": 64, "observer.roi_size": 8, "observer.volume_roi_size": 4,
                        "study.images_per_class": 600, "compare.resamples": 200})
table = results.table()
print(table[["observer", "dimension", "snr_ideal", "snr_held_out", "auc", "efficiency_ideal"]]
      .to_string(index=False))
table.to_csv(os.path.join(args.out, "own_ratings_table.csv"), index=False)

absent, present = results.statistics(0, "hotelling:stereo")
observer = stereobs.score(absent, present)
# A reader: the observer's statistic with internal noise, binned to ratings 1..5.
rng = np.random.default_rng(1)
both = np.concatenate([absent, present])
noisy = both + rng.normal(0, both.std(), both.size)
edges = np.quantile(noisy, [0.2, 0.4, 0.6, 0.8])
ratings = 1 + np.searchsorted(edges, noisy)
reader = stereobs.score(ratings[:absent.size], ratings[absent.size:])
for name, s in (("hotelling:stereo", observer), ("simulated reader", reader)):
    print(f"{name:17s} SNR {s['snr']['value']:.3f} [{s['snr']['ci'][0]:.3f}, {s['snr']['ci'][1]:.3f}]"
          f"  AUC {s['auc']['value']:.3f} [{s['auc']['ci'][0]:.3f}, {s['auc']['ci'][1]:.3f}]")
