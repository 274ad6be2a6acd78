#!/usr/bin/python3
"""mrmc.py STEREOBS TMP CASE: `stereobs mrmc` (docs/mrmc.md) on published data and on a study."""
import json
import os
import shutil
import subprocess
import sys

STEREOBS, TMP, CASE = os.path.abspath(sys.argv[1]), sys.argv[2], sys.argv[3]
DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data")
os.makedirs(TMP, exist_ok=True)


def run(args, status=0):
    p = subprocess.run([STEREOBS] + args, capture_output=True, text=True, timeout=300)
    assert p.returncode == status, (args, p.returncode, p.stdout[-2000:], p.stderr[-2000:])
    return p


def case_van_dyke_gives_the_published_analysis():
    # Hillis (2007), OR-DBM MRMC's example: F 4.46 on (1, 15.26), p 0.0517, interval
    # (-0.08796, 0.00036); readers fixed: chi-square 5.48, p 0.0193. The CSV and the iMRMC
    # layouts of the same readings give the same file.
    docs = []
    for name in ("VanDyke.csv", "VanDyke.imrmc"):
        out = os.path.join(TMP, "vd-" + name)
        p = run(["mrmc", os.path.join(DATA, name), "--out", out, "--force"])
        assert "F = 4.456 on (1, 15.26) df, p = 0.05167" in p.stdout, p.stdout
        with open(os.path.join(out, "mrmc.json")) as f:
            docs.append(json.load(f))
    a, b = docs
    a.pop("readings"), b.pop("readings")
    assert a == b
    r = a["random_readers_random_cases"]
    assert abs(r["value"] - 4.46) < 0.005 and abs(r["df"][1] - 15.26) < 0.005, r
    d = r["differences"][0]
    assert abs(d["ci"][0] + 0.08796) < 5e-6 and abs(d["ci"][1] - 0.00036) < 5e-6, d
    f = a["fixed_readers_random_cases"]
    assert abs(f["value"] - 5.48) < 0.005 and abs(f["p_value"] - 0.0193) < 5e-5, f
    # Exported in either layout, the readings give the same table again.
    csv, imrmc = os.path.join(TMP, "again.csv"), os.path.join(TMP, "again.imrmc")
    first = run(["mrmc", os.path.join(DATA, "VanDyke.csv"), "--csv", csv, "--imrmc", imrmc])
    for again in (csv, imrmc):
        assert run(["mrmc", again]).stdout == first.stdout, again


def case_model_observers_of_a_study_are_readers():
    # A study's test statistics as iMRMC input: readers are the observers' kinds, modalities
    # their inputs. Each reader's AUC is the study's own AUC of that observer.
    study = os.path.join(TMP, "study")
    shutil.rmtree(study, ignore_errors=True)
    keys = ["volume.size=32", "signal.depth=6", "signal.size=3", "camera.width=48",
            "camera.height=48", "camera.fov_y=30", "camera.focal_distance=96",
            "camera.eye_separation=12", "observer.roi_size=5", "study.images_per_class=300",
            'observer.list=["hotelling:stereo", "hotelling:left", "cho:stereo", "cho:left"]']
    run(["run", "--no-report", "--out", study] + [a for k in keys for a in ("--set", k)])
    out = os.path.join(TMP, "study-mrmc")
    run(["mrmc", os.path.join(study, "points", "000", "test_statistics.imrmc"), "--out", out,
         "--force"])
    with open(os.path.join(out, "mrmc.json")) as f:
        m = json.load(f)
    with open(os.path.join(study, "results.json")) as f:
        observers = {o["name"]: o for o in json.load(f)["points"][0]["observers"]}
    for modality in m["modalities"]:
        for reader, auc in modality["readers"].items():
            theirs = observers[reader + ":" + modality["modality"]]["auc"]["value"]
            assert abs(auc - theirs) < 1e-12, (reader, modality["modality"], auc, theirs)
    assert sorted(x["modality"] for x in m["modalities"]) == ["left", "stereo"]
    assert m["cases"] == {"absent": 150, "present": 150}


def case_incomplete_readings_are_refused_in_words():
    bad = os.path.join(TMP, "bad.csv")
    with open(bad, "w") as f:
        f.write("reader,modality,case,truth,rating\n0,0,1,0,1\n0,0,2,1,2\n1,0,1,0,1\n")
    p = run(["mrmc", bad], status=1)
    assert "reader '1' has no rating of case '2' in modality '0'" in p.stderr, p.stderr


globals()["case_" + CASE]()
print("ok:", CASE)
