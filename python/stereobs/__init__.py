"""stereobs from Python: every stage of the pipeline on numpy arrays, and the study in one call.

    import stereobs
    config = stereobs.Config(overrides={"volume.size": 64, "study.images_per_class": 500})
    g = stereobs.volume(config, "present", 0)          # (z, y, x) uint8
    left, right, meta = stereobs.render(config, cls="present", index=0)
    shown_left, shown_right = stereobs.display(config, left, right)
    results = stereobs.run(config)                     # results.json, with its arrays loaded
    results.table()                                    # one row per point and observer (pandas)
    results.statistics(0, "hotelling:stereo")          # (absent, present) test statistics
    stereobs.score(absent_ratings, present_ratings)    # SNR and AUC of your own ratings

Errors in a configuration or an argument raise stereobs.Error, a ValueError, with the message
the command line prints (it names the key). See docs/python.md.
"""

import json
import math
import os
import shutil
import subprocess
import tempfile

import numpy as np

from . import _stereobs

__all__ = ["Config", "Error", "Results", "volume", "render", "display", "inputs", "hotelling",
           "cho", "score", "run", "report", "__version__"]

Error = _stereobs.Error
Error.__module__ = "stereobs"
__version__ = _stereobs.version


def _toml_value(value, key, depth=0):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        if not math.isfinite(value):
            raise Error(f"{key} must be a finite number, got {value}")
        return repr(float(value))
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string: JSON's escapes are TOML's
    if depth >= _MAX_DEPTH:
        raise Error(f"{key}: a value nested more than {_MAX_DEPTH} levels deep")
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml_value(v, key, depth + 1) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(v, key, depth + 1)}"
                               for k, v in value.items()) + "}"
    raise Error(f"{key}: a value of type {type(value).__name__} has no TOML form")


def _toml_key(part):
    part = str(part)
    bare = part and all(c.isalnum() or c in "_-" for c in part)
    return part if bare else json.dumps(part)


# Deeper than any configuration: the C++ reader refuses TOML nested beyond 32 levels too.
_MAX_DEPTH = 32


def _dict_to_toml(d, prefix=()):
    """A nested dict as TOML lines of dotted keys; [sweep] keys may be dotted strings."""
    if len(prefix) >= _MAX_DEPTH:
        raise Error(f"{'.'.join(prefix[:3])}...: a configuration nested more than "
                    f"{_MAX_DEPTH} levels deep")
    lines = []
    for k, v in d.items():
        path = prefix + (str(k),)
        if isinstance(v, dict) and not (prefix and prefix[0] == "sweep"):
            lines += _dict_to_toml(v, path)
        else:
            lines.append(".".join(_toml_key(p) for p in path) + " = " +
                         _toml_value(v, ".".join(path)))
    return lines


class Config:
    """A study's configuration, exactly as the command line reads it.

    Config()                              the built-in defaults (the paper's study)
    Config("study.toml")                  a TOML file
    Config(toml="volume.size = 64")       a TOML string
    Config({"volume": {"size": 64}})      a dict, nested by table (or with dotted keys)
    overrides: a dict {"volume.size": 64} or a list ["volume.size=64"], applied last, as
    --set is. Sweeps: {"sweep": {"display.crosstalk": [0, 0.1]}}.
    """

    def __init__(self, source=None, *, toml=None, overrides=None):
        self._c = _stereobs.Config()
        if isinstance(source, Config):
            self._c.merge_string(source.to_toml(), "<Config>")
            for key, values in source._c.sweeps():
                self._c.set(f"sweep.{key}={_toml_value(values, key)}")
        elif isinstance(source, dict):
            self._c.merge_string("\n".join(_dict_to_toml(source)) + "\n", "<dict>")
        elif isinstance(source, (str, os.PathLike)):
            self._c.merge_file(os.fspath(source))
        elif source is not None:
            raise Error("Config() takes a file name, a dict or another Config")
        if toml is not None:
            self._c.merge_string(toml, "<toml>")
        if isinstance(overrides, dict):
            overrides = [f"{k}={_toml_value(v, k)}" for k, v in overrides.items()]
        for assignment in overrides or []:
            self._c.set(assignment)

    def with_overrides(self, overrides):
        """A copy with more overrides (a dict or a list of "key=value")."""
        return Config(self, overrides=overrides)

    def check(self):
        """Every stage's cross-field checks for every sweep point, as `stereobs config` does."""
        self._c.check()
        return self

    def to_toml(self):
        """Every key, as `stereobs config` prints it; reads back to the same configuration."""
        return self._c.to_toml()

    def to_dict(self):
        """Every key's value, nested by table; "sweep" lists the sweeps (key -> values)."""
        d = json.loads(self._c.to_json())
        sweeps = self._c.sweeps()
        if sweeps:
            d["sweep"] = {key: list(values) for key, values in sweeps}
        return d

    def __getitem__(self, key):
        node = self.to_dict()
        for part in key.split("."):
            if not isinstance(node, dict) or part not in node:
                raise KeyError(key)
            node = node[part]
        return node

    def __repr__(self):
        return f"stereobs.Config({len(self.to_toml().splitlines())} lines of TOML)"


def _config(config):
    if config is None:
        return Config()
    if isinstance(config, Config):
        return config
    return Config(config)


def _cls(cls):
    if not isinstance(cls, str):
        raise Error(f"cls must be \"present\" or \"absent\", got {type(cls).__name__} {cls!r}")
    return cls


def _index(index):
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)):
        raise Error(f"index must be an integer image index, got {type(index).__name__} {index!r}")
    return int(index)


def _numbers(array, name):
    try:
        return np.asarray(array, dtype=np.float64)
    except (TypeError, ValueError):
        raise Error(f"{name} must be an array of numbers") from None


def _number(value, name, kind=float):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise Error(f"{name} must be a number, got {type(value).__name__} {value!r}")
    return kind(value)


def volume(config=None, cls="present", index=0):
    """The volume g of image `index` of class `cls` ("present" or "absent"): a (z, y, x) array,
    uint8 or float32 as volume.voxel_type says, voxel (i, j, k) at [k, j, i]."""
    return _stereobs.volume(_config(config)._c, _cls(cls), _index(index))


def render(config=None, volume=None, cls="present", index=0):
    """The stereo pair of a volume: (left, right, meta). `volume`: a (z, y, x) uint8 or float32
    array of your own (float64 is converted to float32), or None for the configuration's image
    `index` of class `cls`. left and right are float32 (height, width) arrays, the renderer's
    values before the display; meta describes the camera, eyes, signal and ray caster."""
    return _stereobs.render(_config(config)._c, volume, _cls(cls), _index(index))


def display(config=None, left=None, right=None, cls="present", index=0):
    """The pair as the display shows it to each eye (crosstalk, gray levels, luminance,
    technology, display noise). `cls` and `index` pick the display noise's stream. Returns
    (left, right); their units are gray level fractions, or cd/m^2 with a luminance model."""
    if left is None or right is None:
        raise Error("display() needs the left and right images")
    shown_left, shown_right, _ = _stereobs.display(_config(config)._c, _numbers(left, "left"),
                                                   _numbers(right, "right"), _cls(cls),
                                                   _index(index))
    return shown_left, shown_right


def inputs(config=None, cls="present", index=0):
    """What the study's observers read from an image: {"left": (roi, roi), "right": (roi,
    roi)} pixels of each eye's region of interest after the display, and "volume" (cube^3
    voxels) when an observer reads the volume. `index` may be a sequence (or range) of
    indices: the arrays are then stacked, one image per row, (n, roi, roi)."""
    many = not isinstance(index, (int, np.integer))
    indices = [_index(i) for i in index] if many else [_index(index)]
    stacked = _stereobs.inputs(_config(config)._c, _cls(cls), indices)
    return stacked if many else {k: v[0] for k, v in stacked.items()}


def hotelling(train_absent, train_present, test_absent, test_present, confidence=0.95):
    """The Hotelling observer trained on the train arrays and tested on the test arrays (one
    image per row; any trailing shape is flattened). Returns the fields of an observer in
    results.json (snr, auc, snr_held_out, ...) with "template" and "statistics" as arrays.
    Training images are grouped as the study groups them, so the study's own inputs give the
    study's numbers exactly."""
    return _stereobs.hotelling(_numbers(train_absent, "train_absent"),
                               _numbers(train_present, "train_present"),
                               _numbers(test_absent, "test_absent"),
                               _numbers(test_present, "test_present"),
                               _number(confidence, "confidence"))


def cho(train_absent, train_present, test_absent, test_present, confidence=0.95,
        internal_noise=None, seed=None, first_test_index=None, config=None, position=None,
        **channels):
    """The channelized Hotelling observer on square regions: arrays of (images, size, size) for
    one eye, or (images, 2, size, size) for the stereo pair (left, then right), with size
    `config`'s observer.roi_size. Channel options are the observer.* keys without the prefix
    (channels="gabor", channel_count=5, lg_width=8.0, ...), over `config`'s. It is trained and
    tested by the library's training on `config`'s observer set. Internal noise draws from the
    study's stream of (seed, class, first_test_index + row), draw number `position`:
    internal_noise defaults to `config`'s observer.internal_noise, seed to its study.seed,
    first_test_index to the training images' count (the study's default split), and position
    to this observer's place in `config`'s observer.list ("cho:stereo" or "cho:left"; 0 when it
    is not listed), so that the statistics are the study's for a CHO anywhere in the list."""
    base = _config(config)
    name = "cho:stereo" if np.ndim(train_absent) == 4 else "cho:left"
    listed = list(base["observer.list"])
    if position is None:
        position = listed.index(name) if name in listed else 0
    if seed is None:
        seed = base["study.seed"]
    if internal_noise is None:
        internal_noise = base["observer.internal_noise"]
    if _number(position, "position", int) < 0:
        raise Error(f"position must be at least 0, got {position}")
    overrides = {"observer." + k: v for k, v in channels.items()}
    if name not in listed:
        overrides["observer.list"] = [name]
    ta = _numbers(train_absent, "train_absent")
    stereo = ta.ndim == 4
    if ta.ndim not in (3, 4) or (stereo and ta.shape[1] != 2):
        raise Error("cho() needs (images, size, size) or (images, 2, size, size) arrays")
    if ta.shape[-1] != ta.shape[-2]:
        raise Error("cho() needs square regions: (images, size, size) or (images, 2, size, size)")
    if "observer.roi_size" not in overrides and ta.shape[-1] != base["observer.roi_size"]:
        overrides["observer.roi_size"] = int(ta.shape[-1])
    if overrides:
        base = base.with_overrides(overrides)
    first = len(ta) if first_test_index is None else _number(first_test_index,
                                                               "first_test_index", int)
    return _stereobs.cho(base._c, name, ta, _numbers(train_present, "train_present"),
                         _numbers(test_absent, "test_absent"), _numbers(test_present, "test_present"),
                         _number(confidence, "confidence"),
                         _number(internal_noise, "internal_noise"), _number(seed, "seed", int), first,
                         _number(position, "position", int))


def score(absent, present, confidence=0.95):
    """SNR and AUC, with intervals, of any decision variable: your own observer's statistics or
    a reader's ratings, one value per image of each class (absent: signal absent).

    Returns {"snr": {"value", "ci", "standard_error"}, "auc": {...}, "auc_from_snr",
    "confidence", "n"}: the SNR of the statistics, (mean_1 - mean_0) / sqrt((var_1 + var_0) / 2),
    with its large-sample interval, and the Mann-Whitney AUC with DeLong's interval, exactly as
    the study reports an observer's held-out figures (docs/python.md)."""
    a = _numbers(absent, "absent").ravel()
    p = _numbers(present, "present").ravel()
    return _stereobs.score(a.tolist(), p.tolist(), _number(confidence, "confidence"))


class Results(dict):
    """A finished study: the dict results.json holds, and every array the study wrote, loaded
    (so they outlive a temporary output directory).

    results["points"][k]["observers"]   results.json as it is
    results.dir                         the output directory, or None when it was temporary
    results.array(path)                 the array a path in results.json names (a .npy file)
    results.statistics(point, name)     (absent, present) test statistics of an observer
    results.table()                     one row per point and observer, a pandas DataFrame
    """

    def __init__(self, doc, arrays, directory):
        super().__init__(doc)
        self._arrays = arrays
        self.dir = directory

    def array(self, path):
        """The numpy array of `path`, as results.json names it ("points/000/...npy")."""
        try:
            return self._arrays[path]
        except KeyError:
            raise Error(f"the study wrote no array '{path}'") from None

    def arrays(self):
        """Every array's path, as results.json names them."""
        return sorted(self._arrays)

    def statistics(self, point=0, observer="hotelling:stereo"):
        """The observer's test statistics at sweep point `point`: (absent, present) arrays."""
        o = self._observer(point, observer)
        return self.array(o["statistics"]["absent"]), self.array(o["statistics"]["present"])

    def _observer(self, point, observer):
        points = self["points"]
        if not isinstance(point, (int, np.integer)) or not 0 <= point < len(points):
            raise Error(f"point must be an index from 0 to {len(points) - 1}, got {point!r}")
        for o in points[point]["observers"]:
            if o["name"] == observer:
                return o
        names = ", ".join(o["name"] for o in points[point]["observers"])
        raise Error(f"no observer '{observer}' at point {point}; the observers are: {names}")

    def table(self):
        """One row per sweep point and observer: the point's swept values, then the observer's
        SNRs and AUC with their intervals and its efficiencies (pandas DataFrame). For an
        estimation study, one row per point, input and reference depth: the bounds on depth
        (alone and with the others unknown), the estimators' RMSE and bias near that depth, the
        ML estimator's efficiency and stereo's bound over the eye's."""
        import pandas as pd
        if self.get("task") == "estimation":
            return pd.DataFrame(_estimation_rows(self))
        rows = []
        for p in self["points"]:
            for o in p["observers"]:
                row = {"point": p["index"], **p.get("parameters", {}), "observer": o["name"],
                       "view": o["view"], "dimension": o["dimension"],
                       "snr_ideal": o["snr"]["corrected"],
                       "snr_ideal_ci_low": o["snr"]["ci"][0],
                       "snr_ideal_ci_high": o["snr"]["ci"][1],
                       "snr_correction": o["snr"].get("correction", "hotelling"),
                       "snr_held_out": o["snr_held_out"]["value"],
                       "snr_held_out_ci_low": o["snr_held_out"]["ci"][0],
                       "snr_held_out_ci_high": o["snr_held_out"]["ci"][1],
                       "auc": o["auc"]["value"], "auc_ci_low": o["auc"]["ci"][0],
                       "auc_ci_high": o["auc"]["ci"][1],
                       "efficiency_ideal": o.get("efficiency_ideal", math.nan),
                       "efficiency_held_out": o.get("efficiency_held_out", math.nan)}
                if "training" in o:
                    row["training_dominated"] = o["training"]["dominated"]
                rows.append(row)
        return pd.DataFrame(rows)


def _estimation_rows(results):
    def std_dev(bound):
        return bound["std_dev"] if bound["bounded"] else math.inf

    rows = []
    for p in results["points"]:
        for i in p["estimation"]["inputs"]:
            for b in i["bound"]:
                gain = b.get("stereo_gain") or {}
                rows.append({"point": p["index"], **p.get("parameters", {}), "input": i["input"],
                             "dimension": i["dimension"], "reference_depth": b["depth"],
                             "bound_alone": std_dev(b["alone"]),
                             "bound_others_unknown": std_dev(b["others_unknown"]),
                             "rmse_linear": b["linear"]["rmse"], "bias_linear": b["linear"]["bias"],
                             "rmse_ml": b["ml"]["rmse"], "bias_ml": b["ml"]["bias"],
                             "efficiency_ml": b["ml"]["efficiency"],
                             "stereo_ratio": gain.get("ratio", math.nan)
                             if gain.get("defined") else math.nan})
    return rows


def _load_results(out, keep):
    path = os.path.join(out, "results.json")
    with open(path, encoding="utf-8") as f:
        doc = json.load(f)
    arrays = {}
    for root, _, files in os.walk(out):
        for name in files:
            if name.endswith(".npy"):
                full = os.path.join(root, name)
                arrays[os.path.relpath(full, out).replace(os.sep, "/")] = np.load(full)
    return Results(doc, arrays, os.path.abspath(out) if keep else None)


def report(out):
    """Builds out/report.html and its figures from a finished study's files, as
    `stereobs report` does (Debian's /usr/bin/python3 with matplotlib)."""
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "report.py")
    if not os.path.isfile(script):  # the build tree: the checkout's
        script = os.path.join(_stereobs.source_dir, "scripts", "report.py")
    with open(os.path.join(os.fspath(out), "results.json"), encoding="utf-8") as f:
        if not json.load(f).get("complete"):
            raise Error(f"the study in '{os.fspath(out)}' is incomplete; the report needs a "
                        "complete study")
    done = subprocess.run(["/usr/bin/python3", script, os.fspath(out)], capture_output=True,
                          text=True, check=False)
    if done.returncode != 0:
        raise Error(f"building the report of '{os.fspath(out)}' failed: {done.stderr.strip()}")
    return os.path.join(os.fspath(out), "report.html")


def run(config=None, out=None, progress=None, force=False, threads=0, report_html=False):
    """Runs the study (every sweep point) and returns its Results: the dict results.json holds,
    with every array it names loaded (results.array(path), results.statistics(point, name))
    and results.table() as a pandas DataFrame. With `out`, the results directory stays there
    (as `stereobs run --out`; `force` replaces a study already there); without, it is made in
    a temporary directory and removed once its arrays are loaded. `progress`:
    called as progress(done, total) in images a few times a second. Ctrl-C stops the run after
    the image in progress, saves what is finished (marked incomplete), and raises
    KeyboardInterrupt. `threads`: 0 for all cores; the results are the same for any number.
    `report_html`: with `out`, also build out/report.html (report())."""
    if report_html and out is None:
        raise Error("report_html needs out, the directory the report is written to")
    c = _config(config)
    temporary = None
    if out is None:
        temporary = tempfile.mkdtemp(prefix="stereobs-")
        out = os.path.join(temporary, "study")
    try:
        _stereobs.run(c._c, os.fspath(out), bool(force), int(threads), progress)
        results = _load_results(os.fspath(out), keep=temporary is None)
        if report_html:
            report(out)
        return results
    finally:
        if temporary is not None:
            shutil.rmtree(temporary, ignore_errors=True)
