#!/usr/bin/python3
"""cluster.py STEREOBS TMP CASE [MPIRUN]: studies beyond one process (docs/cluster.md).

MPI runs on 1, 2 and 3 ranks, array-job shards merged back, and stopped studies resumed must
all give the results directory of one uninterrupted single-process run: results.json equal
once the timings are set aside, every other file the same bytes. Failing ranks must end the
whole job with their error, never hang, and bad shard sets must be refused by name.
"""
import fcntl
import json
import os
import shutil
import signal
import subprocess
import sys
import time

STEREOBS, TMP, CASE = os.path.abspath(sys.argv[1]), sys.argv[2], sys.argv[3]
MPIRUN = sys.argv[4] if len(sys.argv) > 4 else "mpirun"
os.makedirs(TMP, exist_ok=True)

# A small scene with many training groups (63) and test rounds (4 of 256 images), in two
# sweep points: a second or two per point on 2 cores.
KEYS = ["volume.size=32", "signal.depth=6", "signal.size=3", "camera.width=48",
        "camera.height=48", "camera.fov_y=30", "camera.focal_distance=96",
        "camera.eye_separation=12", "observer.roi_size=5", "observer.volume_roi_size=3",
        "study.images_per_class=2000", "sweep.display.crosstalk=[0, 0.2]"]
STUDY = [a for kv in KEYS for a in ("--set", kv)]
# The same scene with 600 images per class, for the refused and damaged shard sets, which also
# run under the sanitizers: each point's files still hold several training groups (19) and test
# rounds (2).
FEW = [kv.replace("=2000", "=600") if kv.startswith("study.images_per_class") else kv
       for kv in STUDY]
# Longer (about 5 s on 2 cores), for stopping at several moments.
LONG = STUDY[:-3] + ["study.images_per_class=12000", "--set",
                     "sweep.display.crosstalk=[0, 0.1, 0.2]"]
# The estimation task on the same scene, two sweep points of about 5700 images each.
EST_KEYS = KEYS[:9] + ["observer.roi_size=3", "observer.volume_roi_size=3", "study.task=estimation",
                       "signal.type=gaussian", "signal.size=2", "signal.amplitude=200",
                       "estimation.depth_range=[5.0, 9.0]", "estimation.points=3",
                       "estimation.step=0.5", "estimation.images_per_point=300",
                       "estimation.train_images=300", "estimation.test_images=600",
                       'estimation.views=["stereo", "left"]', "sweep.display.crosstalk=[0, 0.2]"]
EST = [a for kv in EST_KEYS for a in ("--set", kv)]
# Keys of results.json that say how long and on what a run ran, not what it found.
SEARCH_KEYS = KEYS[:8] + ["study.task=search", "signal.depth=12", "signal.size=2",
                          "signal.amplitude=60", "search.lateral_extent=2",
                          "search.depth_range=[-3.0, 3.0]", "observer.roi_size=5",
                          "observer.volume_roi_size=3", "observer.internal_noise=0.2",
                          'observer.list=["hotelling:stereo", "hotelling:left", "cho:stereo", '
                          '"hotelling:volume"]',
                          "study.images_per_class=500", "sweep.display.crosstalk=[0, 0.2]"]
SEARCH = [a for kv in SEARCH_KEYS for a in ("--set", kv)]
TIMINGS = ("seconds", "threads", "ranks", "peak_memory_bytes", "saved_at")
MPI = [MPIRUN, "--allow-run-as-root", "--oversubscribe"]
# Containers may forbid the cross-memory attach of Open MPI's shared-memory transport.
ENV = dict(os.environ, OMPI_MCA_btl_vader_single_copy_mechanism="none")


def fresh(name):
    path = os.path.join(TMP, name)
    shutil.rmtree(path, ignore_errors=True)
    return path


def no_report(args):
    """`run` and `merge` without the HTML report: the figures are drawn from the study's files,
    which these cases compare byte for byte, and the report costs more than these small studies
    (case_merged_report_is_the_report_of_one_run checks a merged study's report)."""
    return args[:1] + ["--no-report"] + args[1:] if args[:1] in (["run"], ["merge"]) else args


def run(args, status=0, mpi=None, timeout=300, report=False):
    cmd = (MPI + ["-np", str(mpi)] if mpi else []) + [STEREOBS] + (args if report else
                                                                   no_report(args))
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=ENV)
    if status is not None:
        assert p.returncode == status, (cmd, p.returncode, p.stdout[-2000:], p.stderr[-3000:])
    return p


def results(directory):
    with open(os.path.join(directory, "results.json")) as f:
        return json.load(f)


def without_timings(r):
    r = dict(r)
    for k in TIMINGS:
        r.pop(k, None)
    r["points"] = [{k: v for k, v in p.items() if k != "seconds"} for p in r["points"]]
    return r


def files(directory):
    out = {}
    for root, dirs, names in os.walk(directory):
        for n in names:
            path = os.path.join(root, n)
            rel = os.path.relpath(path, directory)
            if n == ".stereobs-lock" or n == "report.html" or n == "results.json":
                continue
            with open(path, "rb") as f:
                out[rel] = f.read()
    return out


def assert_same_study(expected, got):
    a, b = results(expected), results(got)
    assert a["complete"] and b["complete"], (a["complete"], b["complete"])
    assert without_timings(a) == without_timings(b), "results.json of %s differs" % got
    fa, fb = files(expected), files(got)
    assert sorted(fa) == sorted(fb), sorted(set(fa) ^ set(fb))
    differ = [k for k in fa if fa[k] != fb[k]]
    assert not differ, "%s: files differ from one run's: %s" % (got, differ[:5])
    assert not os.path.exists(os.path.join(got, ".checkpoint")), "checkpoints left in " + got


# The uninterrupted runs the cases compare with, beside the cases' own directories: made once
# for all of them (ctest's fixture cli.cluster.references makes them before any case starts).
REFERENCES = os.path.join(os.path.dirname(os.path.abspath(TMP)), "cluster-references")


def reference(args=STUDY, name="reference"):
    """The single-process, uninterrupted run everything else must equal (made once per build of
    stereobs and version of the report script: a rebuilt program makes its own). A lock keeps
    two cases started by hand at once from making the same one together."""
    os.makedirs(REFERENCES, exist_ok=True)
    out = os.path.join(REFERENCES, name)
    marker = os.path.join(REFERENCES, name + ".args")
    # The report's figures come from scripts/report.py: a changed script makes its own too.
    report = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts",
                          "report.py")
    made_by = (repr(args) + " " + str(os.stat(STEREOBS).st_mtime_ns) + " " +
               str(os.stat(report).st_mtime_ns))
    with open(os.path.join(REFERENCES, name + ".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if os.path.exists(marker) and open(marker).read() == made_by:
            return out
        if os.path.exists(marker):
            os.remove(marker)
        shutil.rmtree(out, ignore_errors=True)
        run(["run", "--out", out, "--threads", "2"] + args)
        with open(marker, "w") as f:
            f.write(made_by)
    return out


def case_references():
    """The references the other cases share: made here once, before any of them starts."""
    for args, name in ((STUDY, "reference"), (LONG, "reference-long"),
                       (EST, "reference-estimation")):
        print(name, reference(args, name))


def case_mpi_is_identical_on_any_ranks_and_threads():
    ref = reference()
    for ranks, threads in ((1, 2), (2, 1), (3, 1), (2, 2)):
        out = fresh("mpi-%d-%d" % (ranks, threads))
        p = run(["run", "--out", out, "--threads", str(threads)] + STUDY, mpi=ranks)
        r = results(out)
        assert r["ranks"] == ranks and r["threads"] == threads, (r["ranks"], r["threads"])
        assert_same_study(ref, out)
        if ranks > 1:
            sent = [l for l in p.stdout.splitlines() if l.startswith("bytes sent per rank")]
            counts = sent[0].split(":")[1].split("(")[0].split() if sent else []
            assert len(counts) == ranks and all(int(c) > 0 for c in counts), sent
        # Rank 0 alone writes and reports: one table per point, not one per rank.
        assert p.stdout.count("\nhotelling:stereo ") == 2, p.stdout
        print("%d ranks x %d threads: identical" % (ranks, threads))


def case_mpi_rank_error_ends_the_job_with_its_message():
    # Rank 1 runs where the background file is missing: its error ends every rank.
    a, b = fresh("wdir-a"), fresh("wdir-b")
    os.makedirs(a)
    os.makedirs(b)
    shutil.copy(os.path.join(reference(), "points", "000", "mean_signal.npy"), a)
    vol = os.path.join(a, "vol.raw")
    with open(vol, "wb") as f:
        f.write(bytes(range(256)) * 128)  # 32^3 voxels
    args = STUDY + ["--set", "background.type=file", "--set", "background.file.path=vol.raw",
                    "--set", "background.file.raw_shape=[32, 32, 32]",
                    "--set", "imaging.noise_stddev=20"]
    cmd = MPI + ["-np", "1", "-wdir", a, STEREOBS, "run", "--no-report", "--out", "o"] + args + \
        [":", "-np", "1", "-wdir", b, STEREOBS, "run", "--no-report", "--out", "o"] + args
    t = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=ENV)
    assert p.returncode != 0, p.stdout
    assert "rank 1:" in p.stderr and "no such file" in p.stderr, p.stderr
    assert time.time() - t < 60
    assert not os.path.exists(os.path.join(a, "o", "results.json")), "a failed job wrote results"


def case_mpi_killed_rank_ends_the_job_and_the_study_resumes():
    ref = reference(LONG, "reference-long")
    out = fresh("mpi-killed")
    cmd = MPI + ["-np", "2", STEREOBS, "run", "--no-report", "--out", out, "--threads", "1",
                 "--checkpoint-every", "0.2"] + LONG
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=ENV)
    deadline = time.time() + 60
    while not os.path.exists(os.path.join(out, ".checkpoint")) and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)
    ranks = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True,
                           text=True).stdout.split()
    assert len(ranks) == 2, ranks
    os.kill(int(ranks[-1]), signal.SIGKILL)
    t = time.time()
    _, err = proc.communicate(timeout=120)
    assert proc.returncode != 0
    assert time.time() - t < 60, "the job hung after a rank died"
    r = results(out)
    assert not r["complete"]
    assert os.listdir(os.path.join(out, ".checkpoint")), "nothing checkpointed"
    run(["run", "--resume", out, "--threads", "2"])
    assert_same_study(ref, out)


def case_mpi_stop_and_resume_on_other_ranks():
    ref = reference(LONG, "reference-long")
    out = fresh("mpi-stopped")
    cmd = MPI + ["-np", "2", STEREOBS, "run", "--no-report", "--out", out, "--threads", "1"] + LONG
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=ENV)
    wait_for_points(out, 1, proc)
    time.sleep(0.3)  # into the second point
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode != 0, err
    r = results(out)
    assert not r["complete"] and r["stopped"] == "SIGTERM", r.get("stopped")
    assert r["finished_points"] in ([0], [0, 1]), r["finished_points"]
    run(["run", "--resume", out, "--threads", "1"], mpi=3)
    assert_same_study(ref, out)


def wait_for_points(directory, n, proc, limit=120):
    """Waits until results.json lists n finished points (the run still going)."""
    deadline = time.time() + limit
    while time.time() < deadline:
        assert proc.poll() is None, "the run ended early: %s" % (proc.communicate(),)
        try:
            if len(results(directory)["finished_points"]) >= n:
                return
        except (FileNotFoundError, json.JSONDecodeError, KeyError):
            pass
        time.sleep(0.02)
    raise AssertionError("no %d finished points after %d s" % (n, limit))


def stop_and_resume(out, args, every, wait_for, then):
    """Runs the study into `out` checkpointing every `every` s, stops it with SIGTERM `then` s
    after `wait_for` appears there, and resumes it (unless it finished first)."""
    proc = subprocess.Popen([STEREOBS, "run", "--no-report", "--out", out, "--threads", "2",
                             "--checkpoint-every", str(every)] + args,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while not os.path.exists(os.path.join(out, wait_for)) and time.time() < deadline:
        time.sleep(0.01)
    time.sleep(then)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    if proc.returncode == 0:
        print("finished before the signal")
    else:
        assert proc.returncode == 128 + signal.SIGTERM, (proc.returncode, err)
        assert os.path.isdir(os.path.join(out, ".checkpoint")), err
        run(["run", "--resume", out])


def shard_dirs(prefix, n):
    return [fresh("%s-%d" % (prefix, k)) for k in range(1, n + 1)]


def case_shards_by_points_merge_to_one_run():
    ref = reference(LONG, "reference-long")
    dirs = shard_dirs("points", 3)
    for k, d in enumerate(dirs, 1):
        run(["run", "--shard", "%d/3" % k, "--out", d] + LONG)
    out = fresh("merged-points")
    # Any order on the command line.
    run(["merge", out] + dirs[::-1])
    assert_same_study(ref, out)


def case_merged_report_is_the_report_of_one_run():
    """merge draws the report as run does: the same figures, byte for byte, as the report of
    the uninterrupted run."""
    ref = fresh("reference-with-report")
    shutil.copytree(reference(), ref)
    run(["report", ref])
    dirs = shard_dirs("report-points", 2)
    for k, d in enumerate(dirs, 1):
        run(["run", "--shard", "%d/2" % k, "--out", d] + STUDY)
    out = fresh("merged-with-report")
    p = run(["merge", out] + dirs, report=True)
    assert "report: " in p.stdout, p.stdout
    assert os.path.getsize(os.path.join(out, "report.html")) > 1000
    assert any(n.endswith(".png") for n in os.listdir(os.path.join(out, "figures")))
    assert_same_study(ref, out)


def case_shards_by_images_merge_to_one_run():
    ref = reference()
    train = shard_dirs("train", 3)
    for k, d in enumerate(train, 1):
        run(["run", "--shard", "%d/3" % k, "--pass", "train", "--out", d] + STUDY)
    test = shard_dirs("test", 3)
    for k, d in enumerate(test, 1):
        run(["run", "--shard", "%d/3" % k, "--pass", "test", "--training"] + train +
            ["--out", d] + STUDY)
    out = fresh("merged-images")
    run(["merge", out] + test)
    assert_same_study(ref, out)


def case_bad_shard_sets_are_refused():
    dirs = shard_dirs("bad", 2)
    for k, d in enumerate(dirs, 1):
        run(["run", "--shard", "%d/2" % k, "--out", d] + FEW)
    out = fresh("bad-merge")

    def refused(args, pattern):
        p = run(args, status=1)
        assert pattern in p.stderr, (pattern, p.stderr)
        assert not os.path.exists(os.path.join(out, "results.json"))

    refused(["merge", out, dirs[0]], "shard(s) 2 missing")
    refused(["merge", out, dirs[0], dirs[0]], "given more than once")
    other = fresh("bad-other")
    run(["run", "--shard", "2/2", "--out", other] + FEW + ["--set", "study.seed=7"])
    refused(["merge", out, dirs[0], other], "ran another configuration")
    three = fresh("bad-three")
    run(["run", "--shard", "2/3", "--out", three] + FEW)
    refused(["merge", out, dirs[0], three], "does not belong with")
    train = fresh("bad-train")
    run(["run", "--shard", "1/1", "--pass", "train", "--out", train] + FEW)
    refused(["merge", out, train], "is not one of the shards to merge")
    refused(["run", "--shard", "1/2", "--pass", "test", "--training", dirs[0], dirs[1],
             "--out", fresh("bad-test")] + FEW, "is not one of the shards of the pass before")
    refused(["merge", out, fresh("bad-empty")], "is not a directory")
    # Another version, and a shard that was stopped.
    old = fresh("bad-old")
    shutil.copytree(dirs[1], old)
    manifest = os.path.join(old, "shard.json")
    m = json.load(open(manifest))
    version = m["software"]["version"]
    m["software"]["version"] = "0.0.1"
    json.dump(m, open(manifest, "w"))
    refused(["merge", out, dirs[0], old], "was made by stereobs 0.0.1")
    m["software"]["version"] = version
    m["complete"] = False
    json.dump(m, open(manifest, "w"))
    refused(["merge", out, dirs[0], old], "is incomplete")
    # A damaged point file is an error naming it, not a wrong result.
    bad = fresh("bad-damaged")
    shutil.copytree(dirs[1], bad)
    state = os.path.join(bad, "point-001.partial")
    with open(state, "r+b") as f:
        f.truncate(os.path.getsize(state) // 2)
    p = run(["merge", out, dirs[0], bad], status=4)
    assert "point-001.partial' is damaged" in p.stdout, p.stdout
    r = results(out)
    assert r["complete"] and r["finished_points"] == [0] and len(r["failed_points"]) == 1


def flipped_copies(directory, name, prefix, count=12):
    """Copies of shard `directory`, each with one byte of file `name` flipped, at offsets spread
    over the whole file (its seal included)."""
    size = os.path.getsize(os.path.join(directory, name))
    offsets = sorted({min(size - 1, size * i // (count - 1)) for i in range(count)} | {size - 20})
    for n, at in enumerate(offsets):
        copy = fresh("%s-%d" % (prefix, n))
        shutil.copytree(directory, copy)
        with open(os.path.join(copy, name), "r+b") as f:
            f.seek(at)
            byte = f.read(1)
            f.seek(at)
            f.write(bytes([byte[0] ^ 0x04]))
        yield at, copy


def case_damaged_shard_files_are_refused():
    # One flipped byte anywhere in a shard's point file (state or training moments) is an error
    # naming the file: the point fails, never merges to another result.
    dirs = shard_dirs("dmg", 2)
    for k, d in enumerate(dirs, 1):
        run(["run", "--shard", "%d/2" % k, "--out", d] + FEW)
    out = fresh("dmg-merge")
    for at, copy in flipped_copies(dirs[1], "point-001.partial", "dmg-state"):
        p = run(["merge", "--force", out, dirs[0], copy], status=4)
        assert "point-001.partial' is damaged" in p.stdout, (at, p.stdout[-2000:])
        r = results(out)
        assert r["finished_points"] == [0] and len(r["failed_points"]) == 1, (at, r["failed_points"])
    # The training shards of the study's first point alone: the test shard then has no other
    # point to run once it finds the damage (the merge above shows the others going on).
    one = FEW[:-2]
    train = shard_dirs("dmg-train", 2)
    for k, d in enumerate(train, 1):
        run(["run", "--shard", "%d/2" % k, "--pass", "train", "--out", d] + one)
    for at, copy in flipped_copies(train[1], "point-000.partial", "dmg-train-copy"):
        # The test shard records the point as failed, with the file named (docs/cluster.md).
        test = fresh("dmg-test")
        run(["run", "--shard", "1/2", "--pass", "test", "--training", train[0], copy,
             "--out", test] + one)
        m = json.load(open(os.path.join(test, "shard.json")))
        assert [f["index"] for f in m["failed_points"]] == [0], (at, m["failed_points"])
        assert "point-000.partial' is damaged" in m["failed_points"][0]["error"], (at, m)
    # A damaged manifest is named, in words, with no library text or configuration dump.
    bad = fresh("dmg-manifest")
    shutil.copytree(dirs[1], bad)
    manifest = os.path.join(bad, "shard.json")
    text = open(manifest).read()
    for content, words in ((text[: len(text) // 2], "cut short or damaged near byte"),
                           ("", "it is empty or not JSON"),
                           (text.replace('"finished_points": [', '"finished_points": [0, 1, 2, ', 1),
                            "a field has the wrong type"),
                           (text.replace('"pass": "points"', '"pass": "sideways"'),
                            'pass "sideways"')):
        with open(manifest, "w") as f:
            f.write(content)
        p = run(["merge", "--force", out, dirs[0], bad], status=1)
        assert words in p.stderr, (words, p.stderr)
        assert "json.exception" not in p.stderr and "[volume]" not in p.stderr, p.stderr
        assert len(p.stderr) < 600, p.stderr
    os.remove(manifest)
    os.mkfifo(manifest)
    p = run(["merge", "--force", out, dirs[0], bad], status=1, timeout=60)
    assert "is a FIFO" in p.stderr, p.stderr


def case_estimation_shards_and_resume_as_detection_does():
    """The estimation task runs through the same study loop: shards by points and by passes
    merge to one run, and a stopped run resumes to it."""
    ref = reference(EST, "reference-estimation")
    r = results(ref)
    assert r["task"] == "estimation" and r["finished_points"] == [0, 1], r["finished_points"]
    c = r["comparisons"]
    p = [x["p_value"] for x in c["within_points"] + c["between_points"]]
    assert c["hypotheses"] == len(p) == 8, c
    # Holm's step-down, recomputed here from the raw p-values.
    order = sorted(range(len(p)), key=lambda i: p[i])
    holm, running = [0.0] * len(p), 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(p) - rank) * p[i]))
        holm[i] = running
    got = [x["p_holm"] for x in c["within_points"] + c["between_points"]]
    assert all(abs(a - b) <= 1e-12 * max(1.0, a) for a, b in zip(holm, got)), (holm, got)
    dirs = shard_dirs("est-points", 2)
    for k, d in enumerate(dirs, 1):
        run(["run", "--shard", "%d/2" % k, "--out", d] + EST)
    out = fresh("est-merged-points")
    run(["merge", out] + dirs)
    assert_same_study(ref, out)
    train = shard_dirs("est-train", 3)
    for k, d in enumerate(train, 1):
        run(["run", "--shard", "%d/3" % k, "--pass", "train", "--out", d] + EST)
    test = shard_dirs("est-test", 2)
    for k, d in enumerate(test, 1):
        run(["run", "--shard", "%d/2" % k, "--pass", "test", "--training"] + train +
            ["--out", d] + EST)
    out = fresh("est-merged-passes")
    run(["merge", out] + test)
    assert_same_study(ref, out)
    out = fresh("est-resumed")
    stop_and_resume(out, EST, 0.1, "results.json", 1.0)
    assert_same_study(ref, out)


def case_search_shards_and_resume_as_detection_does():
    """The search task's three passes (train, normalize, test) run as shards and merge to one
    run, as do shards by points, and a stopped run resumes to it; MPI ranks give it too."""
    ref = reference(SEARCH, "reference-search")
    r = results(ref)
    assert r["task"] == "search" and r["finished_points"] == [0, 1], r["finished_points"]
    for f in ("search_ratings.csv", "search_ratings.imrmc", "search_lroc.xlsx", "lroc.csv",
              "candidates.csv", "mark_errors.csv"):
        assert os.path.getsize(os.path.join(ref, "points", "000", f)) > 0, f
    dirs = shard_dirs("search-points", 2)
    for k, d in enumerate(dirs, 1):
        run(["run", "--shard", "%d/2" % k, "--out", d] + SEARCH)
    out = fresh("search-merged-points")
    run(["merge", out] + dirs)
    assert_same_study(ref, out)
    before = []
    for pass_, n in (("train", 3), ("normalize", 2), ("test", 2)):
        dirs = shard_dirs("search-" + pass_, n)
        for k, d in enumerate(dirs, 1):
            run(["run", "--shard", "%d/%d" % (k, n), "--pass", pass_] +
                (["--training"] + before if before else []) + ["--out", d] + SEARCH)
        before = dirs
    out = fresh("search-merged-passes")
    run(["merge", out] + before)
    assert_same_study(ref, out)
    out = fresh("search-resumed")
    stop_and_resume(out, SEARCH, 0.05, ".checkpoint", 0.3)
    assert_same_study(ref, out)
    if len(sys.argv) > 4 and shutil.which(MPIRUN):
        for ranks in (2,):
            out = fresh("search-mpi-%d" % ranks)
            run(["run", "--out", out, "--threads", "1"] + SEARCH, mpi=ranks)
            assert_same_study(ref, out)


def case_estimation_point_that_fails_is_recorded_and_the_others_go_on():
    # No background and no imaging noise at the first point: its images' covariance is
    # singular, which the estimation reports; the second point runs as usual.
    out = fresh("est-failed")
    p = run(["run", "--out", out] + EST[:-2] + ["--set", "background.white.stddev=0", "--set",
                                                 "sweep.imaging.noise_stddev=[0.0, 10.0]"],
            status=4)
    r = results(out)
    assert r["finished_points"] == [1] and [f["index"] for f in r["failed_points"]] == [0], r
    assert "singular" in r["failed_points"][0]["error"], r["failed_points"]
    assert "point 0 (imaging.noise_stddev = 0.0) failed" in p.stdout, p.stdout
    assert r["points"][0]["estimation"]["inputs"][0]["ml"]["n"] == 600


def case_mpi_estimation_is_identical_on_any_ranks():
    ref = reference(EST, "reference-estimation")
    for ranks, threads in ((2, 1), (3, 1)):
        out = fresh("est-mpi-%d" % ranks)
        run(["run", "--out", out, "--threads", str(threads)] + EST, mpi=ranks)
        assert results(out)["ranks"] == ranks
        assert_same_study(ref, out)
        print("estimation on %d ranks: identical" % ranks)


def case_merge_reads_no_image_data():
    """A collection study's shards merge with the collection's volumes gone."""
    volumes = fresh("merge-volumes")
    os.makedirs(volumes)
    import numpy as np
    rng = np.random.default_rng(3)
    for k in range(3):
        np.save(os.path.join(volumes, "v%d.npy" % k), rng.normal(100, 20, (40, 40, 40)))
    keys = KEYS[:-2] + ["study.images_per_class=600", "observer.list=[\"hotelling:left\", "
                        "\"cho:stereo\"]", "background.type=collection",
                        "background.collection.path=" + volumes, "sweep.display.crosstalk=[0, 0.2]"]
    args = [a for kv in keys for a in ("--set", kv)]
    ref = fresh("merge-ref")
    run(["run", "--out", ref, "--threads", "2"] + args)
    for name, passes in (("points", None), ("passes", ("train", "test"))):
        if passes is None:
            dirs = shard_dirs("nodata-" + name, 2)
            for k, d in enumerate(dirs, 1):
                run(["run", "--shard", "%d/2" % k, "--out", d] + args)
        else:
            train = shard_dirs("nodata-train", 2)
            for k, d in enumerate(train, 1):
                run(["run", "--shard", "%d/2" % k, "--pass", "train", "--out", d] + args)
            dirs = shard_dirs("nodata-test", 2)
            for k, d in enumerate(dirs, 1):
                run(["run", "--shard", "%d/2" % k, "--pass", "test", "--training"] + train +
                    ["--out", d] + args)
        hidden = volumes + ".away"
        os.rename(volumes, hidden)
        try:
            out = fresh("nodata-merged-" + name)
            run(["merge", out] + dirs)
        finally:
            os.rename(hidden, volumes)
        assert_same_study(ref, out)
        assert os.path.exists(os.path.join(out, "points", "000", "backgrounds.csv"))
        print("merged by %s without the volumes: identical" % name)
    # A background file sets the volume's size (volume.size left out): the merge takes the size
    # the shards recorded.
    volume = os.path.join(fresh("merge-file"), "b.npy")
    os.makedirs(os.path.dirname(volume))
    np.save(volume, rng.normal(100, 20, (32, 32, 32)))
    keys = [k for k in KEYS if not k.startswith("volume.size")][:-2] + [
        "study.images_per_class=600", "background.type=file", "background.file.path=" + volume,
        "imaging.noise_stddev=10",
        "observer.list=[\"hotelling:left\"]", "sweep.display.crosstalk=[0, 0.2]"]
    args = [a for kv in keys for a in ("--set", kv)]
    ref = fresh("merge-file-ref")
    run(["run", "--out", ref, "--threads", "2"] + args)
    dirs = shard_dirs("nodata-file", 2)
    for k, d in enumerate(dirs, 1):
        run(["run", "--shard", "%d/2" % k, "--out", d] + args)
    os.rename(volume, volume + ".away")
    try:
        out = fresh("nodata-merged-file")
        run(["merge", out] + dirs)
    finally:
        os.rename(volume + ".away", volume)
    assert_same_study(ref, out)
    print("merged without the background file: identical")


def case_resume_after_stops_at_several_moments():
    ref = reference(LONG, "reference-long")
    for delay in (0.3, 2.5, 4.0):
        out = fresh("resumed")
        proc = subprocess.Popen([STEREOBS, "run", "--no-report", "--out", out, "--threads", "2"] +
                                LONG,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        # The delay counts from when the run has begun (results.json written): on a loaded
        # machine, a signal during start-up would stop it before any point has begun.
        deadline = time.time() + 60
        while not os.path.exists(os.path.join(out, "results.json")) and time.time() < deadline:
            time.sleep(0.02)
        time.sleep(delay)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=120)
        if proc.returncode == 0:
            print("delay %.1f: finished before the signal" % delay)
            continue
        assert proc.returncode == 128 + signal.SIGTERM, (proc.returncode, err)
        assert "stereobs run --resume" in err, err
        done = results(out)["finished_points"]
        checkpoints = os.path.join(out, ".checkpoint")
        saved = sorted(os.listdir(checkpoints)) if os.path.isdir(checkpoints) else []
        # Stopped twice: the second resume goes on from the first's state.
        proc = subprocess.Popen([STEREOBS, "run", "--no-report", "--resume", out],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(0.8)
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=120)
        if proc.returncode != 0:
            run(["run", "--resume", out])
        assert_same_study(ref, out)
        print("delay %.1f: finished %s, checkpoints %s; resumed identically" % (delay, done, saved))
    # SIGKILL leaves the last periodic checkpoint.
    out = fresh("resumed-kill")
    proc = subprocess.Popen([STEREOBS, "run", "--no-report", "--out", out, "--checkpoint-every",
                             "0.3"] + LONG,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    time.sleep(3)
    proc.kill()
    proc.communicate()
    run(["run", "--resume", out])
    assert_same_study(ref, out)
    # What cannot be resumed says why.
    p = run(["run", "--resume", out], status=1)
    assert "already complete" in p.stderr, p.stderr
    p = run(["run", "--resume", out, "--set", "volume.size=16"], status=1)
    assert "leave out --config and --set" in p.stderr, p.stderr
    p = run(["run", "--resume", fresh("nothing")], status=1)
    assert "no study to resume" in p.stderr or "not a directory" in p.stderr, p.stderr


if __name__ == "__main__":
    globals()["case_" + CASE]()
    print("ok:", CASE)
