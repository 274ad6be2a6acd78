#!/usr/bin/python3
"""first_day.py STEREOBS SOURCE_DIR WORKDIR CASE: what a new user meets first.

negative_luminance: a display profile whose negative crosstalk would make negative light is
clamped at 0 cd/m^2, the clamped pixels are counted and warned of (console, results.json); a
profile that never goes negative clamps nothing and warns of nothing.
estimation_counts_refused_first: an estimation study with too few images for its inputs is
refused before any work, naming the key, and leaves no output directory behind.
shard_with_no_work: a shard beyond the study's points says it had no work, and merge still
takes it.
dev_run_out: ./dev run --out DIR writes the study into DIR (not out/study).
readme_mpirun: the README's mpirun line runs as it is written (CI runs as root).
relative_paths: a configuration file's relative paths resolve against its directory, from any
working directory; a missing one is named by its resolved path.
unread_keys: a key of a table nothing reads is an error naming it and the key that decides.
anisotropic_file: a NIfTI file background with voxels that are not cubes is refused, or
resampled (trilinear) to cubes, checked against numpy's interpolation.
plan_predicts_the_study: stereobs plan's interval widths and held-out SNRs at a study's image
count are those the study then reports, and at the images it plans for an AUC of +- 0.03 the
study's AUC interval is that wide.
training_diagnostic: a study whose Hotelling observer has many dimensions for its training
images warns (console, results.json), and with the images the warning names it does not.
interchange: each point's test statistics as CSV and as an iMRMC input file, read back here:
the same statistics as the NPY files, and the AUC of each reader and modality computed here
from the .imrmc file is the study's; CSV numbers carry the shortest digits that read back.
channel_shapes: channels are written with their true shapes, also when a 4^3 voxel cube has as
many voxels as an 8 x 8 region.
"""
import json
import os
import shlex
import shutil
import subprocess
import sys

import numpy as np

STEREOBS, SOURCE, WORK, CASE = sys.argv[1:5]
FAST = ["volume.size=32", "signal.depth=6", "signal.size=3", "camera.width=48",
        "camera.height=48", "camera.fov_y=30", "camera.focal_distance=96",
        "camera.eye_separation=12", "observer.roi_size=5", "observer.volume_roi_size=3",
        "study.images_per_class=150", "compare.resamples=200"]


def fresh(name):
    d = os.path.join(WORK, "first_day_" + name)
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    return d


def stereobs(*args, status=0, cwd=None, env=None):
    # `run` and `merge` without the HTML report, which no case here reads and which costs more
    # than their small studies.
    if args[:1] in (("run",), ("merge",)):
        args = (args[0], "--no-report", *args[1:])
    done = subprocess.run([STEREOBS, *args], capture_output=True, text=True, check=False,
                          cwd=cwd, env=env)
    if done.returncode != status:
        sys.exit(f"stereobs {shlex.join(args)}: status {done.returncode}, expected {status}\n"
                 f"{done.stdout}\n{done.stderr}")
    return done


def sets(keys):
    return [a for kv in keys for a in ("--set", kv)]


def write(path, text):
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)
    return path


def profile(d, name, beta):
    return write(os.path.join(d, name + ".toml"),
                 f'name = "{name}"\nsource = "a test"\n[luminance]\nmodel = "gamma"\n'
                 f'gamma = 2.2\nl_min = 0.5\nl_max = 250.0\n[crosstalk]\n'
                 f'beta_left = {beta}\nbeta_right = {beta}\n')


def case_negative_luminance():
    d = fresh("negative_luminance")
    # The signal-absent images' ROIs are 128 +- 32 gray levels: with beta = -0.9 every dark
    # pixel beside a brighter one in the other eye would go below zero.
    negative = profile(d, "negative", -0.9)
    done = stereobs("run", "--out", os.path.join(d, "neg"),
                    *sets(FAST + [f"display.profile={negative}"]))
    r = json.load(open(os.path.join(d, "neg", "results.json")))
    diag = r["points"][0]["diagnostics"]
    clamped, shown = diag["clamped_pixels"], diag["shown_pixels"]
    assert 0 < clamped < shown, diag
    assert "clamped to 0 cd/m^2" in done.stderr, done.stderr
    assert any("clamped to 0 cd/m^2" in w and str(clamped) in w for w in r["warnings"]), r["warnings"]
    # The covariance of what the observers see is that of light: no pixel below zero, so the
    # mean of the left ROI is above zero too.
    assert diag["pixel_mean"] > 0, diag
    # The same images through a display that never goes negative: nothing clamped, no warning.
    positive = profile(d, "positive", 0.05)
    done = stereobs("run", "--out", os.path.join(d, "pos"),
                    *sets(FAST + [f"display.profile={positive}"]))
    r = json.load(open(os.path.join(d, "pos", "results.json")))
    diag = r["points"][0]["diagnostics"]
    assert diag["clamped_pixels"] == 0 and diag["shown_pixels"] == shown, diag
    assert "clamped" not in done.stderr, done.stderr
    assert not any("clamped" in w for w in r["warnings"]), r["warnings"]
    # stereobs render says how many of its pair's pixels were.
    done = stereobs("render", "--out", os.path.join(d, "render"),
                    *sets(FAST[:-2] + [f"display.profile={negative}"]))
    assert "were clamped to 0 cd/m^2" in done.stderr, done.stderr
    left = np.load(os.path.join(d, "render", "displayed_left.npy"))
    assert left.min() >= 0, left.min()
    print(f"beta -0.9: {clamped} of {shown} pixels clamped and warned of; beta 0.05: none")


def case_estimation_counts_refused_first():
    d = fresh("estimation")
    out = os.path.join(d, "est")
    config = os.path.join(SOURCE, "examples", "estimation.toml")
    done = stereobs("run", "--config", config, "--out", out,
                    "--set", "estimation.images_per_point=20", status=1)
    assert "estimation.images_per_point" in done.stderr, done.stderr
    assert "needs a covariance from more than" in done.stderr, done.stderr
    assert not os.path.exists(out), os.listdir(out)
    done = stereobs("run", "--config", config, "--out", out,
                    "--set", "estimation.train_images=30", status=1)
    assert "estimation.train_images" in done.stderr and "linear estimator" in done.stderr, \
        done.stderr
    assert not os.path.exists(out), os.listdir(out)
    print(done.stderr.strip())


def case_shard_with_no_work():
    d = fresh("shards")
    study = FAST + ["sweep.display.crosstalk=[0, 0.1]"]
    parts = []
    for k in (1, 2, 3):
        part = os.path.join(d, f"s{k}")
        done = stereobs("run", "--shard", f"{k}/3", "--out", part, *sets(study))
        parts.append(part)
        if k == 3:
            assert "had no work" in done.stdout and "2 sweep points" in done.stdout, done.stdout
            assert "finished" not in done.stdout, done.stdout
        else:
            assert "finished" in done.stdout, done.stdout
    stereobs("merge", os.path.join(d, "merged"), *parts)
    r = json.load(open(os.path.join(d, "merged", "results.json")))
    assert r["complete"] and len(r["points"]) == 2, r.keys()
    print("shard 3/3 of a 2-point study says it had no work; the merge has both points")


def case_dev_run_out():
    d = fresh("dev_run")
    # ./dev builds first; here the build is this one, so cmake is made a no-op on PATH and the
    # build directory is the one the tests run from.
    bin_dir = os.path.join(d, "bin")
    os.makedirs(bin_dir)
    stub = write(os.path.join(bin_dir, "cmake"), "#!/bin/sh\nexit 0\n")
    os.chmod(stub, 0o755)
    build = os.path.dirname(os.path.dirname(os.path.abspath(STEREOBS)))
    env = dict(os.environ, PATH=bin_dir + os.pathsep + os.environ["PATH"],
               STEREOBS_BUILD_DIR=build)
    out = os.path.join(d, "mine")
    done = subprocess.run([os.path.join(SOURCE, "dev"), "run", "--out", out, *sets(FAST)],
                          capture_output=True, text=True, env=env, check=False)
    assert done.returncode == 0, done.stderr
    assert os.path.isfile(os.path.join(out, "results.json")), os.listdir(d)
    assert out in done.stdout, done.stdout
    print(f"./dev run --out {out}: the study is there")


def case_readme_mpirun():
    d = fresh("readme_mpirun")
    with open(os.path.join(SOURCE, "README.md"), encoding="utf-8") as f:
        lines = [line.strip() for line in f if line.strip().startswith("mpirun ")]
    assert lines, "the README has no mpirun line"
    words = shlex.split(lines[0].split("#")[0])
    words = [STEREOBS if w == "build/apps/stereobs" else w for w in words]
    out = words.index("--out")
    words[out + 1] = os.path.join(d, "mpi")
    done = subprocess.run(words + sets(FAST), capture_output=True, text=True, check=False,
                          cwd=d)
    assert done.returncode == 0, (words, done.stdout, done.stderr)
    r = json.load(open(os.path.join(d, "mpi", "results.json")))
    assert r["complete"] and r.get("ranks") == 2, {k: r[k] for k in r if k != "config_toml"}
    print(f"the README's line ran: {lines[0]}")


def case_relative_paths():
    d = fresh("relative")
    study = os.path.join(d, "studies", "one")
    os.makedirs(study)
    data = os.path.join(d, "data")
    os.makedirs(data)
    voxels = (np.arange(24 ** 3, dtype=np.float32).reshape(24, 24, 24) % 200)
    np.save(os.path.join(data, "v.npy"), voxels)
    config = write(os.path.join(study, "study.toml"),
                   '[background]\ntype = "file"\n[background.file]\npath = "../../data/v.npy"\n'
                   '[signal]\ndepth = 12.0\n')
    elsewhere = os.path.join(d, "elsewhere")
    os.makedirs(elsewhere)
    out = os.path.join(d, "vol")
    stereobs("volume", "--config", os.path.relpath(config, elsewhere), "--out", out,
             "--set", "signal.type=none", cwd=elsewhere)
    got = np.load(os.path.join(out, "volume.npy"))
    assert np.array_equal(got.astype(np.float64), voxels.astype(np.float64)), "not the file"
    # The printed configuration names the file by its resolved path, so it reads back anywhere.
    printed = stereobs("config", "--config", config, cwd=elsewhere).stdout
    assert f'path = "{os.path.join(data, "v.npy")}"' in printed, printed
    write(config, '[background]\ntype = "file"\n[background.file]\npath = "missing.npy"\n')
    done = stereobs("volume", "--config", config, "--out", out, "--force", status=1, cwd=elsewhere)
    assert os.path.join(study, "missing.npy") in done.stderr, done.stderr
    print(done.stderr.strip())


def case_unread_keys():
    d = fresh("unread")
    config = write(os.path.join(d, "study.toml"),
                   '[background]\ntype = "white"\n[background.file]\npath = "/data/v.nii"\n')
    done = stereobs("run", "--config", config, "--out", os.path.join(d, "x"), status=1)
    for part in ("study.toml:4", "background.file.path", "background.type", "study.toml:2",
                 "nothing reads it"):
        assert part in done.stderr, (part, done.stderr)
    done = stereobs("run", "--set", "background.type=lumpy", "--set", "background.white.mean=3",
                    "--out", os.path.join(d, "x"), status=1)
    assert "background.white.mean" in done.stderr and "background.type" in done.stderr, \
        done.stderr
    done = stereobs("run", "--set", "estimation.points=3", "--out", os.path.join(d, "x"),
                    status=1)
    assert "estimation.points" in done.stderr and "study.task" in done.stderr, done.stderr
    assert not os.path.exists(os.path.join(d, "x"))
    # The printed default configuration names every key at its default: it still reads.
    printed = write(os.path.join(d, "printed.toml"), stereobs("config").stdout)
    stereobs("config", "--config", printed)
    print("keys nothing reads are errors; the printed configuration still reads")


def case_anisotropic_file():
    import nibabel as nib
    d = fresh("anisotropic")
    rng = np.random.default_rng(3)
    a = (rng.random((20, 18, 10)) * 200).astype(np.float32)  # x, y, z; 2 mm slices
    path = os.path.join(d, "ct.nii")
    nib.save(nib.Nifti1Image(a, np.diag([1.0, 1.0, 2.0, 1.0])), path)
    base = ["--set", "background.type=file", "--set", f"background.file.path={path}",
            "--set", "signal.type=none", "--set", "volume.voxel_type=float32"]
    done = stereobs("volume", *base, "--out", os.path.join(d, "refused"), status=1)
    assert "not cubes" in done.stderr and "background.file.anisotropic" in done.stderr, \
        done.stderr
    stereobs("volume", *base, "--set", "background.file.anisotropic=resample",
             "--out", os.path.join(d, "v"))
    got = np.load(os.path.join(d, "v", "volume.npy"))  # z, y, x
    source = a.transpose(2, 1, 0).astype(np.float64)
    # 1 mm cubes: slice k at 2 mm spacing lies at k / 2, linear between source slices.
    z = np.arange(19) / 2.0
    lo = np.floor(z).astype(int)
    hi = np.minimum(lo + 1, 9)
    t = (z - lo)[:, None, None]
    expected = (1 - t) * source[lo] + t * source[hi]
    assert got.shape == expected.shape, (got.shape, expected.shape)
    err = np.abs(got - expected).max()
    assert err < 1e-3, err
    print(f"2 mm slices resampled to 1 mm cubes: {got.shape}, max error {err:.2e}")


def run_study(out, keys):
    stereobs("run", "--out", out, "--force", *sets(keys))
    with open(os.path.join(out, "results.json"), encoding="utf-8") as f:
        r = json.load(f)
    return {o["name"]: o for o in r["points"][0]["observers"]}, r


def case_plan_predicts_the_study():
    d = fresh("plan")
    study = FAST[:-2] + ["study.images_per_class=2000"]
    plan = json.loads(stereobs("plan", "--json", "--auc-within", "0.03", "--pilot", "1500",
                               *sets(study)).stdout)[0]
    observers, _ = run_study(os.path.join(d, "at_config"), study)
    for o in plan["observers"]:
        got = observers[o["name"]]
        ci = got["snr"]["ci"] if o["hotelling_rule"] else got["snr_held_out"]["ci"]
        width = (ci[1] - ci[0]) / 2
        assert abs(o["snr_half_width"] / width - 1) < 0.25, (o["name"], o["snr_half_width"], width)
        auc_width = (got["auc"]["ci"][1] - got["auc"]["ci"][0]) / 2
        assert abs(o["auc_half_width"] / auc_width - 1) < 0.25, (o["name"], o["auc_half_width"],
                                                                   auc_width)
        # The held-out SNR expected at N, with the pilot's own uncertainty (its SNR's interval
        # scaled as the expectation is), meets the study's interval.
        lo, hi = got["snr_held_out"]["ci"]
        rho = o["expected_held_out"] / o["pilot_snr"]
        expect_lo, expect_hi = (rho * v for v in o["pilot_snr_ci"])
        assert expect_lo <= hi and lo <= expect_hi, (o["name"], o, lo, hi)
    stereo = next(o for o in plan["observers"] if o["name"] == "hotelling:stereo")
    n = stereo["images_for_auc"]
    observers, _ = run_study(os.path.join(d, "planned"), FAST[:-2] + [f"study.images_per_class={n}"])
    ci = observers["hotelling:stereo"]["auc"]["ci"]
    assert 0.03 * 0.75 < (ci[1] - ci[0]) / 2 < 0.03 * 1.25, (n, ci)
    print(f"plan: hotelling:stereo needs {n} images per class for AUC +- 0.03; the study at {n} "
          f"gives +- {(ci[1] - ci[0]) / 2:.4f}")


def case_training_diagnostic():
    d = fresh("training")
    done = stereobs("run", "--out", os.path.join(d, "few"), *sets(FAST))
    with open(os.path.join(d, "few", "results.json"), encoding="utf-8") as f:
        r = json.load(f)
    stereo = next(o for o in r["points"][0]["observers"] if o["name"] == "hotelling:stereo")
    t = stereo["training"]
    assert t["dominated"] and t["predicted_held_out_ratio"] < 0.95, t
    assert "training error holds the held-out SNR and AUC below" in done.stderr, done.stderr
    assert any("hotelling:stereo (50 dimensions" in w for w in r["warnings"]), r["warnings"]
    # Observers without an ideal SNR have no diagnostic.
    assert all("training" not in o for o in r["points"][0]["observers"]
               if o["snr"].get("correction") == "held-out")
    n = t["images_per_class_for_within"]
    observers, r = run_study(os.path.join(d, "enough"),
                             FAST[:-2] + [f"study.images_per_class={n}",
                                          'observer.list=["hotelling:stereo"]'])
    t = observers["hotelling:stereo"]["training"]
    assert not t["dominated"] and t["predicted_held_out_ratio"] >= 0.95, t
    assert not any("training error" in w for w in r["warnings"]), r["warnings"]
    # The measured ratio agrees with the prediction within the held-out SNR's error.
    o = observers["hotelling:stereo"]
    se = o["snr_held_out"]["standard_error"] / o["snr"]["corrected"]
    assert abs(t["observed_held_out_ratio"] - t["predicted_held_out_ratio"]) < 4 * se + 0.03, t
    print(f"training: warned at 150 images per class, not at the {n} it names")


def case_interchange():
    import csv
    d = fresh("interchange")
    out = os.path.join(d, "s")
    observers, r = run_study(out, FAST)
    point = r["points"][0]
    files = point["test_statistics"]
    with open(os.path.join(out, files["csv"]), encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    names = [o["name"] for o in point["observers"]]
    assert list(rows[0].keys()) == ["case", "truth"] + names, rows[0].keys()
    for name, o in observers.items():
        for cls, truth in (("absent", "0"), ("present", "1")):
            npy = np.load(os.path.join(out, o["statistics"][cls]))
            col = np.array([float(row[name]) for row in rows if row["truth"] == truth])
            assert np.array_equal(col, npy), (name, cls)  # the shortest digits read back exactly
    assert rows[0]["case"].startswith("absent_") and rows[-1]["case"].startswith("present_")
    # iMRMC: the description with N0, N1, NR, NM, then BEGIN DATA: and reader,case,modality,score.
    with open(os.path.join(out, files["imrmc"]), encoding="utf-8") as f:
        text = f.read().splitlines()
    begin = text.index("BEGIN DATA:")
    sizes = dict(line.split("=") for line in text[:begin] if "=" in line and line[:2] in
                 ("N0", "N1", "NR", "NM"))
    n0, n1 = observers["hotelling:stereo"]["test"]["absent"], observers["hotelling:stereo"]["test"]["present"]
    assert sizes == {"N0": str(n0), "N1": str(n1), "NR": "2", "NM": "4"}, sizes
    truth, scores = {}, {}
    for line in text[begin + 1:]:
        reader, case, modality, score = line.split(",")
        if reader == "-1":
            assert modality == "0" and case not in truth, line
            truth[case] = int(score)
        else:
            scores.setdefault((reader, modality), {})[case] = float(score)
    assert len(truth) == n0 + n1 and sum(truth.values()) == n1
    assert len(scores) == len(observers)
    for (reader, modality), by_case in scores.items():
        o = observers[f"{reader}:{modality}"]
        present = np.array([v for c, v in by_case.items() if truth[c] == 1])
        absent = np.array([v for c, v in by_case.items() if truth[c] == 0])
        auc = np.mean((present[:, None] > absent[None, :]) + 0.5 * (present[:, None] == absent[None, :]))
        assert abs(auc - o["auc"]["value"]) < 1e-12, (reader, modality, auc, o["auc"]["value"])
    # Every number in the CSV files is the shortest text that reads back as its double.
    for name in ("summary.csv", "comparisons.csv", files["csv"]):
        with open(os.path.join(out, name), encoding="utf-8") as f:
            for row in csv.reader(f):
                for cell in row:
                    try:
                        v = float(cell)
                    except ValueError:
                        continue
                    if cell.lower() in ("nan", "inf", "-inf") or not any(c in cell for c in ".e"):
                        continue
                    assert cell == repr(v) or cell == f"{v:g}" or len(cell) <= len(repr(v)), (name, cell)
    print(f"test statistics: {files['csv']} and {files['imrmc']} read back; AUCs agree")


def case_channel_shapes():
    d = fresh("channels")
    out = os.path.join(d, "s")
    observers, _ = run_study(out, FAST[:-2] + [
        "observer.roi_size=8", "observer.volume_roi_size=4", "study.images_per_class=400",
        "observer.lg_width=3", "observer.channel_count=3", "observer.volume_lg_width=2",
        "observer.volume_channel_count=2",
        'observer.list=["cho:left", "cho:volume", "mscho_a:volume", "bcho:stereo"]'])
    shapes = {name: np.load(os.path.join(out, o["channels"])).shape
              for name, o in observers.items()}
    assert shapes["cho:left"] == (3, 8, 8), shapes
    assert shapes["cho:volume"][1:] == (4, 4, 4), shapes
    assert shapes["mscho_a:volume"][1:] == (4, 4), shapes
    assert shapes["bcho:stereo"][0] == 2 and shapes["bcho:stereo"][2:] == (8, 8), shapes
    print("channel shapes:", shapes)


globals()["case_" + CASE]()
