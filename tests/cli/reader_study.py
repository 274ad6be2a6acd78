#!/usr/bin/python3
"""reader_study.py STEREOBS SOURCE_DIR WORKDIR CASE: the reader study as readers and intruders
meet it: `stereobs reader-study serve` in Debian's headless chromium (chromium-driver and
selenium) and over raw HTTP.

session: a whole session as a reader runs it: calibration, training with feedback, every case of
  both blocks, the server killed (SIGKILL) mid-session and restarted, the page reloaded, then
  the rest; a second reader simulated by examples/reader_study/simulated_readers.py; then
  `stereobs mrmc` on the study.
modes: a screenshot of each presentation mode, pixel for pixel against the case's PNGs (the cue
  drawn where the manifest says), at device scale 1 and 2, with the eyes swapped, and 2D.
bad_requests: path traversal, bad tokens, malformed and out-of-range answers, a second answer,
  racing answers, an oversized body: each refused with a clean error, the journal holding the
  valid answers only; a journal cut mid-line loses only the unacknowledged line; a damaged one
  stops the server from starting.
two_afc: a 2AFC session in the browser (intervals in turn, feedback), then its analysis.
"""
import atexit
import http.client
import io
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.parse
import urllib.request

STEREOBS, SOURCE, WORK, CASE = sys.argv[1:5]
FAST = ["volume.size=32", "signal.depth=6", "signal.size=3", "camera.width=48",
        "camera.height=48", "camera.fov_y=30", "camera.focal_distance=96",
        "camera.eye_separation=12", "observer.roi_size=5", "observer.volume_roi_size=3",
        "study.images_per_class=200", "signal.amplitude=40",
        'observer.list=["hotelling:stereo", "hotelling:left", "cho:stereo", "cho:left"]',
        "observer.lg_width=3", "observer.channel_count=3", "observer.internal_noise=0.1"]
MODES = ["sbs", "sbs-crossed", "sbs-half", "tb", "tb-half", "rows", "columns", "anaglyph"]


def make(name, extra=(), readers="alice,bob", cases=4, training=1):
    os.makedirs(WORK, exist_ok=True)
    out = os.path.join(WORK, name)
    shutil.rmtree(out, ignore_errors=True)
    args = [STEREOBS, "reader-study", "make", "--out", out, "--crosstalk", "simulated",
            "--cases", str(cases), "--training-cases", str(training), "--readers", readers]
    args += list(extra)
    for kv in FAST:
        args += ["--set", kv]
    done = subprocess.run(args, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    with open(os.path.join(out, "study.json"), encoding="utf-8") as f:
        return out, json.load(f)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


RUNNING = []


@atexit.register
def stop_servers():
    for p in RUNNING:
        if p.poll() is None:
            p.kill()


class Server:
    def __init__(self, study_dir, port):
        self.dir, self.port = study_dir, port
        os.makedirs(WORK, exist_ok=True)
        self.proc = subprocess.Popen([STEREOBS, "reader-study", "serve", study_dir, "--port",
                                      str(port)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True)
        RUNNING.append(self.proc)
        self.links = {}
        for _ in range(50):
            line = self.proc.stdout.readline()
            if not line:
                break
            if line.startswith("reader "):
                name, link = line[len("reader "):].strip().split(": ", 1)
                self.links[name] = link
            if len(self.links) == len(readers_of(study_dir)):
                break
        assert self.links, self.proc.stderr.read()
        self.base = f"http://127.0.0.1:{port}"

    def token(self, name):
        return urllib.parse.parse_qs(urllib.parse.urlsplit(self.links[name]).query)["t"][0]

    def kill(self, sig=signal.SIGKILL):
        self.proc.send_signal(sig)
        self.proc.wait(timeout=20)
        err = self.proc.stderr.read()
        self.proc.stdout.close()
        self.proc.stderr.close()
        return err


def readers_of(study_dir):
    with open(os.path.join(study_dir, "readers.json"), encoding="utf-8") as f:
        return [r["name"] for r in json.load(f)["readers"]]


def journal(study_dir, name):
    path = os.path.join(study_dir, "journals", name + ".jsonl")
    if not os.path.exists(path):
        return []
    with open(path, "rb") as f:
        data = f.read()
    assert data == b"" or data.endswith(b"\n"), "the journal ends mid-line"
    return [json.loads(line) for line in data.decode().splitlines()]


def request(server, method, path, body=None, raw_body=None):
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=20)
    data = raw_body if raw_body is not None else (None if body is None else json.dumps(body))
    conn.request(method, path, body=data, headers={"Content-Type": "application/json"})
    r = conn.getresponse()
    payload = r.read()
    conn.close()
    return r.status, payload


def browser(scale=1):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    options = webdriver.ChromeOptions()
    options.binary_location = "/usr/bin/chromium"
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--window-size=1000,800", "--disable-background-networking",
              "--disable-component-update", "--disable-sync", "--no-first-run",
              "--disable-quic", f"--force-device-scale-factor={scale}",
              "--force-color-profile=srgb"):
        options.add_argument(a)
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)


def wait_state(driver, states, timeout=20):
    deadline = time.time() + timeout
    while time.time() < deadline:
        s = driver.execute_script("return document.body.dataset.state")
        if s in states:
            return s
        time.sleep(0.05)
    raise AssertionError(f"page state {s!r}, waiting for {states}; message: "
                         + driver.execute_script("return document.getElementById('message')"
                                                 ".textContent"))


def start_reading(driver, link, mode, swap=False):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select
    driver.get(link)
    wait_state(driver, ["calibration"])
    Select(driver.find_element(By.ID, "mode")).select_by_value(mode)
    box = driver.find_element(By.ID, "swap")
    if box.is_selected() != swap:
        box.click()
    driver.find_element(By.ID, "start").click()
    return wait_state(driver, ["reading", "finished"])


# ---- expected pixels --------------------------------------------------------------------

def gray_of(study_dir, relative):
    from PIL import Image
    img = Image.open(os.path.join(study_dir, relative))
    assert img.mode == "L", img.mode
    w, h = img.size
    return list(img.getdata()), w, h


def cue(gray, w, h, box):
    g = list(gray)
    x0, y0 = box["x0"] - 4, box["y0"] - 4
    x1, y1 = box["x0"] + box["size"] + 3, box["y0"] + box["size"] + 3
    for y in range(max(0, y0), min(h - 1, y1) + 1):
        for x in range(max(0, x0), min(w - 1, x1) + 1):
            if not (x0 + 2 <= x <= x1 - 2 and y0 + 2 <= y <= y1 - 2):
                g[x + w * y] = 255
    return g


def composed(mode, left, right, w, h, swap=False):
    """The RGB pixels each mode must put on the screen (docs/readers.md#presentation-modes)."""
    if swap:
        left, right = right, left
    W, H = (2 * w, h) if mode in ("sbs", "sbs-crossed") else (w, 2 * h) if mode == "tb" else (w, h)
    hw, hh = w // 2, h // 2
    out = []
    for y in range(H):
        for x in range(W):
            if mode == "sbs":
                v = left[x + w * y] if x < w else right[x - w + w * y]
            elif mode == "sbs-crossed":
                v = right[x + w * y] if x < w else left[x - w + w * y]
            elif mode == "sbs-half":
                v = left[2 * x + w * y] if x < hw else right[2 * (x - hw) + w * y] if x < 2 * hw else 0
            elif mode == "tb":
                v = left[x + w * y] if y < h else right[x + w * (y - h)]
            elif mode == "tb-half":
                v = left[x + w * 2 * y] if y < hh else right[x + w * 2 * (y - hh)] if y < 2 * hh else 0
            elif mode == "rows":
                v = (left if y % 2 == 0 else right)[x + w * y]
            elif mode == "columns":
                v = (left if x % 2 == 0 else right)[x + w * y]
            elif mode == "anaglyph":
                out.append((left[x + w * y], right[x + w * y], right[x + w * y]))
                continue
            else:
                v = left[x + w * y]
            out.append((v, v, v))
    return out, W, H


def screen_pixels(driver, scale):
    """The canvas's pixels as the screen shows them, in device pixels."""
    from PIL import Image
    shot = Image.open(io.BytesIO(driver.get_screenshot_as_png())).convert("RGB")
    r = driver.execute_script(
        "const r = document.getElementById('view').getBoundingClientRect();"
        "return [r.left, r.top, r.width, r.height];")
    x0, y0 = round(r[0] * scale), round(r[1] * scale)
    W, H = round(r[2] * scale), round(r[3] * scale)
    assert abs(r[0] * scale - x0) < 1e-6 and abs(r[1] * scale - y0) < 1e-6, (r, scale)
    return list(shot.crop((x0, y0, x0 + W, y0 + H)).getdata()), W, H, (x0, y0)


def expect_mode(driver, study_dir, study, mode, scale=1, swap=False):
    item = driver.execute_script("return document.body.dataset.item")
    modality = driver.execute_script("return document.body.dataset.modality")
    case = next(c for c in study["cases"] + study["training"] if c["id"] == item)
    left, w, h = gray_of(study_dir, case["images"][0])
    right, _, _ = gray_of(study_dir, case["images"][1])
    boxes = study["cue_boxes"]
    if modality == "stereo":
        left, right = cue(left, w, h, boxes["left"]), cue(right, w, h, boxes["right"])
    else:
        one = left if modality == "left" else right
        left = right = cue(one, w, h, boxes[modality])
    want, W, H = composed(mode, left, right, w, h, swap)
    got, gW, gH, origin = screen_pixels(driver, scale)
    assert (gW, gH) == (W, H), f"{mode}: the canvas is {gW}x{gH} device pixels, not {W}x{H}"
    bad = [i for i in range(len(want)) if got[i] != want[i]]
    assert not bad, (f"{mode} (scale {scale}, swap {swap}): {len(bad)} of {len(want)} pixels "
                     f"differ; first at {bad[0] % W},{bad[0] // W}: {got[bad[0]]} vs "
                     f"{want[bad[0]]}")
    if mode == "rows":
        # The canvas's first row is an even device row, and it holds the left image.
        assert origin[1] % 2 == 0, origin
    return len(want)


# ---- cases ------------------------------------------------------------------------------

def simulate(server, name):
    """The reader `name` simulated through the server's API (the documented example), then the
    server stopped as a user stops it."""
    done = subprocess.run(["/usr/bin/python3",
                           os.path.join(SOURCE, "examples/reader_study/simulated_readers.py"),
                           server.links[name]], capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    server.kill(signal.SIGINT)


def analyse(study_dir, name):
    out = os.path.join(WORK, name)
    done = subprocess.run([STEREOBS, "mrmc", study_dir, "--out", out, "--force"],
                          capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    with open(os.path.join(out, "mrmc.json"), encoding="utf-8") as f:
        return json.load(f), out


def answer_in_page(driver, k):
    from selenium.webdriver.common.by import By
    state = wait_state(driver, ["reading", "feedback", "finished", "offline"])
    if state == "feedback":
        text = driver.find_element(By.ID, "feedback-text").text
        assert "signal was" in text.lower(), text
        driver.find_element(By.ID, "continue").click()
        state = wait_state(driver, ["reading", "finished"])
    if state != "reading":
        return state, None
    item = driver.execute_script("return document.body.dataset.item")
    driver.find_element(By.CSS_SELECTOR, f"button.rating[data-rating='{1 + k % 5}']").click()
    return "answered", item


def case_session():
    study_dir, study = make("session")
    port = free_port()
    server = Server(study_dir, port)
    driver = browser()
    answered = []
    try:
        # Calibration first: the pattern and the ramp are drawn, in the mode chosen.
        assert start_reading(driver, server.links["alice"], "rows") == "reading"
        total = 2 + 2 * len(study["cases"])
        k = 0
        while len(answered) < 7:
            state, item = answer_in_page(driver, k)
            assert state == "answered", state
            answered.append(item)
            k += 1
        wait_state(driver, ["reading", "feedback"])
        # Every acknowledged answer is on disk when the server dies.
        time.sleep(0.3)
        server.kill(signal.SIGKILL)
        assert [a["item"] for a in journal(study_dir, "alice")] == answered
        state, _ = answer_in_page(driver, k)  # the click fails: nothing recorded, said so
        wait_state(driver, ["offline", "reading"])
        msg = driver.execute_script("return document.getElementById('message').textContent")
        assert "not recorded" in msg or "Cannot reach" in msg, msg
        assert len(journal(study_dir, "alice")) == 7
        server = Server(study_dir, port)
        # Reloaded: calibration again (the mode remembered), then the next unanswered case.
        driver.get(server.links["alice"])
        wait_state(driver, ["calibration"])
        mode = driver.execute_script("return document.getElementById('mode').value")
        assert mode == "rows", mode
        from selenium.webdriver.common.by import By
        driver.find_element(By.ID, "start").click()
        wait_state(driver, ["reading", "feedback"])
        with urllib.request.urlopen(f"{server.base}/api/state?t={server.token('alice')}") as r:
            expected_next = json.load(r)["next"]["item"]
        assert driver.execute_script("return document.body.dataset.item") == expected_next
        while True:
            state, item = answer_in_page(driver, k)
            if state == "finished":
                break
            assert state == "answered", state
            answered.append(item)
            k += 1
        lines = journal(study_dir, "alice")
        assert len(lines) == total, (len(lines), total)
        keys = [(a["phase"], a["modality"], a["item"]) for a in lines]
        assert len(set(keys)) == total, "an answer was recorded twice"
        assert all(a["mode"] == "rows" and a["response_ms"] >= 0 for a in lines)
        assert {a["modality"] for a in lines} == {"stereo", "left"}
    finally:
        driver.quit()
    # The second reader, simulated through the same API (the documented example).
    simulate(server, "bob")
    assert len(journal(study_dir, "bob")) == 2 + 2 * len(study["cases"])
    a, out = analyse(study_dir, "session-analysis")
    assert a["readers"] == ["alice", "bob"], a["readers"]
    assert "readers_mrmc" in a and a["readers_mrmc"]["modalities"][0]["modality"] == "stereo"
    models = {e["reader"] for e in a["figures"] if e["model"]}
    assert models == {"hotelling", "cho"}, models
    assert len(a["efficiency"]) == 2 * 2 * 2  # readers x models x modalities
    assert {c["observer"] for c in a["calibration"]} == {"cho:stereo", "cho:left"}
    assert os.path.getsize(os.path.join(out, "report.html")) > 1000
    print("session: 2 readers,", len(lines), "answers each; killed and resumed after 7")


def case_modes():
    study_dir, study = make("modes", readers="viewer,second")
    server = Server(study_dir, free_port())
    checked = 0
    try:
        driver = browser(1)
        try:
            for mode in MODES:
                assert start_reading(driver, server.links["viewer"], mode) == "reading"
                checked += expect_mode(driver, study_dir, study, mode)
                shot = os.path.join(WORK, f"reader_mode_{mode}.png")
                driver.get_screenshot_as_file(shot)
            assert start_reading(driver, server.links["viewer"], "rows", swap=True) == "reading"
            checked += expect_mode(driver, study_dir, study, "rows", swap=True)
            # The second reader reads the left block first: 2D shows that eye alone.
            assert start_reading(driver, server.links["second"], "2d") == "reading"
            assert driver.execute_script("return document.body.dataset.modality") == "left"
            checked += expect_mode(driver, study_dir, study, "2d")
        finally:
            driver.quit()
        driver = browser(2)
        try:
            for mode in ("rows", "columns", "sbs"):
                assert start_reading(driver, server.links["viewer"], mode) == "reading"
                checked += expect_mode(driver, study_dir, study, mode, scale=2)
        finally:
            driver.quit()
    finally:
        server.kill(signal.SIGTERM)
    assert journal(study_dir, "viewer") == [], "looking is not answering"
    print(f"modes: {len(MODES) + 5} screenshots, {checked} pixels equal")


def case_bad_requests():
    study_dir, study = make("bad", readers="alice,bob")
    port = free_port()
    server = Server(study_dir, port)
    t, other = server.token("alice"), server.token("bob")
    with open(os.path.join(study_dir, "truth.json"), encoding="utf-8") as f:
        secret = f.read()
    first = study["cases"][0]["id"]
    try:
        # Nothing outside the page and the listed images is ever sent.
        for path in ["/../truth.json", "/%2e%2e/truth.json", "/truth.json", "/study.json",
                     "/readers.json", "/journals/alice.jsonl", "/cases/" + first + "-left.png",
                     "//etc/passwd", "/app.js/../../truth.json", "/.%2e/.%2e/etc/passwd",
                     f"/api/image?t={t}&case=../truth.json&eye=left",
                     f"/api/image?t={t}&case={first}&eye=../../truth",
                     f"/api/image?t={t}&case=%00&eye=left",
                     f"/api/image?t={t}&case=/etc/passwd&eye=left"]:
            status, body = request(server, "GET", path)
            assert status in (400, 403, 404), (path, status)
            assert b"signal_interval" not in body and t.encode() not in body, path
            assert b"root:" not in body and secret.encode()[:40] not in body, path
        # Bad tokens: every API call refused, the page says the link is wrong.
        for token in ["", "0" * 32, t[:-1] + ("0" if t[-1] != "0" else "1"), t.upper(),
                      "x" * 5000, "../" + t, t + "&t=" + t]:
            for path in ["/api/state", "/api/study", f"/api/image?case={first}&eye=left"]:
                sep = "&" if "?" in path else "?"
                status, _ = request(server, "GET", path + sep + "t=" + urllib.parse.quote(token))
                assert status == 403, (token[:40], path, status)
            status, body = request(server, "GET", "/?t=" + urllib.parse.quote(token))
            assert status == 403 and b"no valid reader token" in body
        status, _ = request(server, "POST", "/api/answer?t=" + "0" * 32, body={})
        assert status == 403
        # Malformed and out-of-range answers: clean errors, nothing recorded.
        with urllib.request.urlopen(f"{server.base}/api/state?t={t}") as r:
            nxt = json.load(r)["next"]
        good = {"phase": nxt["phase"], "modality": nxt["modality"], "item": nxt["item"],
                "rating": 3, "response_ms": 1200, "mode": "rows"}
        bad = [(None, "{not json", 400), (None, "[]", 400), (None, "", 400),
               ({k: v for k, v in good.items() if k != "rating"}, None, 400),
               (dict(good, rating="3"), None, 400), (dict(good, rating=0), None, 422),
               (dict(good, rating=6), None, 422), (dict(good, rating=2.5), None, 422),
               (dict(good, rating=1e308), None, 422), (None, json.dumps(good).replace("3,", "NaN,"), 400),
               (dict(good, item="zzz"), None, 404), (dict(good, item="../" + first), None, 404),
               (dict(good, response_ms=-5), None, 422), (dict(good, response_ms=1.5), None, 422),
               (dict(good, mode="hologram"), None, 422), (dict(good, phase="warmup"), None, 400),
               (dict(good, modality="right"), None, 409),
               (None, json.dumps(dict(good, pad="x" * 70000)), 413)]
        for body, raw, want in bad:
            status, payload = request(server, "POST", f"/api/answer?t={t}", body=body, raw_body=raw)
            assert status == want, (body or raw[:60], status, payload[:200])
            assert json.loads(payload)["error"], payload
        assert journal(study_dir, "alice") == []
        # Bob's token answers for bob only.
        status, _ = request(server, "POST", f"/api/answer?t={other}", body=good)
        assert status in (200, 409)
        bob_lines = len(journal(study_dir, "bob"))
        # Racing: the same answer eight times at once, recorded once.
        results = []
        def post():
            results.append(request(server, "POST", f"/api/answer?t={t}", body=good)[0])
        threads = [threading.Thread(target=post) for _ in range(8)]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
        assert sorted(results) == [200] + [409] * 7, results
        status, payload = request(server, "POST", f"/api/answer?t={t}", body=good)
        assert status == 409 and b"already answered" in payload, payload
        assert len(journal(study_dir, "alice")) == 1
        with urllib.request.urlopen(f"{server.base}/api/state?t={t}") as r:
            nxt = json.load(r)["next"]
        second = dict(good, phase=nxt["phase"], modality=nxt["modality"], item=nxt["item"])
        assert request(server, "POST", f"/api/answer?t={t}", body=second)[0] == 200
    finally:
        server.kill(signal.SIGKILL)
    # A journal cut mid-line (the server died writing it): only that line is lost.
    path = os.path.join(study_dir, "journals", "alice.jsonl")
    with open(path, "ab") as f:
        f.write(b'{"reader":"alice","phase":"test","moda')
    server = Server(study_dir, port)
    try:
        with urllib.request.urlopen(f"{server.base}/api/state?t={t}") as r:
            state = json.load(r)
        assert state["answered"] == 2, state
        nxt = state["next"]
        third = dict(good, phase=nxt["phase"], modality=nxt["modality"], item=nxt["item"])
        assert request(server, "POST", f"/api/answer?t={t}", body=third)[0] == 200
    finally:
        err = server.kill(signal.SIGTERM)
    assert "cut before its end" in err, err
    assert len(journal(study_dir, "alice")) == 3
    assert len(journal(study_dir, "bob")) == bob_lines
    # A damaged line in the middle: the server refuses to start, naming the line.
    with open(path, encoding="utf-8") as f:
        lines = f.read().splitlines()
    lines[1] = lines[1][:20] + "#" + lines[1][21:]
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    done = subprocess.run([STEREOBS, "reader-study", "serve", study_dir, "--port", str(port)],
                          capture_output=True, text=True, timeout=30, check=False)
    assert done.returncode == 1 and "line 2" in done.stderr, (done.returncode, done.stderr)
    print("bad_requests: every request refused cleanly; journals hold the valid answers only")


def case_two_afc():
    from selenium.webdriver.common.by import By
    study_dir, study = make("afc", extra=["--task", "2afc"], readers="alice,bob")
    server = Server(study_dir, free_port())
    driver = browser()
    try:
        assert start_reading(driver, server.links["alice"], "anaglyph") == "reading"
        n = 0
        while True:
            state = wait_state(driver, ["reading", "feedback", "finished"])
            if state == "finished":
                break
            if state == "feedback":
                assert "interval" in driver.find_element(By.ID, "feedback-text").text
                driver.find_element(By.ID, "continue").click()
                wait_state(driver, ["reading", "finished"])
                continue
            # The choice waits for the second interval.
            choices = driver.find_elements(By.CSS_SELECTOR, "button.choice")
            assert all(not c.is_enabled() for c in choices)
            driver.find_element(By.ID, "next-interval").click()
            deadline = time.time() + 10
            while driver.execute_script("return document.body.dataset.interval") != "2":
                assert time.time() < deadline
                time.sleep(0.05)
            choices[n % 2].click()
            n += 1
            wait_state(driver, ["reading", "feedback", "finished", "sending"])
    finally:
        driver.quit()
    simulate(server, "bob")
    assert len(journal(study_dir, "alice")) == len(study["trials"]) * 2 + len(study["training_trials"])
    a, _ = analyse(study_dir, "afc-analysis")
    assert a["task"] == "2afc"
    alice = [e for e in a["figures"] if e["reader"] == "alice"]
    assert len(alice) == 2 and all(e["trials"] == len(study["trials"]) for e in alice)
    assert all(0 <= e["ci"][0] <= e["pc"] <= e["ci"][1] <= 1 for e in alice)
    print("two_afc:", n, "trials answered in the browser")


def case_from_finished_study():
    study = os.path.join(WORK, "finished")
    shutil.rmtree(study, ignore_errors=True)
    args = [STEREOBS, "run", "--no-report", "--out", study]
    for kv in FAST:
        args += ["--set", kv]
    done = subprocess.run(args, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    out = os.path.join(WORK, "from_finished")
    make = [STEREOBS, "reader-study", "make", "--from", study, "--out", out, "--force",
            "--crosstalk", "none", "--cases", "4"]
    done = subprocess.run(make, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    with open(os.path.join(out, "study.json"), encoding="utf-8") as f:
        assert json.load(f)["from_study"] == study
    # A finished study whose statistics this run does not reproduce: refused, nothing written.
    csv = os.path.join(study, "points", "000", "test_statistics.csv")
    with open(csv, encoding="utf-8") as f:
        lines = f.read().splitlines()
    row = next(i for i, l in enumerate(lines) if l.startswith("present_"))
    cells = lines[row].split(",")
    cells[2] = repr(float(cells[2]) * (1 + 1e-15) + 1e-12)
    lines[row] = ",".join(cells)
    with open(csv, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    shutil.rmtree(out)
    done = subprocess.run(make, capture_output=True, text=True, check=False)
    assert done.returncode == 1 and "another build or configuration" in done.stderr, done.stderr
    assert not os.path.exists(os.path.join(out, "study.json"))
    print("from_finished_study: the same statistics bit for bit; a changed one refused")


def case_time_limit():
    study_dir, study = make("limit", extra=["--time-limit", "0.5", "--scale", "0-100"],
                            readers="alice")
    server = Server(study_dir, free_port())
    driver = browser()
    try:
        from selenium.webdriver.common.by import By
        assert start_reading(driver, server.links["alice"], "sbs") == "reading"
        shown = screen_pixels(driver, 1)[0]
        assert any(p != (0, 0, 0) for p in shown), "the case is not shown"
        deadline = time.time() + 10
        while driver.execute_script("return document.body.dataset.timedOut") != "1":
            assert time.time() < deadline, "the time limit never hid the case"
            time.sleep(0.05)
        assert all(p == (0, 0, 0) for p in screen_pixels(driver, 1)[0]), "the case is still shown"
        # The reader still answers, on the slider.
        slider = driver.find_element(By.ID, "slider")
        driver.execute_script("arguments[0].value = '73'; arguments[0].oninput()", slider)
        driver.find_element(By.ID, "submit-rating").click()
        wait_state(driver, ["feedback"])
    finally:
        driver.quit()
        server.kill(signal.SIGTERM)
    lines = journal(study_dir, "alice")
    assert len(lines) == 1 and lines[0]["rating"] == 73 and lines[0]["response_ms"] >= 500, lines
    print("time_limit: the case hidden after 0.5 s, the answer recorded at",
          lines[0]["response_ms"], "ms")


{"session": case_session, "time_limit": case_time_limit, "modes": case_modes, "bad_requests": case_bad_requests,
 "two_afc": case_two_afc, "from_finished_study": case_from_finished_study}[CASE]()
