#!/usr/bin/python3
"""check_results.py DIR: the properties every study's results.json must have.

Stereo Hotelling D^2 >= left-only D^2 on the same data; every interval contains its point
estimate; the AUC of the test statistics agrees with Phi(SNR_t / sqrt 2) within its interval
widened by 0.05 (the statistics are close to Gaussian); counts add up; the peak memory is
recorded; every comparison's interval holds its estimate and its Holm-adjusted p-value is at
least its own.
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
        lo, hi = o["snr_held_out"]["ci"]
        assert lo <= o["snr_held_out"]["value"] <= hi, (name, o["snr_held_out"])
    print(p["label"] or "study", {n: round(o["snr"]["corrected"], 3) for n, o in obs.items()})
# Every comparison's interval holds its estimate; Holm never lowers a p-value.
comp = r["comparisons"]
for c in comp["between_points"] + comp["between_observers"]:
    for m in ("auc_difference", "snr_difference", "snr_ratio", "held_out_efficiency_vs_volume"):
        if m in c:
            lo, hi = c[m]["ci"]
            assert lo <= c[m]["estimate"] <= hi, (c, m)
            if "p_value" in c[m]:
                assert 0 <= c[m]["p_value"] <= c[m]["p_holm"] <= 1, (c, m)
assert len(comp["between_observers"]) > 0
