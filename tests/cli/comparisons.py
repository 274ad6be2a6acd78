#!/usr/bin/python3
"""comparisons.py STEREOBS TMP CASE: the paired comparisons a study reports (docs/observers.md).

null: two sweep points whose settings give identical images differ by exactly zero, with a
zero-width interval, for every observer and measure.
known_effect: the default scene, crosstalk 0 against 0.2: the paired interval of the left
eye's AUC difference excludes zero while the two points' own AUC intervals overlap.
unpaired_and_reference: a sweep over the signal is marked unpaired; compare.reference picks
the reference point; Holm-adjusted p-values are never below the raw ones and equal an
independent Holm adjustment over each hypothesis once (the AUC and SNR differences; the SNR
ratio shares its difference's; hotelling:volume between display settings, whose statistics are
the same on both sides, is no test and gets 1); the CSV files carry one column per swept key
and one row per comparison measure.
"""
import csv
import json
import os
import shutil
import subprocess
import sys

STEREOBS, TMP, CASE = sys.argv[1], sys.argv[2], sys.argv[3]
FAST = ["volume.size=32", "signal.depth=6", "signal.size=3", "camera.width=48",
        "camera.height=48", "camera.fov_y=30", "camera.focal_distance=96",
        "camera.eye_separation=12", "observer.roi_size=5", "observer.volume_roi_size=3",
        "study.images_per_class=150"]


def run(name, keys):
    out = os.path.join(TMP, name)
    shutil.rmtree(out, ignore_errors=True)
    args = [STEREOBS, "run", "--no-report", "--out", out]
    for kv in keys:
        args += ["--set", kv]
    p = subprocess.run(args, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    with open(os.path.join(out, "results.json")) as f:
        return out, json.load(f), p.stdout


def measures(c):
    return [c[m] for m in ("auc_difference", "snr_difference", "snr_ratio",
                           "held_out_efficiency_vs_volume") if m in c]


def case_null():
    _, r, _ = run("null", FAST + ["sweep.display.crosstalk=[0, 0]"])
    between = r["comparisons"]["between_points"]
    assert len(between) == 6, len(between)
    for c in between:
        assert c["paired"], c
        for m in (c["auc_difference"], c["snr_difference"]):
            assert m["estimate"] == 0 and m["ci"] == [0, 0] and m["p_value"] == 1, (c["observer"], m)


def case_known_effect():
    _, r, out = run("effect", ["study.images_per_class=1100", "sweep.display.crosstalk=[0, 0.2]"])
    zero, high = ({o["name"]: o for o in p["observers"]} for p in r["points"])
    left = [c for c in r["comparisons"]["between_points"] if c["observer"] == "hotelling:left"][0]
    assert left["paired"] and left["point"] == 1 and left["reference"] == 0
    lo, hi = left["auc_difference"]["ci"]
    assert hi < 0, left  # crosstalk 0.2 lowers the left eye's AUC
    a, b = zero["hotelling:left"]["auc"]["ci"], high["hotelling:left"]["auc"]["ci"]
    assert a[0] < b[1] and b[0] < a[1], (a, b)  # while the separate intervals overlap
    assert "vs display.crosstalk = 0.0, hotelling:left: AUC difference" in out
    print("left eye, crosstalk 0.2 - 0: dAUC %.4f [%.4f, %.4f]; AUC intervals %s and %s"
          % (left["auc_difference"]["estimate"], lo, hi, a, b))


def case_unpaired_and_reference():
    out, r, _ = run("unpaired", FAST + ["sweep.signal.amplitude=[8, 12]",
                                        "sweep.display.crosstalk=[0, 0.1]",
                                        "compare.reference=signal.amplitude = 8, display.crosstalk = 0.1"])
    comp = r["comparisons"]
    assert comp["reference"]["point"] == 1, comp["reference"]
    for c in comp["between_points"]:
        assert c["reference"] == 1
        changes_signal = r["points"][c["point"]]["parameters"]["signal.amplitude"] != 8
        assert c["paired"] == (not changes_signal), c
        if changes_signal:
            assert c["unpaired_because"] == "signal.amplitude changes the images"
    p_values = [m for c in comp["between_points"] + comp["between_observers"] for m in measures(c)
                if "p_value" in m]
    assert p_values and all(m["p_holm"] >= m["p_value"] for m in p_values)
    assert "Holm" in comp["multiple_testing"]
    # Holm's step-down, computed here from the raw p-values: one hypothesis per AUC difference
    # and per SNR difference, none for a comparison of identical statistics.
    family = []
    for c in comp["between_points"] + comp["between_observers"]:
        if "snr_ratio" in c:
            assert c["snr_ratio"]["p_value"] == c["snr_difference"]["p_value"], c
            assert c["snr_ratio"]["p_holm"] == c["snr_difference"]["p_holm"], c
        if c.get("identical_statistics"):
            assert c["auc_difference"]["p_holm"] == 1 and c["snr_difference"]["p_holm"] == 1, c
            continue
        family += [c[m] for m in ("auc_difference", "snr_difference") if m in c]
    order = sorted(range(len(family)), key=lambda k: family[k]["p_value"])
    running = 0.0
    for rank, k in enumerate(order):
        running = max(running, min(1.0, (len(family) - rank) * family[k]["p_value"]))
        assert abs(family[k]["p_holm"] - running) <= 1e-12 * max(1.0, running), (k, running)
    assert comp["hypotheses"] == len(family), (comp["hypotheses"], len(family))
    # hotelling:volume does not see the display: across crosstalk alone it is no test.
    volume = [c for c in comp["between_points"] if c["observer"] == "hotelling:volume"]
    same_signal = [c for c in volume if r["points"][c["point"]]["parameters"]["signal.amplitude"] == 8]
    assert same_signal and all(c.get("identical_statistics") for c in same_signal), volume
    assert not any(c.get("identical_statistics") for c in volume if c not in same_signal), volume
    assert not any(c.get("identical_statistics") for c in comp["between_points"]
                   if c["observer"] != "hotelling:volume"), comp["between_points"]
    with open(os.path.join(out, "summary.csv")) as f:
        rows = list(csv.DictReader(f))
    assert rows[0]["signal.amplitude"] == "8" and "display.crosstalk" in rows[0], rows[0]
    assert "snr_held_out" in rows[0] and "snr_ideal_corrected" in rows[0]
    with open(os.path.join(out, "comparisons.csv")) as f:
        comparisons = list(csv.DictReader(f))
    n_json = sum(len(measures(c)) for c in comp["between_points"] + comp["between_observers"])
    assert len(comparisons) == n_json, (len(comparisons), n_json)


globals()["case_" + CASE]()
print("ok:", CASE)
