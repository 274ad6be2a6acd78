"""search.py STEREOBS TMP: the search task on the default scene (fewer images), end to end.

Every figure results.json reports is recomputed here from the files the point wrote: the LROC
area as the Mann-Whitney statistic of localized ratings against absent ones, localization
from the marks' candidate coordinates and the lesion centres, and the RJafroc workbook's three
sheets (read with openpyxl) against the ratings CSV.
"""
import csv
import json
import os
import shutil
import subprocess
import sys

import numpy as np

STEREOBS, TMP = os.path.abspath(sys.argv[1]), sys.argv[2]
OUT = os.path.join(TMP, "search-default")


def mann_whitney(present, absent):
    p, a = np.asarray(present)[:, None], np.asarray(absent)[None, :]
    return float(((p > a) + 0.5 * (p == a)).mean())


def main():
    shutil.rmtree(OUT, ignore_errors=True)
    p = subprocess.run([STEREOBS, "run", "--out", OUT, "--threads", "2", "--set", "study.task=search",
                        "--set", "study.images_per_class=1300"],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, (p.stdout[-3000:], p.stderr[-3000:])
    assert "LROC area" in p.stdout and "lateral LROC area" in p.stdout, p.stdout[-3000:]
    r = json.load(open(os.path.join(OUT, "results.json")))
    assert r["task"] == "search" and r["complete"], r.keys()
    point = r["points"][0]
    s = point["search"]
    assert s["candidates"] == 405 and s["candidate_depths"] == 5, s
    assert s["lateral_tolerance"] == 2.0 and s["depth_tolerance"] == 2.0, s
    n = s["test_images_per_class"]
    assert n == 650, n
    pdir = os.path.join(OUT, point["directory"])
    cands = list(csv.DictReader(open(os.path.join(pdir, "candidates.csv"))))
    assert len(cands) == 405
    xyz = np.array([[float(c[k]) for k in "xyz"] for c in cands])
    rows = list(csv.DictReader(open(os.path.join(pdir, "search_ratings.csv"))))
    assert len(rows) == 2 * n
    absent = [x for x in rows if x["truth"] == "0"]
    present = [x for x in rows if x["truth"] == "1"]
    lesion = np.array([[float(x["lesion_" + k]) for k in "xyz"] for x in present])
    # Lesions uniform in the region: within 4 voxels laterally and 6 in depth of the nominal.
    centre = xyz[len(xyz) // 2]
    assert np.all(np.abs(lesion[:, :2] - centre[:2]) <= 4 + 1e-9)
    assert np.all(np.abs(lesion[:, 2] - centre[2]) <= 6 + 1e-9)
    for o in point["observers"]:
        name = o["name"]
        ra = np.array([float(x[name + "_rating"]) for x in absent])
        rp = np.array([float(x[name + "_rating"]) for x in present])
        marks = np.array([int(x[name + "_mark"]) for x in present])
        m = xyz[marks]
        lateral = np.hypot(m[:, 0] - lesion[:, 0], m[:, 1] - lesion[:, 1]) <= 2.0
        depth = np.abs(m[:, 2] - lesion[:, 2]) <= 2.0
        sees_depth = o["input"] in ("stereo", "volume")
        assert o["localized_in_depth"] == sees_depth
        localized = lateral & depth if sees_depth else lateral
        assert [int(x[name + "_localized"]) for x in present] == list(localized.astype(int)), name
        lroc = mann_whitney(np.where(localized, rp, -np.inf), ra)
        assert abs(lroc - o["lroc"]["area"]) < 1e-12, (name, lroc, o["lroc"])
        lroc_lat = mann_whitney(np.where(lateral, rp, -np.inf), ra)
        assert abs(lroc_lat - o["lroc_lateral"]["area"]) < 1e-12, (name, lroc_lat)
        assert abs(mann_whitney(rp, ra) - o["roc"]["area"]) < 1e-12, name
        assert abs(localized.mean() - o["pcl_all"]) < 1e-12, name
        assert abs(lateral.mean() - o["lateral_correct"]) < 1e-12, name
        assert abs(depth.mean() - o["depth_correct"]) < 1e-12, name
        lo, hi = o["lroc"]["ci"]
        assert lo <= o["lroc"]["area"] <= hi and o["lroc"]["area"] <= o["roc"]["area"] + 1e-12
    obs = {o["name"]: o for o in point["observers"]}
    # The default scene's disparity moves 0.34 pixels per candidate depth: stereo tells depth
    # a little, one eye hardly; the volume sees it.
    assert obs["hotelling:stereo"]["depth_correct"] > obs["hotelling:left"]["depth_correct"]
    assert obs["hotelling:volume"]["depth_correct"] > 0.6
    within = r["comparisons"]["within_points"]
    pairs = sorted((c["a"], c["b"]) for c in within)
    assert pairs == [("cho:stereo", "cho:left"), ("hotelling:stereo", "hotelling:left"),
                     ("hotelling:stereo", "hotelling:right")], pairs
    assert all(c["localization_scored"] == "lateral" for c in within)
    # The RJafroc workbook: readers hotelling and cho read stereo, left and right? cho has no
    # right eye here, so only hotelling is a reader of the crossed design.
    rj = point["files"]["rjafroc"]
    assert rj["readers"] == ["hotelling"] and rj["modalities"] == ["stereo", "left", "right"], rj
    try:
        import openpyxl
    except ImportError:
        print("openpyxl missing: the workbook's sheets not read")
    else:
        wb = openpyxl.load_workbook(os.path.join(OUT, rj["file"]), read_only=True)
        assert sorted(wb.sheetnames) == ["FP", "TP", "Truth"], wb.sheetnames
        truth = list(wb["Truth"].iter_rows(values_only=True))
        assert truth[0] == ("CaseID", "LesionID", "Weight", "ReaderID", "ModalityID", "Paradigm")
        assert truth[1][5] == "LROC" and truth[2][5] == "crossed"
        assert len(truth) == 1 + 2 * n and [t[1] for t in truth[1:]] == [0] * n + [1] * n
        fp = list(wb["FP"].iter_rows(values_only=True))[1:]
        tp = list(wb["TP"].iter_rows(values_only=True))[1:]
        assert len(fp) + len(tp) == 3 * 2 * n, (len(fp), len(tp))
        for i, view in enumerate(rj["modalities"]):
            name = "hotelling:" + view
            loc = {n + 1 + k for k, x in enumerate(present) if x[name + "_localized"] == "1"}
            got = {int(t[2]): t[4] for t in tp if t[1] == str(i)}
            assert set(got) == loc, name
            for k, x in enumerate(present):
                if n + 1 + k in got:
                    assert got[n + 1 + k] == float(x[name + "_rating"])
    imrmc = open(os.path.join(pdir, "search_ratings.imrmc")).read()
    assert "N0=%d\nN1=%d\nNR=2\nNM=4" % (n, n) in imrmc, imrmc[:400]
    for f in ("lroc", "mark_errors", "candidates"):
        assert os.path.getsize(os.path.join(OUT, "figures", "%s_points_000.png" % f)) > 0, f
    page = open(os.path.join(OUT, "report.html")).read()
    assert "LROC curves" in page and "Stereo against one eye" in page
    table = list(csv.DictReader(open(os.path.join(OUT, "search.csv"))))
    assert len(table) == len(point["observers"]) and "pcl_at_0.1" in table[0], table[0].keys()
    print("ok: search on the default scene; stereo depth correct %.3f, left %.3f, volume %.3f" % (
        obs["hotelling:stereo"]["depth_correct"], obs["hotelling:left"]["depth_correct"],
        obs["hotelling:volume"]["depth_correct"]))


main()
