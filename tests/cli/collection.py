#!/usr/bin/python3
"""Collection backgrounds and the NIfTI files stereobs writes, on volumes the tests make.

usage: collection.py STEREOBS SOURCE_DIR WORKDIR CASE
"""
import json
import os
import shutil
import subprocess
import sys

import numpy as np

stereobs, source, work, case = sys.argv[1:5]
sys.path.insert(0, os.path.join(source, "scripts"))
import make_phantom_collection as phantoms  # noqa: E402

WINDOW = ["--set", "background.collection.window_centre=40",
          "--set", "background.collection.window_width=400"]


def run(*args, status=0):
    done = subprocess.run([stereobs, *args], capture_output=True, text=True, check=False)
    if done.returncode != status:
        sys.exit(f"stereobs {' '.join(args)}: status {done.returncode}, expected {status}\n"
                 f"{done.stdout}\n{done.stderr}")
    return done.stdout + done.stderr


def collection_args(path, *extra):
    return ["--set", "background.type=collection", "--set",
            f"background.collection.path={path}", *extra]


def fresh(name):
    d = os.path.join(work, "collection_" + name)
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    return d


def make(name, count=4, size=48):
    d = fresh(name)
    data = os.path.join(d, "data")
    subprocess.run(["/usr/bin/python3", os.path.join(source, "scripts",
                                                     "make_phantom_collection.py"), data,
                    "--count", str(count), "--size", str(size)], check=True,
                   capture_output=True)
    return d, data


def window(hu):
    return np.clip(((hu - (40 - 0.5)) / (400 - 1) + 0.5) * 255, 0, 255)


def source_volume(data, name):
    """The (z, y, x) HU array of a collection entry, read independently of stereobs."""
    path = os.path.join(data, name)
    if name.endswith(".npy"):
        return np.load(path).astype(np.float64)
    if name.endswith(".nii.gz"):
        import nibabel as nib
        return np.asarray(nib.load(path).get_fdata()).transpose(2, 1, 0)
    import pydicom
    slices = sorted((pydicom.dcmread(os.path.join(path, f)) for f in os.listdir(path)),
                    key=lambda ds: float(ds.ImagePositionPatient[2]))
    # Row 0 of a DICOM slice is the top; stereobs counts j from the bottom.
    return np.stack([ds.pixel_array[::-1, :] * float(ds.RescaleSlope) +
                     float(ds.RescaleIntercept) for ds in slices])


def case_reads_nifti_npy_and_dicom():
    d, data = make("reads")
    seen = set()
    for index in range(40):
        out = os.path.join(d, f"v{index}")
        run("volume", "--class", "absent", "--index", str(index), "--out", out,
            "--set", "volume.size=32", "--set", "background.collection.flip=true", *WINDOW,
            *collection_args(data))
        meta = json.load(open(os.path.join(out, "volume.json")))
        draw = meta["background_draw"].split()
        name = os.path.basename(draw[0])
        ox, oy, oz = (int(v) for v in draw[2:5])
        fx, fy = int(draw[6]), int(draw[8])
        if draw[9] != "spacing_mm" or [float(v) for v in draw[10:13]] != [1.0, 1.0, 1.0]:
            sys.exit(f"the draw does not record the 1 mm spacing: {meta['background_draw']}")
        got = np.load(os.path.join(out, "volume.npy")).astype(np.float64)
        want = window(source_volume(data, name))[oz:oz + 32, oy:oy + 32, ox:ox + 32]
        if fx:
            want = want[:, :, ::-1]
        if fy:
            want = want[:, ::-1, :]
        expected = np.floor(want + 0.5)  # the 8-bit quantization
        if not np.array_equal(got, expected):
            sys.exit(f"image {index} ({meta['background_draw']}): {np.abs(got - expected).max()} "
                     "gray levels from the windowed source sub-volume")
        seen.add(name.split(".")[0])
    if len(seen) < 4:
        sys.exit(f"40 images drew only {sorted(seen)} of the 4 volumes")
    print("every image is its windowed, flipped source sub-volume; NIfTI, NPY and DICOM all drawn")


def case_study_records_draws_and_masks():
    d, data = make("study")
    out = os.path.join(d, "study")
    common = ["--set", "volume.size=40", "--set", "signal.depth=20", "--set", "observer.roi_size=6",
              "--set", "observer.volume_roi_size=3", "--set", "study.images_per_class=200",
              "--set", "camera.focal_distance=150", "--set", "compare.resamples=100",
              "--set", 'observer.list=["hotelling:stereo","hotelling:left","hotelling:volume"]',
              "--set", "background.collection.mask_suffix=_mask", *WINDOW, *collection_args(data)]
    run("run", "--no-report", "--out", out, *common)
    whole = os.path.join(d, "whole")
    run("run", "--no-report", "--out", whole, "--set", "study.region_only=false", *common)
    r = json.load(open(os.path.join(out, "results.json")))
    point = r["points"][0]
    rows = open(os.path.join(out, point["background_draws"])).read().splitlines()
    if rows[0] != "class,index,draw" or len(rows) != 1 + 2 * 200:
        sys.exit(f"backgrounds.csv has {len(rows)} lines")
    # Every draw puts the signal's centre (voxel 20, 20, 19 of the sub-volume) in the body.
    for row in rows[1:]:
        draw = row.split(",", 2)[2].strip('"').split()
        name = os.path.basename(draw[0])
        stem = name.split(".")[0]
        mask_name = [m for m in os.listdir(data) if m.startswith(stem + "_mask")][0]
        mask = source_volume(data, mask_name)
        ox, oy, oz = (int(v) for v in draw[2:5])
        if mask[oz + 19, oy + 20, ox + 20] < 0.5:
            sys.exit(f"{row}: the signal's centre lies outside the mask")
    # Generating only the observers' region gives the whole volumes' results.
    for o, w in zip(point["observers"], json.load(open(os.path.join(whole, "results.json")))
                    ["points"][0]["observers"]):
        if o["snr"] != w["snr"] or o["auc"] != w["auc"]:
            sys.exit(f"{o['name']}: region-only and whole volumes differ")
    print("draws recorded for 400 images, every signal inside its mask, regions = whole volumes")


def write_series(directory, hu, **kwargs):
    phantoms.save_dicom_series(directory, hu, **kwargs)


def expect_error(directory, pattern, *extra):
    import re
    text = run("volume", "--out", os.path.join(work, "never"), "--set", "volume.size=16",
               *collection_args(directory), *extra, status=1)
    if not re.search(pattern, text):
        sys.exit(f"expected /{pattern}/, got: {text}")


def case_bad_series_are_errors_naming_the_file():
    d = fresh("bad")
    rng = np.random.default_rng(3)
    hu = rng.normal(0, 50, (20, 24, 24)).astype(np.float32)
    # A missing slice.
    missing = os.path.join(d, "missing", "s")
    write_series(missing, hu)
    os.remove(os.path.join(missing, "slice_007.dcm"))
    expect_error(os.path.join(d, "missing"), r"slice_008\.dcm: 1 slice\(s\) missing")
    # Two series in one directory.
    mixed = os.path.join(d, "mixed", "s")
    write_series(mixed, hu)
    other = os.path.join(d, "other")
    write_series(other, hu)
    shutil.copy(os.path.join(other, "slice_003.dcm"), os.path.join(mixed, "z_other.dcm"))
    expect_error(os.path.join(d, "mixed"), r"belongs to series")
    # Unequal spacing: one slice moved by half a slice.
    import pydicom
    uneven = os.path.join(d, "uneven", "s")
    write_series(uneven, hu)
    f = os.path.join(uneven, "slice_010.dcm")
    ds = pydicom.dcmread(f)
    ds.ImagePositionPatient = [0.0, 0.0, 10.5]
    ds.save_as(f)
    expect_error(os.path.join(d, "uneven"), r"slice_01[01]\.dcm: .*equally spaced")
    # Another orientation.
    turned = os.path.join(d, "turned", "s")
    write_series(turned, hu)
    f = os.path.join(turned, "slice_004.dcm")
    ds = pydicom.dcmread(f)
    ds.ImageOrientationPatient = [0, 1, 0, 1, 0, 0]
    ds.save_as(f)
    expect_error(os.path.join(d, "turned"), r"slice_004\.dcm: its orientation")
    # Anisotropic voxels: refused, or resampled to cubes.
    thick = os.path.join(d, "thick", "s")
    write_series(thick, hu, slice_mm=2.0)
    expect_error(os.path.join(d, "thick"), r"s: its voxels are 1 x 1 x 2 mm, not cubes")
    out = os.path.join(d, "resampled")
    run("volume", "--out", out, "--set", "volume.size=16",
        "--set", "background.collection.anisotropic=resample", *collection_args(os.path.join(d, "thick")))
    # Nothing readable.
    empty = os.path.join(d, "empty")
    os.makedirs(empty)
    expect_error(empty, r"names no volume")
    junk = os.path.join(d, "junk")
    os.makedirs(junk)
    open(os.path.join(junk, "a.nii.gz"), "wb").write(b"not a volume")
    expect_error(junk, r"a\.nii\.gz")
    budget = os.path.join(d, "budget")
    os.makedirs(budget)
    shutil.copytree(other, os.path.join(budget, "s"))
    expect_error(budget, r"memory_budget_mib", "--set",
                 "background.collection.memory_budget_mib=0.001")
    print("missing slices, mixed series, uneven spacing, orientation, anisotropy, empty and junk "
          "collections, and the memory budget are errors naming the file or key")


def case_damaged_members_are_errors_never_crashes():
    # One slice of a series cut at many lengths (inside the preamble, the file meta
    # information, the dataset and the pixel data), a byte flipped at many offsets, and bad
    # rescale and spacing values; NIfTI pixdim of 0 and NaN. Each is status 1 naming the file,
    # or (a flipped byte that leaves a valid file) a volume read: never a crash, never zeros
    # read in for missing pixels.
    import pydicom
    import re
    d = fresh("damaged")
    SMALL8 = ["--set", "volume.size=8", "--set", "signal.depth=4", "--set", "signal.size=1",
              "--set", "camera.width=16", "--set", "camera.height=16"]
    rng = np.random.default_rng(4)
    hu = rng.normal(0, 50, (12, 16, 16)).astype(np.float32)
    good = os.path.join(d, "good", "s")
    write_series(good, hu)
    victim = "slice_005.dcm"
    size = os.path.getsize(os.path.join(good, victim))
    crashes, cases = [], 0

    def attempt(directory, must_fail, label):
        nonlocal cases
        cases += 1
        done = subprocess.run([stereobs, "volume", "--out", os.path.join(d, "out"),
                               "--force", *SMALL8,
                               *collection_args(os.path.dirname(directory))],
                              capture_output=True, text=True, errors="replace", check=False,
                              timeout=120)
        text = done.stdout + done.stderr
        if "\ufffd" in text:
            crashes.append(f"{label}: a message with bytes that are not text: {text[-300:]}")
        if done.returncode not in (0, 1):
            crashes.append(f"{label}: status {done.returncode}: {text[-500:]}")
        elif must_fail and (done.returncode != 1 or victim not in text):
            crashes.append(f"{label}: expected an error naming {victim}, got: {text[-300:]}")
        elif done.returncode == 1 and ("what():" in text or "Assertion" in text):
            crashes.append(f"{label}: a library's text: {text[-300:]}")

    for cut in sorted({0, 1, 64, 127, 128, 131, 132, 140, 160, 200, 260, size // 2,
                       size - 600, size - 1} | set(range(132, min(size, 420), 23))):
        bad = os.path.join(d, f"cut{cut}", "s")
        shutil.copytree(good, bad)
        open(os.path.join(bad, victim), "r+b").truncate(cut)
        attempt(bad, True, f"cut to {cut} bytes")
    for at in range(0, size, max(1, size // 40)):
        bad = os.path.join(d, f"flip{at}", "s")
        shutil.copytree(good, bad)
        with open(os.path.join(bad, victim), "r+b") as f:
            f.seek(at)
            b = f.read(1)
            f.seek(at)
            f.write(bytes([b[0] ^ 0xff]))
        attempt(bad, False, f"byte {at} flipped")
    for name, value, words in (("RescaleSlope", "NaN", "RescaleSlope is"),
                               ("RescaleSlope", "0", "RescaleSlope must be"),
                               ("RescaleIntercept", "inf", "RescaleIntercept is"),
                               ("PixelSpacing", ["0", "0"], "PixelSpacing must be"),
                               ("PixelSpacing", ["NaN", "1"], "PixelSpacing is")):
        bad = os.path.join(d, f"{name}{value}", "s")
        shutil.copytree(good, bad)
        f = os.path.join(bad, victim)
        ds = pydicom.dcmread(f)
        setattr(ds, name, value)
        ds.save_as(f)
        text = run("volume", "--out", os.path.join(d, "out"), "--force", *SMALL8,
                   *collection_args(os.path.dirname(bad)), status=1)
        if words not in text or victim not in text:
            crashes.append(f"{name} = {value}: expected '{words}', got: {text[-300:]}")
    # A header that claims 65535 x 65535 pixels: its memory is refused before any buffer.
    bad = os.path.join(d, "huge", "s")
    shutil.copytree(good, bad)
    f = os.path.join(bad, "slice_000.dcm")
    ds = pydicom.dcmread(f)
    ds.Rows = ds.Columns = 65535
    ds.save_as(f)
    text = run("volume", "--out", os.path.join(d, "out"), "--force", *SMALL8,
               *collection_args(os.path.dirname(bad)), status=1)
    if "of memory, but only" not in text and "pixel data is incomplete" not in text:
        crashes.append(f"65535 x 65535 pixels: {text[-300:]}")
    import nibabel as nib
    for pixdim in (0.0, float("nan")):
        nd = fresh(f"pixdim{pixdim}")
        image = nib.Nifti1Image(rng.normal(0, 1, (16, 16, 16)).astype(np.float32), np.eye(4))
        path = os.path.join(nd, "v.nii")
        nib.save(image, path)
        # nibabel writes pixdim from the affine: the header's bytes are patched (pixdim[2] is
        # the float32 at offset 84).
        with open(path, "r+b") as f:
            f.seek(84)
            f.write(np.float32(pixdim).tobytes())
        text = run("volume", "--out", os.path.join(d, "out"), "--force", *SMALL8,
                   *collection_args(nd), status=1)
        if not re.search(r"v\.nii: pixdim\[2\] is .*positive number of mm", text):
            crashes.append(f"pixdim {pixdim}: {text[-300:]}")
    # Voxels of 0.001 x 1 x 1000 mm resampled to cubes: refused before the cubes are allocated.
    nd = fresh("pixdim-resample")
    image = nib.Nifti1Image(rng.normal(0, 1, (16, 16, 16)).astype(np.float32),
                            np.diag([0.001, 1.0, 1000.0, 1.0]))
    nib.save(image, os.path.join(nd, "v.nii.gz"))
    text = run("volume", "--out", os.path.join(d, "out"), "--force", *SMALL8,
               *collection_args(nd), "--set", "background.collection.anisotropic=resample",
               status=1)
    if "more than 10^12 voxels" not in text and "of memory, but only" not in text:
        crashes.append(f"resampling 0.001 x 1 x 1000 mm: {text[-300:]}")
    if crashes:
        sys.exit("\n".join(crashes))
    print(f"{cases} damaged slices and 9 bad values: errors naming the file, no crash")


def case_nifti_loads_in_nibabel_with_the_documented_affine():
    import nibabel as nib
    d = fresh("nibabel")
    run("volume", "--out", d, "--force", "--set", "volume.size=24",
        "--set", "volume.voxel_type=float32")
    image = nib.load(os.path.join(d, "volume.nii.gz"))
    data = np.asarray(image.get_fdata(), dtype=np.float32)
    npy = np.load(os.path.join(d, "volume.npy"))
    if data.shape != (24, 24, 24) or not np.array_equal(data.transpose(2, 1, 0), npy):
        sys.exit("the NIfTI voxels are not the NPY's, transposed (NIfTI [i, j, k] = NPY [k, j, i])")
    affine = np.eye(4)
    affine[:3, 3] = -(24 - 1) / 2
    if not np.allclose(image.affine, affine):
        sys.exit(f"affine {image.affine.tolist()}, documented {affine.tolist()}")
    if nib.aff2axcodes(image.affine) != ("R", "A", "S"):
        sys.exit(f"orientation {nib.aff2axcodes(image.affine)}")
    if image.header.get_xyzt_units()[0] != "mm":
        sys.exit("the spatial unit is not mm")
    print("nibabel reads the voxels, the affine (voxel centres at i - (n-1)/2) and RAS")


def case_example_runs_on_a_made_collection():
    # The checkout's layout (examples/collection.toml beside out/phantoms), run from another
    # directory: the example's relative path resolves against the file, not the working
    # directory.
    d = fresh("example")
    data = os.path.join(d, "out", "phantoms")
    subprocess.run(["/usr/bin/python3", os.path.join(source, "scripts",
                                                     "make_phantom_collection.py"), data,
                    "--count", "8", "--size", "96"], check=True, capture_output=True)
    os.makedirs(os.path.join(d, "examples"))
    example = os.path.join(d, "examples", "collection.toml")
    shutil.copy(os.path.join(source, "examples", "collection.toml"), example)
    elsewhere = os.path.join(d, "elsewhere")
    os.makedirs(elsewhere)
    out = os.path.join(d, "study")
    done = subprocess.run([stereobs, "run", "--no-report", "--config",
                           os.path.relpath(example, elsewhere),
                           "--out", out, "--set", "study.images_per_class=1100",
                           "--set", "compare.resamples=200"], capture_output=True, text=True,
                          cwd=elsewhere, check=False)
    if done.returncode != 0:
        sys.exit(f"the example from another directory: status {done.returncode}\n{done.stderr}")
    r = json.load(open(os.path.join(out, "results.json")))
    if not r["complete"] or r["failed_points"]:
        sys.exit(f"the example did not finish: {r['failed_points']}")
    auc = {o["name"]: o["auc"]["value"] for o in r["points"][0]["observers"]}
    if not 0.7 < auc["hotelling:stereo"] < 0.99:
        sys.exit(f"hotelling:stereo AUC {auc['hotelling:stereo']}")
    if not os.path.isfile(os.path.join(out, r["points"][0]["background_draws"])):
        sys.exit("no backgrounds.csv")
    print(f"examples/collection.toml: hotelling:stereo AUC {auc['hotelling:stereo']:.3f}")


globals()["case_" + case]()
