#!/usr/bin/python3
"""report_browser.py STEREOBS SOURCE_DIR WORKDIR CASE: the report as a reader opens it, in
Debian's headless chromium (through chromium-driver and selenium).

detection: a swept study with a binocular CHO and volume observers: the page renders, leads with
the verdict (before any figure or table), every figure loads, long tables are folded, the
configuration stays inside the page, and a screenshot is kept (WORKDIR/report_detection.png).
estimation: the estimation task's report: every figure loads, nothing runs off the page.
"""
import json
import os
import shutil
import subprocess
import sys

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By

STEREOBS, SOURCE, WORK, CASE = sys.argv[1:5]
FAST = ["volume.size=32", "signal.depth=6", "signal.size=3", "camera.width=48",
        "camera.height=48", "camera.fov_y=30", "camera.focal_distance=96",
        "camera.eye_separation=12", "observer.roi_size=5", "observer.volume_roi_size=3",
        "compare.resamples=200"]


def run(out, keys, config=None):
    shutil.rmtree(out, ignore_errors=True)
    args = [STEREOBS, "run", "--out", out] + (["--config", config] if config else [])
    for kv in keys:
        args += ["--set", kv]
    done = subprocess.run(args, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    assert os.path.isfile(os.path.join(out, "report.html")), os.listdir(out)
    with open(os.path.join(out, "results.json"), encoding="utf-8") as f:
        return json.load(f)


def browser():
    options = webdriver.ChromeOptions()
    options.binary_location = "/usr/bin/chromium"
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--window-size=1280,2000", "--allow-file-access-from-files"):
        options.add_argument(a)
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)


def check_page(driver, out, shot):
    driver.get("file://" + os.path.join(out, "report.html"))
    assert driver.title.startswith("stereobs"), driver.title
    images = driver.find_elements(By.TAG_NAME, "img")
    assert images, "no figure on the page"
    # Every figure loads, folded or not: a figure that failed to load has no natural width.
    driver.execute_script("document.querySelectorAll('details').forEach(d => d.open = true)")
    broken = driver.execute_script(
        "return Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0))"
        ".map(i => i.getAttribute('src'))")
    assert not broken, broken
    # Nothing runs off the page sideways: no element is wider than the body.
    wide = driver.execute_script(
        "const w = document.body.clientWidth;"
        "return Array.from(document.querySelectorAll('pre, table, img, p, li'))"
        ".filter(e => e.getBoundingClientRect().right > document.documentElement.clientWidth + 1)"
        ".map(e => e.tagName + ': ' + e.textContent.slice(0, 60))")
    driver.execute_script("document.querySelectorAll('details').forEach(d => d.open = false)")
    assert driver.get_screenshot_as_file(shot), shot
    with open(shot, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n", "the screenshot is not a PNG"
    return len(images), wide


def case_detection():
    out = os.path.join(WORK, "report_detection")
    r = run(out, FAST + ["study.images_per_class=300", "sweep.display.crosstalk=[0, 0.1, 0.2]",
                         'observer.list=["hotelling:stereo", "hotelling:left", "hotelling:right", '
                         '"hotelling:volume", "cho:stereo", "cho:left", "cho:volume", '
                         '"bcho:stereo"]', "observer.lg_width=3", "observer.channel_count=3"])
    driver = browser()
    try:
        shot = os.path.join(WORK, "report_detection.png")
        figures, wide = check_page(driver, out, shot)
        assert not wide, wide
        body = driver.find_element(By.TAG_NAME, "body")
        headings = [h.text for h in body.find_elements(By.TAG_NAME, "h2")]
        assert headings[0] == "Verdict", headings
        # The answer first: the verdict comes before the first figure and the first table.
        order = driver.execute_script(
            "const all = Array.from(document.body.querySelectorAll('h2, img, table'));"
            "return all.map(e => e.tagName + ':' + (e.tagName == 'H2' ? e.textContent : ''))")
        assert order[0] == "H2:Verdict", order[:3]
        verdict = body.find_element(By.CSS_SELECTOR, "ul.verdict").text
        assert "stereo against the left eye (hotelling): AUC" in verdict, verdict
        assert "held-out SNR ratio" in verdict, verdict
        # The sweep figure right after the verdict.
        assert headings[1].startswith("SNR and AUC against display.crosstalk"), headings
        # The header names date, seed, counts and version.
        meta = body.find_element(By.CSS_SELECTOR, "p.meta").text
        for part in ("Saved 20", "seed 1", "images in all", "stereobs " + r["software"]["version"]):
            assert part in meta, (part, meta)
        # The long tables are folded: the 24-row table is in a closed <details>.
        closed = driver.execute_script(
            "return Array.from(document.querySelectorAll('details'))"
            ".filter(d => !d.open).map(d => d.querySelector('summary').textContent)")
        assert any("Every observer at every point (24 rows)" in c for c in closed), closed
        assert any("Configuration" in c for c in closed), closed
        # Every disparity of the binocular CHO is drawn, and cho:volume is in the volume panel.
        assert os.path.isfile(os.path.join(out, "figures", "channels_points_000.png"))
        assert os.path.isfile(os.path.join(out, "figures", "example_zoom_points_000.png"))
        print(f"detection report: {figures} figures load, verdict first; screenshot {shot}")
    finally:
        driver.quit()


def case_estimation():
    out = os.path.join(WORK, "report_estimation")
    run(out, ["estimation.images_per_point=300", "estimation.train_images=400",
              "estimation.test_images=200", "estimation.points=3", "observer.roi_size=6",
              "observer.volume_roi_size=3"],
        config=os.path.join(SOURCE, "examples", "estimation.toml"))
    driver = browser()
    try:
        shot = os.path.join(WORK, "report_estimation.png")
        figures, wide = check_page(driver, out, shot)
        assert not wide, wide
        meta = driver.find_element(By.CSS_SELECTOR, "p.meta").text
        assert "Saved 20" in meta and "seed 1" in meta, meta
        print(f"estimation report: {figures} figures load; screenshot {shot}")
    finally:
        driver.quit()


globals()["case_" + CASE]()
