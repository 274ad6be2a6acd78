#!/usr/bin/python3
"""distribution.py SOURCE_DIR BUILD_DIR WORKDIR CASE: the project as other tools meet it.

license_and_citation: LICENSE is the Apache License 2.0; CITATION.cff is valid CFF 1.2.0 that
cites the software and the paper by its title and venue, with no identifiers.
pip_install: the module installs with pip from the checkout into a venv made with
--system-site-packages, offline (Debian's setuptools, CMake), and from any directory
`import stereobs` is the installed one: help(stereobs.run) says what it returns, a study runs,
and its report builds from the packaged script.
"""
import os
import shutil
import subprocess
import sys

SOURCE, BUILD, WORK, CASE = sys.argv[1:5]


def case_license_and_citation():
    import yaml
    with open(os.path.join(SOURCE, "LICENSE"), encoding="utf-8") as f:
        text = f.read()
    assert "Apache License" in text and "Version 2.0, January 2004" in text, text[:200]
    assert "TERMS AND CONDITIONS FOR USE, REPRODUCTION, AND DISTRIBUTION" in text
    debian = "/usr/share/common-licenses/Apache-2.0"
    if os.path.isfile(debian):
        with open(debian, encoding="utf-8") as f:
            assert f.read() == text, "LICENSE differs from the Apache License 2.0 text"
    with open(os.path.join(SOURCE, "CITATION.cff"), encoding="utf-8") as f:
        cff = yaml.safe_load(f)
    assert cff["cff-version"] == "1.2.0"
    for key in ("message", "title", "authors", "version", "license"):
        assert cff.get(key), key
    assert cff["license"] == "Apache-2.0"
    assert all("name" in a or "family-names" in a for a in cff["authors"])
    paper = cff["references"][0]
    assert "Computational observer approach for the assessment of stereoscopic visualizations" \
        in " ".join(paper["title"].split()), paper["title"]
    assert paper["conference"]["name"] == "SPIE Medical Imaging"
    flat = repr(cff).lower()
    assert "doi" not in flat and "orcid" not in flat, "an identifier nobody recorded"
    with open(os.path.join(SOURCE, "CMakeLists.txt"), encoding="utf-8") as f:
        assert f"VERSION {cff['version']}" in f.read(), "CITATION.cff's version is not the project's"
    print("LICENSE: Apache-2.0; CITATION.cff:", cff["title"])


def case_pip_install():
    venv = os.path.join(WORK, "packaging_venv")
    shutil.rmtree(venv, ignore_errors=True)
    subprocess.run(["/usr/bin/python3", "-m", "venv", "--system-site-packages", venv], check=True)
    python = os.path.join(venv, "bin", "python")
    env = dict(os.environ, STEREOBS_BUILD_DIR=BUILD, PIP_NO_INDEX="1",
               PIP_DISABLE_PIP_VERSION_CHECK="1")
    env.pop("PYTHONPATH", None)
    done = subprocess.run([python, "-m", "pip", "install", "--no-build-isolation", "--no-index",
                           SOURCE], capture_output=True, text=True, env=env, check=False)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    elsewhere = os.path.join(WORK, "packaging_elsewhere")
    shutil.rmtree(elsewhere, ignore_errors=True)
    os.makedirs(elsewhere)
    check = r'''
import os, pydoc, sys
import stereobs
assert stereobs.__file__.startswith(sys.prefix), (stereobs.__file__, sys.prefix)
here = os.path.dirname(stereobs.__file__)
for f in ("report.py", "__init__.pyi", "py.typed"):
    assert os.path.isfile(os.path.join(here, f)), f
text = pydoc.render_doc(stereobs.run, renderer=pydoc.plaintext)
assert "Results" in text and "table()" in text, text
r = stereobs.run({"volume.size": 32, "signal.depth": 6, "signal.size": 3, "camera.width": 48,
                  "camera.height": 48, "camera.fov_y": 30, "camera.focal_distance": 96,
                  "camera.eye_separation": 12, "observer.roi_size": 5,
                  "observer.volume_roi_size": 3, "study.images_per_class": 150,
                  "compare.resamples": 200}, out="study", report_html=True)
assert os.path.isfile(os.path.join("study", "report.html"))
print(stereobs.__version__, stereobs.__file__, len(r.table()), "rows")
'''
    done = subprocess.run([python, "-c", check], capture_output=True, text=True, cwd=elsewhere,
                          env=env, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    print(done.stdout.strip())
    # The checkout holds nothing new (pip's build files stay in the build directory).
    status = subprocess.run(["git", "-C", SOURCE, "status", "--porcelain", "--ignored"],
                            capture_output=True, text=True, check=False).stdout
    stray = [line for line in status.splitlines() if "egg-info" in line]
    assert not stray, stray


globals()["case_" + CASE]()
