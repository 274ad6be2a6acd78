#!/usr/bin/python3
"""check_sweep.py DIR same|different: compares the stereo Hotelling D^2 across a study's points.

same: every point within 1e-6 relative of the first (crosstalk as an invertible map).
different: some point differs from the first by more than 1e-3 relative.
"""
import json
import sys

results = json.load(open(sys.argv[1] + "/results.json"))
want = sys.argv[2]
values = []
for p in results["points"]:
    (o,) = [o for o in p["observers"] if o["name"] == "hotelling:stereo"]
    values.append(o["snr"]["d2"])
print("stereo D^2 per point:", values)
assert results["complete"] and len(values) >= 2
spread = max(abs(v - values[0]) / values[0] for v in values)
if want == "same":
    assert spread < 1e-6, f"D^2 changed by {spread:.3g} relative"
else:
    assert spread > 1e-3, f"D^2 changed by only {spread:.3g} relative"
