"""The Python module against the command line and the study: the same bytes, the same numbers."""

import json
import os
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest

import stereobs

CLI = os.environ.get("STEREOBS_CLI", "build/apps/stereobs")

# A study small enough for a test: 64^3 volumes, 6 x 6 regions of interest.
SMALL = {
    "volume.size": 64,
    "observer.roi_size": 6,
    "observer.volume_roi_size": 3,
    "observer.lg_width": 3.0,
    "observer.channel_count": 3,
    "study.images_per_class": 200,
    "compare.resamples": 200,
}


def cli(*args):
    """Runs the command line (an argument vector, no shell); returns its stdout."""
    done = subprocess.run([CLI, *args], capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    return done.stdout


def sets(overrides):
    out = []
    for k, v in overrides.items():
        out += ["--set", f"{k}={json.dumps(v) if isinstance(v, list) else v}"]
    return out


def test_render_equals_the_command_lines_files_byte_for_byte(tmp_path):
    overrides = {"volume.size": 64, "camera.width": 96, "camera.height": 80,
                 "display.crosstalk": 0.1, "display.bits": 8}
    cli("render", "--out", str(tmp_path / "r"), "--class", "absent", "--index", "3",
        *sets(overrides))
    config = stereobs.Config(overrides=overrides)
    left, right, meta = stereobs.render(config, cls="absent", index=3)
    for name, image in (("left", left), ("right", right)):
        saved = np.load(tmp_path / "r" / f"{name}.npy")
        assert saved.dtype == image.dtype and saved.shape == image.shape
        assert saved.tobytes() == image.tobytes()
    shown_left, shown_right = stereobs.display(config, left, right, cls="absent", index=3)
    assert np.load(tmp_path / "r" / "displayed_left.npy").tobytes() == shown_left.tobytes()
    assert np.load(tmp_path / "r" / "displayed_right.npy").tobytes() == shown_right.tobytes()
    with open(tmp_path / "r" / "meta.json", encoding="utf-8") as f:
        cli_meta = json.load(f)
    assert meta["camera"] == cli_meta["camera"]
    assert meta["signal"] == cli_meta["signal"]
    assert meta["counters"] == cli_meta["counters"]


def test_arrays_come_out_without_copies():
    config = stereobs.Config(overrides={"volume.size": 32, "camera.width": 64,
                                        "camera.height": 64})
    g = stereobs.volume(config, "present", 0)
    left, _, _ = stereobs.render(config)
    assert g.shape == (32, 32, 32) and g.dtype == np.uint8
    # The library's own buffers, owned through a capsule rather than copied into numpy.
    assert not g.flags["OWNDATA"] and not left.flags["OWNDATA"]
    assert g.base is not None and left.base is not None


def test_a_users_numpy_volume_renders_like_the_same_volume_as_a_file(tmp_path):
    rng = np.random.default_rng(5)
    g = rng.integers(0, 256, size=(48, 40, 32), dtype=np.uint8)  # (z, y, x)
    path = tmp_path / "mine.npy"
    np.save(path, g)
    base = {"camera.width": 80, "camera.height": 64}
    from_array, right_a, meta = stereobs.render(stereobs.Config(overrides=base), volume=g)
    from_file = stereobs.Config(overrides={**base, "background.type": "file",
                                           "background.file.path": str(path),
                                           "signal.type": "none"})
    left_f, right_f, _ = stereobs.render(from_file)
    assert from_array.tobytes() == left_f.tobytes()
    assert right_a.tobytes() == right_f.tobytes()
    assert meta["volume"]["shape"] == [48, 40, 32]
    # The file's voxels are the array's, (z, y, x) in both.
    assert stereobs.volume(from_file, "absent", 0).tobytes() == g.tobytes()


def test_hotelling_and_cho_on_the_studys_inputs_equal_the_studys_results():
    config = stereobs.Config(overrides={
        **SMALL, "observer.list": ["hotelling:stereo", "hotelling:left", "cho:stereo"]})
    results = stereobs.run(config)
    assert results["complete"]
    observers = {o["name"]: o for o in results["points"][0]["observers"]}
    n = SMALL["study.images_per_class"]
    train, test = range(0, n // 2), range(n // 2, n)
    pieces = {(cls, part): stereobs.inputs(config, cls, idx)
              for cls in ("absent", "present") for part, idx in (("train", train), ("test", test))}

    def stereo(cls, part):
        x = pieces[(cls, part)]
        return np.concatenate([x["left"].reshape(len(x["left"]), -1),
                               x["right"].reshape(len(x["right"]), -1)], axis=1)

    def check(mine, theirs):
        for field in ("snr", "auc", "snr_held_out", "train", "test", "dimension"):
            assert mine[field] == theirs[field], field
        assert mine["statistic_snr"] == theirs["statistic_snr"]

    h = stereobs.hotelling(stereo("absent", "train"), stereo("present", "train"),
                           stereo("absent", "test"), stereo("present", "test"))
    check(h, observers["hotelling:stereo"])
    left = stereobs.hotelling(*(pieces[(c, p)]["left"] for c, p in
                                (("absent", "train"), ("present", "train"),
                                 ("absent", "test"), ("present", "test"))))
    check(left, observers["hotelling:left"])

    def pair(cls, part):
        x = pieces[(cls, part)]
        return np.stack([x["left"], x["right"]], axis=1)

    c = stereobs.cho(pair("absent", "train"), pair("present", "train"),
                     pair("absent", "test"), pair("present", "test"), config=config)
    check(c, observers["cho:stereo"])
    assert h["template"].shape == (72,)
    assert len(h["statistics"]["absent"]) == n - n // 2


def test_run_writes_the_results_directory_and_reports_progress(tmp_path):
    seen = []
    out = tmp_path / "study"
    results = stereobs.run(stereobs.Config(overrides=SMALL), out=out, report_html=True,
                           progress=lambda done, total: seen.append((done, total)))
    assert (out / "report.html").is_file()
    with open(out / "results.json", encoding="utf-8") as f:
        assert json.load(f) == results
    assert results["complete"] and results["finished_points"] == [0]
    assert seen and seen[-1][0] == seen[-1][1] == 2 * SMALL["study.images_per_class"]
    # The command line on the same configuration: the same numbers.
    cli("run", "--no-report", "--out", str(tmp_path / "cli"), *sets(SMALL))
    with open(tmp_path / "cli" / "results.json", encoding="utf-8") as f:
        theirs = json.load(f)
    assert theirs["points"][0]["observers"] == results["points"][0]["observers"]


def test_ctrl_c_stops_a_run_cleanly_and_keeps_what_is_finished(tmp_path):
    out = tmp_path / "study"
    config = stereobs.Config(overrides={**SMALL, "sweep.display.crosstalk": [0, 0.1, 0.2, 0.3],
                                        "study.images_per_class": 3000})
    timer = threading.Timer(1.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            stereobs.run(config, out=out)
    finally:
        timer.cancel()
    with open(out / "results.json", encoding="utf-8") as f:
        saved = json.load(f)
    assert saved["complete"] is False
    assert saved["stopped"] == "KeyboardInterrupt"
    assert saved["points_total"] == 4 and len(saved["finished_points"]) < 4


def test_bad_keys_raise_value_errors_naming_the_key():
    cases = [
        (lambda: stereobs.Config(overrides={"volume.sise": 64}), "volume.sise"),
        (lambda: stereobs.Config({"display": {"crosstalk": 2.0}}), "display.crosstalk"),
        (lambda: stereobs.Config(toml="[camera]\nwidth = -1\n"), "camera.width"),
        (lambda: stereobs.render(stereobs.Config(overrides={"camera.focal_distance": 10})),
         "camera.focal_distance"),
        (lambda: stereobs.Config(overrides={"signal.depth": float("nan")}), "signal.depth"),
        (lambda: stereobs.Config(overrides={"display.bits": 9}).check(), "display.bits"),
        (lambda: stereobs.run(stereobs.Config(overrides={"study.images_per_class": 10})),
         "study.images_per_class"),
    ]
    for make, key in cases:
        with pytest.raises(ValueError) as error:
            make()
        assert key in str(error.value)
        assert isinstance(error.value, stereobs.Error)
    with pytest.raises(ValueError, match="present.*absent"):
        stereobs.volume(None, "maybe", 0)


def test_config_round_trips_through_toml_and_dict():
    config = stereobs.Config({"volume": {"size": 48}, "display.crosstalk": 0.05,
                              "sweep": {"camera.stereo_angle": [1.0, 2.0]}},
                             overrides=["observer.roi_size=8"])
    d = config.to_dict()
    assert d["volume"]["size"] == 48 and d["observer"]["roi_size"] == 8
    assert d["sweep"] == {"camera.stereo_angle": [1.0, 2.0]}
    assert config["display.crosstalk"] == 0.05
    again = stereobs.Config(toml=config.to_toml())
    assert again.to_dict()["display"] == d["display"]
    assert stereobs.Config(d).to_dict() == d


def test_the_worked_example_reproduces_the_studys_table_and_plots(tmp_path):
    source = os.environ.get("STEREOBS_SOURCE_DIR", ".")
    script = os.path.join(source, "examples", "python", "default_study.py")
    done = subprocess.run([sys.executable, script, "--quick", "--out", str(tmp_path)],
                          capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    with open(tmp_path / "default_table.txt", encoding="utf-8") as f:
        rows = f.read().splitlines()[1:]
    quick = stereobs.Config(overrides={"volume.size": 64, "observer.roi_size": 8,
                                       "observer.volume_roi_size": 4,
                                       "study.images_per_class": 400, "compare.resamples": 200})
    cli_out = tmp_path / "cli"
    cli("run", "--no-report", "--out", str(cli_out), "--set", "volume.size=64", "--set",
        "observer.roi_size=8", "--set", "observer.volume_roi_size=4", "--set",
        "study.images_per_class=400", "--set", "compare.resamples=200")
    with open(cli_out / "results.json", encoding="utf-8") as f:
        observers = json.load(f)["points"][0]["observers"]
    assert [r.split()[0] for r in rows] == [o["name"] for o in observers]
    for row, o in zip(rows, observers):
        assert float(row.split()[1]) == round(o["snr"]["corrected"], 3)
    assert quick.to_dict()["volume"]["size"] == 64
    png = tmp_path / "snr_against_crosstalk.png"
    with open(png, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    assert "4 crosstalk values" in done.stdout


def test_run_runs_the_estimation_task_as_the_command_line_does(tmp_path):
    # The same study loop: the same results.json and files as `stereobs run`.
    keys = {**SMALL, "study.task": "estimation", "signal.type": "gaussian", "signal.size": 2,
            "signal.amplitude": 200, "observer.roi_size": 3, "estimation.points": 3,
            "estimation.depth_range": [5.0, 9.0], "estimation.step": 0.5,
            "estimation.images_per_point": 60, "estimation.train_images": 70,
            "estimation.test_images": 50, "estimation.views": ["stereo", "left"]}
    results = stereobs.run(stereobs.Config(overrides=keys), out=str(tmp_path / "py"))
    assert results["task"] == "estimation" and results["complete"]
    cli("run", "--no-report", "--out", str(tmp_path / "cli"), *sets(keys))
    with open(tmp_path / "cli" / "results.json") as f:
        theirs = json.load(f)
    timing = ("seconds", "saved_at", "peak_memory_bytes", "threads")
    def strip(d):
        d = {k: v for k, v in d.items() if k not in timing}
        d["points"] = [{k: v for k, v in p.items() if k != "seconds"} for p in d["points"]]
        return d
    assert strip(dict(results)) == strip(theirs)
    ml = results.array(results["points"][0]["estimation"]["inputs"][0]["estimates"]["ml"])
    assert ml.shape == (50,)
    table = results.table()
    assert len(table) == 2 * 3 and set(table["input"]) == {"stereo", "left"}
    stereo = table[table["input"] == "stereo"]
    assert (stereo["bound_others_unknown"] >= stereo["bound_alone"] * 0.999).all()


def test_stage_calls_refuse_empty_and_non_finite_arrays_with_value_errors(tmp_path):
    # Arrays with no images or no pixels, NaN pixels, volumes beyond what a render keeps finite
    # and a negative thread count are ValueErrors that say what was wrong, never a crash.
    config = stereobs.Config(overrides=SMALL)
    empty = np.zeros((10, 0))
    some = np.random.default_rng(1).normal(size=(10, 4))
    cases = [
        (lambda: stereobs.hotelling(empty, empty, empty, empty), "is empty"),
        (lambda: stereobs.hotelling(np.zeros((0, 4)), some, some, some), "is empty"),
        (lambda: stereobs.display(config, np.full((4, 4), np.nan, np.float32),
                                  np.zeros((4, 4), np.float32)), "NaN or infinity at pixel"),
        (lambda: stereobs.display(config, np.zeros((0, 4), np.float32),
                                  np.zeros((0, 4), np.float32)), "has no pixels"),
        (lambda: stereobs.render(config, np.full((64, 64, 64), 3e38, np.float32)),
         "beyond 1e15"),
        (lambda: stereobs.run(config, str(tmp_path / "out"), threads=-1), "threads must be"),
        (lambda: stereobs.volume(config, 3, 0), "cls must be"),
        (lambda: stereobs.hotelling(some, some, some, some, confidence="high"),
         "confidence must be a number"),
        (lambda: stereobs.hotelling([["a"] * 4] * 10, some, some, some),
         "train_absent must be an array of numbers"),
        (lambda: stereobs.volume(config, "present", "x"), "index must be an integer"),
        # More than any machine here has (a 4096^3 volume and 16384^2 frames): refused before
        # anything is allocated, not a MemoryError.
        (lambda: stereobs.render(stereobs.Config(overrides={
            "volume.size": 4096, "camera.width": 16384, "camera.height": 16384})),
         "of memory, but only"),
    ]
    for call, words in cases:
        with pytest.raises(ValueError, match=words):
            call()


def test_deeply_nested_configurations_are_value_errors_not_recursion_errors():
    deep = {}
    node = deep
    for _ in range(1000):
        node["a"] = {}
        node = node["a"]
    with pytest.raises(ValueError, match="nested more than 32 levels"):
        stereobs.Config(deep)
    value = []
    for _ in range(1000):
        value = [value]
    with pytest.raises(ValueError, match="nested more than 32 levels"):
        stereobs.Config(overrides={"observer.list": value})


def _mann_whitney(absent, present):
    """The AUC as the share of (present, absent) pairs in order, ties counting half."""
    a = np.asarray(absent)[None, :]
    p = np.asarray(present)[:, None]
    return float(np.mean((p > a) + 0.5 * (p == a)))


def test_run_without_out_returns_its_arrays_loaded_and_a_table(tmp_path):
    results = stereobs.run(SMALL)
    assert isinstance(results, stereobs.Results) and isinstance(results, dict)
    assert results.dir is None  # the temporary directory is gone, the arrays are not
    absent, present = results.statistics(0, "hotelling:stereo")
    o = next(o for o in results["points"][0]["observers"] if o["name"] == "hotelling:stereo")
    assert absent.shape == (o["test"]["absent"],) and present.shape == (o["test"]["present"],)
    # The AUC of the loaded statistics, computed here, is the study's.
    assert abs(_mann_whitney(absent, present) - o["auc"]["value"]) < 1e-12
    assert results.array(o["template"]).shape == (2, 6, 6)
    table = results.table()
    import pandas as pd
    assert isinstance(table, pd.DataFrame)
    assert len(table) == len(results["points"][0]["observers"])
    row = table[table.observer == "hotelling:stereo"].iloc[0]
    assert row.auc == o["auc"]["value"] and row.snr_held_out == o["snr_held_out"]["value"]
    assert row.efficiency_ideal == 1.0
    with pytest.raises(stereobs.Error, match="no observer 'npw:left'"):
        results.statistics(0, "npw:left")
    # With out, the directory stays and is named.
    kept = stereobs.run(SMALL, out=tmp_path / "kept")
    assert kept.dir == str(tmp_path / "kept")
    assert np.array_equal(kept.statistics(0, "cho:left")[1], results.statistics(0, "cho:left")[1])


def test_score_of_the_studys_statistics_is_the_studys_and_of_known_gaussians_their_truth():
    results = stereobs.run(SMALL)
    for o in results["points"][0]["observers"]:
        s = stereobs.score(*results.statistics(0, o["name"]))
        assert s["auc"]["value"] == o["auc"]["value"], o["name"]
        assert tuple(s["auc"]["ci"]) == tuple(o["auc"]["ci"]), o["name"]
        assert s["snr"]["value"] == o["snr_held_out"]["value"], o["name"]
        assert tuple(s["snr"]["ci"]) == tuple(o["snr_held_out"]["ci"]), o["name"]
    # Ratings with a known separation: d' = 1.5, AUC = Phi(1.5 / sqrt 2) = 0.8556.
    rng = np.random.default_rng(7)
    covered = 0
    for _ in range(40):
        s = stereobs.score(rng.normal(0, 1, 400), rng.normal(1.5, 1, 400))
        covered += s["snr"]["ci"][0] <= 1.5 <= s["snr"]["ci"][1]
        assert abs(s["auc"]["value"] - 0.8556) < 0.05
    assert covered >= 34, covered  # a 95 % interval: 38 of 40 expected
    with pytest.raises(stereobs.Error, match="at least 2 values"):
        stereobs.score([1.0], [2.0, 3.0])
    with pytest.raises(stereobs.Error, match="NaN"):
        stereobs.score([1.0, float("nan")], [2.0, 3.0])


def test_help_of_every_public_function_says_what_it_returns():
    import ast
    import inspect
    for name in ("run", "score", "volume", "render", "display", "inputs", "hotelling", "cho",
                 "report"):
        doc = inspect.getdoc(getattr(stereobs, name))
        assert doc and len(doc) > 80, name
    assert "Results" in inspect.getdoc(stereobs.run)
    assert "table()" in inspect.getdoc(stereobs.Results)
    # The stubs parse and name every public function with annotations.
    here = os.path.dirname(stereobs.__file__)
    stub = ast.parse(open(os.path.join(here, "__init__.pyi"), encoding="utf-8").read())
    typed = {n.name for n in stub.body if isinstance(n, ast.FunctionDef) and n.returns}
    assert set(stereobs.__all__) - {"Config", "Error", "Results", "__version__"} <= typed
    assert os.path.isfile(os.path.join(here, "py.typed"))


def test_the_ratings_example_runs_and_scores_below_its_observer(tmp_path):
    source = os.environ.get("STEREOBS_SOURCE_DIR", ".")
    script = os.path.join(source, "examples", "python", "own_ratings.py")
    done = subprocess.run([sys.executable, script, "--out", str(tmp_path)], capture_output=True,
                          text=True, check=False)
    assert done.returncode == 0, done.stderr
    lines = {line.split("  ")[0].strip(): line for line in done.stdout.splitlines()
             if "AUC" in line and "SNR" in line}
    auc = {k: float(v.split("AUC ")[1].split()[0]) for k, v in lines.items()}
    # Internal noise and 5 rating levels lose information: the reader is below its observer.
    assert auc["simulated reader"] < auc["hotelling:stereo"], auc
    assert os.path.isfile(tmp_path / "own_ratings_table.csv")


def test_cho_gives_the_studys_statistics_for_a_cho_anywhere_in_the_list():
    # With internal noise each observer draws its own noise, by its place in observer.list:
    # cho() finds that place in the configuration, so the second and third observers come out
    # as the study has them.
    config = stereobs.Config(overrides={
        **SMALL, "observer.internal_noise": 0.2,
        "observer.list": ["hotelling:left", "cho:left", "cho:stereo"]})
    results = stereobs.run(config)
    n = SMALL["study.images_per_class"]
    train, test = range(0, n // 2), range(n // 2, n)
    x = {(cls, part): stereobs.inputs(config, cls, idx)
         for cls in ("absent", "present") for part, idx in (("train", train), ("test", test))}
    order = (("absent", "train"), ("present", "train"), ("absent", "test"), ("present", "test"))
    left = stereobs.cho(*(x[k]["left"] for k in order), config=config)
    pair = stereobs.cho(*(np.stack([x[k]["left"], x[k]["right"]], axis=1) for k in order),
                        config=config)
    for mine, name in ((left, "cho:left"), (pair, "cho:stereo")):
        absent, present = results.statistics(0, name)
        assert np.array_equal(mine["statistics"]["absent"], absent), name
        assert np.array_equal(mine["statistics"]["present"], present), name
    # At the first place, the noise is another draw: the statistics differ.
    first = stereobs.cho(*(x[k]["left"] for k in order), config=config, position=0)
    assert not np.array_equal(first["statistics"]["absent"], results.statistics(0, "cho:left")[0])
