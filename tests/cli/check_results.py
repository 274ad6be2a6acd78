#!/usr/bin/python3
"""check_results.py DIR: the properties every study's results.json must have.

Stereo Hotelling D^2 >= left-only D^2 on the same data; every interval contains its point
estimate; the AUC of the test statistics agrees with Phi(SNR_t / sqrt 2) within its interval
widened by 0.05 (the statistics are close to Gaussian); counts add up; the peak memory is
recorded.
"""
import json
import sys

r = json.load(open(sys.argv[1] + "/results.json"))
assert r["complete"], "study not complete"
# The peak resident set of the run: at least the program itself, and well under a terabyte.
assert 1 << 20 < r["peak_memory_bytes"] < 1 << 40, r["peak_memory_bytes"]
for p in r["points"]:
    obs = {o["name"]: o for o in p["observers"]}
    assert obs["hotelling:stereo"]["snr"]["d2"] >= obs["hotelling:left"]["snr"]["d2"]
    assert obs["hotelling:stereo"]["snr"]["d2"] >= obs["hotelling:right"]["snr"]["d2"]
    for name, o in obs.items():
        lo, hi = o["snr"]["ci"]
        assert lo <= o["snr"]["corrected"] <= hi, (name, o["snr"])
        lo, hi = o["auc"]["ci"]
        assert lo <= o["auc"]["value"] <= hi, (name, o["auc"])
        assert lo - 0.05 <= o["auc_from_snr"] <= hi + 0.05, (name, o["auc"], o["auc_from_snr"])
        assert o["train"]["absent"] + o["test"]["absent"] == p["images"] // 2, (name, p["images"])
    print(p["label"] or "study", {n: round(o["snr"]["corrected"], 3) for n, o in obs.items()})
