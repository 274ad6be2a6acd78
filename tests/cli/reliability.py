#!/usr/bin/python3
"""reliability.py STEREOBS TMP CASE: what a user can rely on after each kind of failure.

Each CASE starts real stereobs runs and stops them as a cluster, a user or a full disk would:
SIGTERM, SIGINT, SIGHUP, a second signal, SIGKILL at several moments, two runs into one
directory, --force over a finished study, a file size limit. It then checks what is on disk:
finished points kept, nothing half written, the old study or the new one whole.
"""
import json
import os
import resource
import shutil
import signal
import subprocess
import sys
import time

import numpy as np

STEREOBS, TMP, CASE = sys.argv[1], sys.argv[2], sys.argv[3]
os.makedirs(TMP, exist_ok=True)

# A small study: well under a second.
FAST_KEYS = ["volume.size=32", "signal.depth=6", "signal.size=3", "camera.width=48",
             "camera.height=48", "camera.fov_y=30", "camera.focal_distance=96",
             "camera.eye_separation=12", "observer.roi_size=5", "observer.volume_roi_size=3",
             "study.images_per_class=150"]


def sets(keys):
    return [a for kv in keys for a in ("--set", kv)]


FAST = sets(FAST_KEYS)
# The small scene with 10000 images per class in four points, to be stopped and killed along
# the way: on 2 cores about 0.7 s per point, 1.5 s of comparisons, then the report (about 12 s,
# after the study is in place).
SLOW = sets(FAST_KEYS[:-1] + ["study.images_per_class=10000",
                              "sweep.display.crosstalk=[0, 0.1, 0.2, 0.3]"])


def fresh(name):
    path = os.path.join(TMP, name)
    shutil.rmtree(path, ignore_errors=True)
    for sibling in (".%s.stereobs-new" % name, ".%s.stereobs-old" % name):
        shutil.rmtree(os.path.join(TMP, sibling), ignore_errors=True)
    return path


def start(args, **kw):
    return subprocess.Popen([STEREOBS] + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, **kw)


def kill_job(proc):
    """SIGKILL to the run and to the report it may have started, as a scheduler ends a job: a
    report left drawing would keep the pipes open and go on writing after the run is gone."""
    os.killpg(proc.pid, signal.SIGKILL)
    proc.communicate()


def results(directory):
    with open(os.path.join(directory, "results.json")) as f:
        # nlohmann writes NaN as null; any non-finite constant is an error too.
        return json.load(f, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))


def wait_for_points(directory, n, proc, limit=120):
    """Waits until results.json lists n finished points."""
    deadline = time.time() + limit
    while time.time() < deadline:
        assert proc.poll() is None, "the run ended early: %s" % (proc.communicate(),)
        try:
            if len(results(directory)["finished_points"]) >= n:
                return
        except (FileNotFoundError, json.JSONDecodeError, KeyError):
            pass
        time.sleep(0.05)
    raise AssertionError("no %d finished points after %d s" % (n, limit))


def check_whole(directory, killed=False):
    """Every file with a final name is whole; results.json names only files that exist.
    Only SIGKILL may leave temporary files (hidden, never under a final name)."""
    for root, _, files in os.walk(directory):
        for name in files:
            path = os.path.join(root, name)
            if name.startswith(".stereobs-tmp-"):
                assert killed, "temporary file left: " + path
                continue
            if name.endswith(".npy"):
                np.load(path)
            elif name.endswith(".png"):
                with open(path, "rb") as f:
                    data = f.read()
                assert data.startswith(b"\x89PNG") and data.endswith(b"IEND\xaeB`\x82"), path
            elif name.endswith(".json"):
                with open(path) as f:
                    json.load(f)
    if not os.path.exists(os.path.join(directory, "results.json")):
        return None
    r = results(directory)
    for p in r["points"]:
        for o in p["observers"]:
            for cls in ("absent", "present"):
                s = np.load(os.path.join(directory, o["statistics"][cls]))
                assert len(s) == o["test"][cls], (o["name"], len(s))
    assert [p["index"] for p in r["points"]] == r["finished_points"]
    return r


def case_stop_signals_keep_finished_points():
    for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        out = fresh("sig")
        proc = start(["run", "--out", out] + SLOW)
        wait_for_points(out, 1, proc)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 128 + sig, (sig, proc.returncode, err)
        assert "stopped by %s" % signal.Signals(sig).name in err, err
        r = check_whole(out)
        assert r["complete"] is False and r["stopped"] == signal.Signals(sig).name, r["stopped"]
        assert 1 <= len(r["finished_points"]) < 4, r["finished_points"]
        with open(os.path.join(out, "summary.csv")) as f:
            rows = f.read().strip().split("\n")[1:]
        assert len(rows) == 6 * len(r["finished_points"]), len(rows)
        print(signal.Signals(sig).name, "kept points", r["finished_points"])


def case_second_signal_exits_at_once():
    out = fresh("twice")
    proc = start(["run", "--out", out] + SLOW)
    wait_for_points(out, 1, proc)
    proc.send_signal(signal.SIGTERM)
    time.sleep(0.01)
    proc.send_signal(signal.SIGTERM)
    t = time.time()
    proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, proc.returncode
    assert time.time() - t < 5
    r = check_whole(out, killed=True)  # exiting at once may leave a temporary file
    assert r is not None and not r["complete"]


def case_sigkill_at_any_moment_leaves_the_last_saved_state():
    # Before any file, in the first point, then about a point apart (0.7-1 s each on 2 cores),
    # and last after the study is whole (its report drawing).
    for delay in (0.05, 0.3, 0.8, 1.6, 2.6, 6.0):
        out = fresh("kill")
        proc = start(["run", "--out", out] + SLOW, start_new_session=True)
        time.sleep(delay)
        kill_job(proc)
        r = check_whole(out, killed=True)
        print("SIGKILL after %.2f s: %s" % (delay, "no results yet" if r is None else
                                               "%d points saved" % len(r["finished_points"])))
        if r is not None:
            assert r["complete"] is False or len(r["finished_points"]) == 4


def case_force_over_a_complete_study_leaves_old_or_new():
    out = fresh("force")
    subprocess.run([STEREOBS, "run", "--no-report", "--out", out, "--set", "study.seed=7"] + FAST,
                   check=True, capture_output=True)
    # Before the new study's directory, in its points, in its comparisons, and in the report
    # after it has replaced the old one.
    for delay in (0.05, 0.5, 1.2, 2.0, 3.0, 4.5, 7.0):
        proc = start(["run", "--out", out, "--force", "--set", "study.seed=8"] + SLOW,
                     start_new_session=True)
        time.sleep(delay)
        kill_job(proc)
        r = check_whole(out, killed=True)
        assert r is not None and r["complete"], "no complete study after SIGKILL at %.1f s" % delay
        seed = r["config"]["study"]["seed"]
        assert seed in (7, 8)
        if seed == 8:
            assert len(r["finished_points"]) == 4
        print("SIGKILL after %.1f s: the %s study is in place" % (delay, "old" if seed == 7 else "new"))
    # SIGTERM: the old study stays, and the message says where the new one's points are.
    subprocess.run([STEREOBS, "run", "--no-report", "--out", out, "--force", "--set",
                    "study.seed=7"] + FAST, check=True, capture_output=True)
    # A killed run leaves its partial study in the staging directory: not this run's.
    shutil.rmtree(os.path.join(TMP, ".force.stereobs-new"), ignore_errors=True)
    proc = start(["run", "--out", out, "--force", "--set", "study.seed=8"] + SLOW)
    wait_for_points(os.path.join(TMP, ".force.stereobs-new"), 1, proc)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert "previous study in" in err and "is unchanged" in err, err
    assert results(out)["config"]["study"]["seed"] == 7
    subprocess.run([STEREOBS, "run", "--no-report", "--out", out, "--force", "--set",
                    "study.seed=9"] + FAST, check=True, capture_output=True)
    r = check_whole(out)
    assert r["complete"] and r["config"]["study"]["seed"] == 9
    assert not os.path.exists(os.path.join(TMP, ".force.stereobs-new"))


def case_second_run_into_the_same_directory_is_refused():
    out = fresh("locked")
    proc = start(["run", "--out", out] + SLOW)
    wait_for_points(out, 0, proc)
    second = subprocess.run([STEREOBS, "run", "--no-report", "--out", out, "--force"] + FAST,
                            capture_output=True, text=True)
    proc.kill()
    proc.communicate()
    assert second.returncode == 1, second
    assert "is in use by another stereobs run (process %d on" % proc.pid in second.stderr, second.stderr
    # The report of a finished study waits for no run but is refused while one replaces it.
    subprocess.run([STEREOBS, "run", "--no-report", "--out", out, "--force"] + FAST, check=True,
                   capture_output=True)
    proc = start(["run", "--out", out, "--force"] + SLOW)
    wait_for_points(os.path.join(TMP, ".locked.stereobs-new"), 0, proc)
    report = subprocess.run([STEREOBS, "report", out], capture_output=True, text=True)
    proc.kill()
    proc.communicate()
    assert report.returncode == 1 and "in use by another stereobs run" in report.stderr, report.stderr
    assert subprocess.run([STEREOBS, "report", out], capture_output=True).returncode == 0


def case_full_disk_leaves_no_half_written_file():
    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (3000, 3000))
    out = fresh("full")
    proc = subprocess.run([STEREOBS, "run", "--no-report", "--out", out] + FAST,
                          capture_output=True, text=True, preexec_fn=limit)
    assert proc.returncode == 1, (proc.returncode, proc.stderr)
    assert "error writing" in proc.stderr, proc.stderr
    check_whole(out)
    print(proc.stderr.strip())


def case_volume_and_render_replace_whole_outputs():
    for command, marker in (("volume", "volume.json"), ("render", "meta.json")):
        out = fresh(command)
        small = ["--set", "volume.size=32", "--set", "signal.depth=6"]
        if command == "render":
            small += ["--set", "camera.width=32", "--set", "camera.height=32",
                      "--set", "camera.focal_distance=96"]
        subprocess.run([STEREOBS, command, "--out", out, "--index", "0"] + small, check=True,
                       capture_output=True)
        again = subprocess.run([STEREOBS, command, "--out", out, "--index", "1"] + small,
                               capture_output=True, text=True)
        assert again.returncode == 1 and "already holds" in again.stderr, again.stderr
        subprocess.run([STEREOBS, command, "--out", out, "--index", "1", "--force"] + small,
                       check=True, capture_output=True)
        with open(os.path.join(out, marker)) as f:
            assert json.load(f)["image"]["index"] == 1
        other = fresh(command + "1")
        subprocess.run([STEREOBS, command, "--out", other, "--index", "1"] + small, check=True,
                       capture_output=True)
        name = "volume.npy" if command == "volume" else "left.npy"
        assert (np.load(os.path.join(out, name)) == np.load(os.path.join(other, name))).all()
        check_whole(out)


def case_force_never_replaces_a_foreign_directory():
    out = fresh("foreign")
    os.makedirs(out)
    with open(os.path.join(out, "thesis.tex"), "w") as f:
        f.write("precious\n")
    proc = subprocess.run([STEREOBS, "run", "--no-report", "--out", out, "--force"] + FAST,
                          capture_output=True, text=True)
    assert proc.returncode == 1 and "did not write" in proc.stderr, proc.stderr
    assert open(os.path.join(out, "thesis.tex")).read() == "precious\n"


def case_config_in_results_reruns_identically():
    out = fresh("first")
    # The angle sets the eye separation: FAST's camera.eye_separation is left out.
    sweep = sets([kv for kv in FAST_KEYS if not kv.startswith("camera.eye_separation")] +
                 ["display.crosstalk_left=0.1", "sweep.camera.stereo_angle=[0, 4]",
                  # identical eyes at angle 0: a stereo observer's covariance is singular
                  'observer.list=["hotelling:left", "hotelling:right", "cho:left"]'])
    subprocess.run([STEREOBS, "run", "--no-report", "--out", out] + sweep, check=True,
                   capture_output=True)
    r = results(out)
    # stereo_angle = 0, given, means a zero angle: the signal projects to the same pixel in
    # both eyes; 4 degrees gives it disparity.
    zero, four = r["points"]
    assert zero["signal_pixel"]["left"] == zero["signal_pixel"]["right"], zero["signal_pixel"]
    assert four["signal_pixel"]["left"] != four["signal_pixel"]["right"]
    toml = os.path.join(TMP, "from_results.toml")
    with open(toml, "w") as f:
        f.write(r["config_toml"])
    printed = os.path.join(TMP, "printed.toml")
    with open(printed, "w") as f:
        f.write(subprocess.run([STEREOBS, "config", "--config", toml], check=True,
                               capture_output=True, text=True).stdout)
    again = fresh("again")
    subprocess.run([STEREOBS, "run", "--no-report", "--out", again, "--config", printed],
                   check=True, capture_output=True)
    s = results(again)
    for key in ("seconds", "threads", "peak_memory_bytes"):
        r.pop(key), s.pop(key)
    for p in r["points"] + s["points"]:
        p.pop("seconds")
    assert r["points"] == s["points"]
    assert r["config"] == s["config"]


def case_degenerate_statistics_are_a_failed_point_not_nan():
    out = fresh("degenerate")
    proc = subprocess.run([STEREOBS, "run", "--no-report", "--out", out, "--set",
                           "observer.internal_noise=1e308",
                           "--set", "sweep.signal.amplitude=[8, 9]"] + FAST,
                          capture_output=True, text=True)
    assert proc.returncode == 4, (proc.returncode, proc.stderr)
    r = check_whole(out)  # refuses NaN and infinity
    assert r["complete"] and len(r["failed_points"]) == 2, r["failed_points"]
    assert "not a finite number" in r["failed_points"][0]["error"], r["failed_points"]


def case_command_line_conventions():
    def run(*args):
        return subprocess.run([STEREOBS] + list(args), capture_output=True, text=True)
    p = run("frobnicate")
    assert p.returncode == 2 and "unknown command 'frobnicate'" in p.stderr and "usage:" in p.stderr, p
    p = run("config", "--threads", "2")
    assert p.returncode == 2 and "usage:" in p.stderr, p
    p = run("run", "--no-such-option")
    assert p.returncode == 2, p
    p = run("report", os.path.join(TMP, "no_such_study"))
    assert p.returncode == 1 and "not a directory" in p.stderr and "Traceback" not in p.stderr, p
    out = fresh("incomplete")
    proc = start(["run", "--out", out] + SLOW)
    wait_for_points(out, 1, proc)
    proc.send_signal(signal.SIGTERM)
    proc.communicate()
    p = run("report", out)
    assert p.returncode == 1 and "is incomplete" in p.stderr and "Traceback" not in p.stderr, p
    # Progress reaches a log as plain lines.
    p = run("run", "--out", fresh("progress"), *FAST)
    assert p.returncode == 0 and "study: 100% (300/300)" in p.stderr, p.stderr


def case_memory_limits_are_checked_before_allocating():
    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))
    for args, key in ((["volume", "--set", "volume.size=1100"], "volume.size = 1100"),
                      (["run", "--threads", "2", "--set", "volume.size=512",
                        "--set", "study.full_frames=true"], "the study on 2 threads needs"),
                      # Whole frames are rendered for each point's example pair even when the
                      # observers read regions only.
                      (["run", "--threads", "2", "--set", "camera.width=16384",
                        "--set", "camera.height=16384"], "the study on 2 threads needs")):
        p = subprocess.run([STEREOBS] + args + ["--out", fresh("memory")], capture_output=True,
                           text=True, preexec_fn=limit)
        assert p.returncode == 1, (p.returncode, p.stderr)
        assert key in p.stderr and "of memory, but only" in p.stderr and "RLIMIT_AS" in p.stderr, p.stderr
        assert not os.path.exists(os.path.join(TMP, "memory", "results.json"))
        print(p.stderr.strip())


globals()["case_" + CASE]()
print("ok:", CASE)
