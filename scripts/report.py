#!/usr/bin/python3
"""Builds DIR/report.html and DIR/figures/*.png from a study's results (stereobs run DIR).

Usage: /usr/bin/python3 scripts/report.py DIR   (stereobs run calls it; stereobs report DIR too)
Needs Debian's python3-numpy and python3-matplotlib.
"""
import html
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def roc(present, absent):
    """Empirical ROC points (false positive fraction, true positive fraction)."""
    thresholds = np.unique(np.concatenate([present, absent]))[::-1]
    fpf = [0.0] + [float(np.mean(absent >= t)) for t in thresholds]
    tpf = [0.0] + [float(np.mean(present >= t)) for t in thresholds]
    return np.array(fpf + [1.0]), np.array(tpf + [1.0])


def replace_atomically(path, write):
    """write(temporary path) under a hidden name beside `path`, then renamed into place, so
    that a file with its final name is always whole."""
    directory, name = os.path.split(path)
    temp = os.path.join(directory, ".stereobs-tmp-%d-%s" % (os.getpid(), name))
    try:
        write(temp)
        with open(temp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(temp, path)
    except BaseException:
        if os.path.exists(temp):
            os.remove(temp)
        raise


def save(fig, path):
    fig.tight_layout()
    # bbox_inches="tight" keeps legends placed beside the axes, off the data.
    replace_atomically(path, lambda temp: fig.savefig(temp, dpi=110, format="png",
                                                     bbox_inches="tight"))
    plt.close(fig)


LABEL_PT = 9  # value labels and legends: readable at the size the page shows them


def legend_beside(ax):
    """The legend to the right of the axes, where it hides no data."""
    ax.legend(fontsize=LABEL_PT, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)


UNITS = {"gray level fraction": ("gray level fraction", 1.0), "cd/m^2": ("cd/m$^2$", 1.0)}


def ci_text(value, ci, digits=3):
    return f"{value:.{digits}f} [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"


def load(directory, name):
    return np.load(os.path.join(directory, name))


def eyes(a, view):
    """An input's image as (left, right) panels: both eyes of the stereo pair, one eye's image, or
    a voxel cube [z][y][x] as its central depth slice and central x-z plane."""
    if view == "volume":
        return a[a.shape[0] // 2], a[:, a.shape[1] // 2, :], ("x-y, central depth", "x-z, central row")
    return ((a[0], a[1]) if a.ndim == 3 else (a, None)) + (("left", "right"),)


def observer_summary(directory, points, figures, made):
    """SNR and AUC per observer with intervals, first point."""
    p0 = points[0]
    obs = p0["observers"]
    names = [o["name"] for o in obs]
    x = np.arange(len(names))
    efficient = [o for o in obs if "efficiency_held_out" in o]
    fig, axes = plt.subplots(1, 4 if efficient else 3, figsize=(17 if efficient else 13, 3.8))
    if efficient:
        xe = np.arange(len(efficient))
        axes[3].bar(xe, [o["efficiency_held_out"] for o in efficient], color="#8172b3")
        axes[3].axhline(1.0, color="gray", ls=":")
        axes[3].set_ylabel("held-out efficiency\n(SNR / SNR_Hotelling)$^2$, same input")
        axes[3].set_xticks(xe)
        axes[3].set_xticklabels([o["name"] for o in efficient], rotation=30, ha="right")
        for xi, o in zip(xe, efficient):
            axes[3].annotate(f"{o['efficiency_held_out']:.2f}", (xi, o["efficiency_held_out"]), ha="center", va="bottom", fontsize=LABEL_PT)
    for ax, values, cis, label, color in (
            (axes[0], [o["snr"]["corrected"] for o in obs], [o["snr"]["ci"] for o in obs],
             "SNR of the ideal template\n(bias-corrected)", "#4c72b0"),
            (axes[1], [o["snr_held_out"]["value"] for o in obs], [o["snr_held_out"]["ci"] for o in obs],
             "SNR of the trained template\non held-out images", "#55a868"),
            (axes[2], [o["auc"]["value"] for o in obs], [o["auc"]["ci"] for o in obs],
             "AUC on held-out images", "#dd8452")):
        v, c = np.array(values), np.array(cis)
        ax.bar(x, v, yerr=[v - c[:, 0], c[:, 1] - v], capsize=4, color=color)
        ax.set_ylabel(label)
        ax.set_xticks(x)
        ax.set_xticklabels(names, rotation=30, ha="right")
        for xi, vi in zip(x, v):
            ax.annotate(f"{vi:.2f}", (xi, vi), ha="center", va="bottom", fontsize=LABEL_PT)
    axes[2].set_ylim(0.5, 1.0)
    save(fig, os.path.join(figures, "snr_auc.png"))
    made.append(("SNR and AUC per observer" + (f" ({p0['label']})" if p0["label"] else ""),
                 "figures/snr_auc.png",
                 "Bars: estimates; whiskers: 95 % intervals (exact noncentral-F for the ideal "
                 "template's SNR, large-sample for the held-out SNR, DeLong for the AUC). Observers "
                 "without a known correction (npw, npwe, mscho_a, mscho_b) give their held-out "
                 "SNR in the first panel. Efficiency: against the Hotelling observer of the same "
                 "view, where the list has it."))


def sweep_plots(directory, results, points, made):
    """Per swept key: a line per observer and per combination of the other swept keys."""
    sweeps = [s["key"] for s in results["sweep"]]
    names = [o["name"] for o in points[0]["observers"]]
    views = {o["name"]: o["view"] for o in points[0]["observers"]}
    groups = [[n for n in names if views[n] != "volume"], [n for n in names if views[n] == "volume"]]
    for key in sweeps:
        others = [k for k in sweeps if k != key]
        combos = sorted({tuple(p["parameters"][k] for k in others) for p in points})
        cols = 2 if groups[1] else 1
        fig, axes = plt.subplots(2, cols, figsize=(6.5 * cols, 7.5), squeeze=False)
        for col, group in enumerate(g for g in groups if g):
            for combo in combos:
                chosen = [p for p in points if tuple(p["parameters"][k] for k in others) == combo]
                chosen.sort(key=lambda p: p["parameters"][key])
                xs = [p["parameters"][key] for p in chosen]
                suffix = ", ".join(f"{k} = {v:g}" for k, v in zip(others, combo))
                for name in group:
                    rows = [{o["name"]: o for o in p["observers"]}[name] for p in chosen]
                    label = name + (f" ({suffix})" if suffix else "")
                    for row, (get, ci) in enumerate(((lambda o: o["snr_held_out"]["value"],
                                                      lambda o: o["snr_held_out"]["ci"]),
                                                     (lambda o: o["auc"]["value"],
                                                      lambda o: o["auc"]["ci"]))):
                        ys = np.array([get(o) for o in rows])
                        c = np.array([ci(o) for o in rows])
                        axes[row][col].errorbar(xs, ys, yerr=[ys - c[:, 0], c[:, 1] - ys],
                                                marker="o", capsize=3, label=label)
            axes[0][col].set_ylabel("SNR of the trained template, held-out images")
            axes[1][col].set_ylabel("AUC, held-out images")
            axes[0][col].set_title("volume observers (the voxels, before rendering)" if group == groups[1]
                                   else "observers of the displayed pair")
            for row in range(2):
                axes[row][col].set_xlabel(key)
                legend_beside(axes[row][col])
        path = f"figures/sweep_{key.replace('.', '_')}.png"
        save(fig, os.path.join(directory, path))
        made.append((f"SNR and AUC against {key}", path,
                     "Each point is a full study; one line per observer and per value of every "
                     "other swept key; whiskers: 95 % intervals. The volume observers, which see "
                     "the voxels before rendering, have their own panel."))


def short(label):
    """'display.crosstalk = 0.2, camera.eye_separation = 8.0' as 'crosstalk 0.2, eye_separation 8'."""
    parts = []
    for part in (label or "").split(", "):
        key, _, value = part.partition(" = ")
        if key:
            parts.append(f"{key.split('.')[-1]} {float(value):g}" if value else key)
    return ", ".join(parts) or "study"


def comparison_section(directory, results, made):
    comp = results.get("comparisons")
    if not comp:
        return ""
    rows = []
    forest = []  # (label, estimate, lo, hi)
    for c in comp["between_points"]:
        label = f"{c['label']} vs {c['reference_label']}: {c['observer']}"
        d = c["auc_difference"]
        forest.append((f"{short(c['label'])} - reference: {c['observer']}", d["estimate"], *d["ci"], c["paired"]))
        for measure, title in (("auc_difference", "AUC difference"), ("snr_difference", "held-out SNR difference")):
            m = c[measure]
            rows.append((label, title, ci_text(m["estimate"], m["ci"], 4), m["p_value"], m["p_holm"],
                         "paired" if c["paired"] else html.escape(c.get("unpaired_because", "unpaired"))))
    for c in comp["between_observers"]:
        point = results["points"][[p["index"] for p in results["points"]].index(c["point"])]
        label = f"{point['label'] or 'study'}: {c['observer']} vs {c['against']}"
        for measure, title in (("auc_difference", "AUC difference"), ("snr_difference", "held-out SNR difference"),
                               ("snr_ratio", "SNR ratio (stereo gain)"), ("held_out_efficiency_vs_volume", "held-out efficiency vs hotelling:volume (SNR / SNR_volume)^2")):
            if measure in c:
                m = c[measure]
                rows.append((label, title, ci_text(m["estimate"], m["ci"], 4), m.get("p_value"),
                             m.get("p_holm"), "paired (same images)"))
                if measure == "auc_difference":
                    forest.append((f"{short(point['label'])}: {c['observer']} - {c['against']}",
                                   m["estimate"], *m["ci"], True))
    if forest:
        fig, ax = plt.subplots(figsize=(10, 0.3 * len(forest) + 1.5))
        y = np.arange(len(forest))[::-1]
        for yi, (label, est, lo, hi, paired) in zip(y, forest):
            color = "#4c72b0" if paired else "#c44e52"
            ax.errorbar([est], [yi], xerr=[[est - lo], [hi - est]], fmt="o", color=color, capsize=3)
        ax.axvline(0, color="gray", ls=":")
        ax.set_yticks(y)
        ax.set_yticklabels([f[0] for f in forest], fontsize=LABEL_PT)
        ax.set_xlabel("AUC difference (95 % interval); red: unpaired")
        ax.set_title(f"reference point: {short(comp['reference']['label'])}", fontsize=9)
        save(fig, os.path.join(directory, "figures", "forest_auc.png"))
        made.append(("Differences in AUC (forest plot)", "figures/forest_auc.png",
                        "Each sweep point against the reference point, and stereo against each eye "
                        "within a point: the difference with its 95 % interval; an interval that "
                        "excludes 0 is a difference the study detects."))
    fmt = lambda p: "-" if p is None else f"{p:.3g}"
    body = "".join(f"<tr><td>{html.escape(a)}</td><td>{b}</td><td>{c}</td><td>{fmt(d)}</td>"
                   f"<td>{fmt(e)}</td><td>{f}</td></tr>" for a, b, c, d, e, f in rows)
    table = ("<table><tr><th>comparison</th><th>measure</th><th>estimate [95 % CI]</th><th>p</th>"
             f"<th>p (Holm)</th><th>pairing</th></tr>{body}</table>")
    return (f"<h2>Comparisons</h2><p>Reference point: {html.escape(comp['reference']['label'] or 'the study')}. "
            f"{html.escape(comp['method'])}. p-values are two-sided; p (Holm) applies "
            f"{html.escape(comp['multiple_testing'])}.</p>"
            f"<details{' open' if len(rows) <= 12 else ''}><summary>Every comparison ({len(rows)} rows)</summary>"
            f"{table}</details>")


def point_figures(directory, p, made):
    tag = p["directory"].replace("/", "_")
    suffix = f" ({p['label']})" if p["label"] else ""
    d = p["diagnostics"]
    units = d.get("pixel_units", "gray level fraction")

    fig, ax = plt.subplots(figsize=(4.6, 4.6))
    for o in p["observers"]:
        fpf, tpf = roc(load(directory, o["statistics"]["present"]), load(directory, o["statistics"]["absent"]))
        ax.plot(fpf, tpf, label=f"{o['name']} (AUC {o['auc']['value']:.3f})")
    ax.plot([0, 1], [0, 1], ":", color="gray")
    ax.set_xlabel("false positive fraction")
    ax.set_ylabel("true positive fraction")
    legend_beside(ax)
    path = f"figures/roc_{tag}.png"
    save(fig, os.path.join(directory, path))
    made.append(("ROC curves" + suffix, path, "Empirical ROC of the test statistics on held-out images."))

    # The paper's Fig. 3 in common units: displayed gray level fractions as gray levels (x 255,
    # the voxels' units); luminance stays in cd/m^2, which has no gray-level equivalent.
    pixel_scale, pixel_unit = (255.0, "gray levels") if units == "gray level fraction" else (1.0, units)
    fig, ax = plt.subplots(figsize=(7, 3.8))
    bars = [("voxels before S_g", d["volume_mean"], np.sqrt(d["volume_variance"]), "gray levels"),
            ("displayed pixels after S_g and S_v", pixel_scale * d["pixel_mean"],
             pixel_scale * np.sqrt(d["pixel_variance"]), pixel_unit)]
    width = 0.38
    for k, (label, mean, sd, unit) in enumerate(bars):
        xs = np.array([0, 1]) + (k - 0.5) * width
        ax.bar(xs, [mean, sd], width, label=f"{label} ({unit})", color=["#4c72b0", "#c44e52"][k])
        for xi, v in zip(xs, (mean, sd)):
            ax.annotate(f"{v:.4g}", (xi, v), ha="center", va="bottom", fontsize=LABEL_PT)
    ax.set_xticks([0, 1])
    ax.set_xticklabels(["mean", "standard deviation"])
    ax.set_ylabel("gray levels" if pixel_unit == "gray levels" else f"gray levels / {pixel_unit}")
    ax.set_title("Mean and standard deviation, before and after S_g", fontsize=10)
    legend_beside(ax)
    path = f"figures/variance_{tag}.png"
    save(fig, os.path.join(directory, path))
    made.append(("Mean and standard deviation before and after S_g (the paper's Fig. 3)" + suffix, path,
                 "Signal-absent training images: the voxels of the cube around the signal, and the "
                 "displayed pixels of the left ROI" + (" in gray levels (255 x the displayed gray "
                 "level fraction), the voxels' units" if pixel_unit == "gray levels" else
                 f" in {units}") + "."))

    fig, axes = plt.subplots(1, 2, figsize=(9, 4.3))
    for ax, key, label in ((axes[0], "covariance_left", "K of the left ROI"), (axes[1], "covariance_stereo", "K of both ROIs (stereo)")):
        k = load(directory, d[key])
        m = np.max(np.abs(k)) or 1.0
        im = ax.imshow(k, cmap="RdBu_r", vmin=-m, vmax=m)
        ax.set_title(label)
        fig.colorbar(im, ax=ax, fraction=0.046).set_label(f"covariance ({units})$^2$", fontsize=LABEL_PT)
    path = f"figures/covariance_{tag}.png"
    save(fig, os.path.join(directory, path))
    made.append(("Covariance matrices (the paper's Fig. 4)" + suffix, path,
                 f"Left: the left ROI's pixels. Right: both ROIs; the off-diagonal blocks are the "
                 f"left-right cross-covariance. Scale in ({units})^2, symmetric about 0."))

    # The example pair with the signal's projection and the observers' regions marked.
    ex = p["example"]
    fig, axes = plt.subplots(1, 2, figsize=(9, 4.8))
    for ax, eye in zip(axes, ("left", "right")):
        ax.imshow(plt.imread(os.path.join(directory, ex[eye])), cmap="gray", vmin=0, vmax=1)
        x0, y0, size = p["roi"][eye]
        ax.add_patch(plt.Rectangle((x0 - 0.5, y0 - 0.5), size, size, fill=False, color="#ffb000", lw=1.2))
        sx, sy = p["signal_pixel"][eye]
        ax.plot([sx - 0.5], [sy - 0.5], "+", color="#ff3030", ms=10)
        ax.set_title(f"{eye} eye")
        ax.axis("off")
    scale = ex.get("png_scale", 1.0)
    offset = ex.get("png_offset", 0.0)
    path = f"figures/example_{tag}.png"
    save(fig, os.path.join(directory, path))
    made.append(("Example stereo pair, as displayed" + suffix, path,
                 f"Image 0 of the signal-present class. Orange: the observers' region of interest "
                 f"in each eye; red cross: the signal centre's projection. Gray = 255 x {scale:.4g} "
                 f"x (value - {offset:.4g}), values in {ex.get('units', units)}."))
    # The same pair zoomed on the lesion, beside its noise-free rendering: the mean signal
    # through the whole chain over each eye's region of interest.
    if "mean_signal" in d:
        signal = load(directory, d["mean_signal"])  # (2, roi, roi): left, right
        fig, axes = plt.subplots(2, 2, figsize=(7.5, 7.2))
        for row, eye in enumerate(("left", "right")):
            image = plt.imread(os.path.join(directory, ex[eye]))
            x0, y0, size = p["roi"][eye]
            sx, sy = p["signal_pixel"][eye]
            half = max(size, 8)
            cx, cy = int(round(sx)), int(round(sy))
            ys = slice(max(0, cy - half), min(image.shape[0], cy + half))
            xs = slice(max(0, cx - half), min(image.shape[1], cx + half))
            ax = axes[row][0]
            ax.imshow(image[ys, xs], cmap="gray", vmin=0, vmax=1,
                      extent=(xs.start - 0.5, xs.stop - 0.5, ys.stop - 0.5, ys.start - 0.5))
            ax.add_patch(plt.Rectangle((x0 - 0.5, y0 - 0.5), size, size, fill=False, color="#ffb000", lw=1.2))
            ax.set_title(f"{eye} eye, as displayed (zoomed)", fontsize=LABEL_PT + 1)
            ax.axis("off")
            ax = axes[row][1]
            m = np.max(np.abs(signal)) or 1.0
            im = ax.imshow(signal[row], cmap="gray", vmin=-m, vmax=m,
                           extent=(x0 - 0.5, x0 + size - 0.5, y0 + size - 0.5, y0 - 0.5))
            ax.set_title(f"{eye} eye, the signal without noise", fontsize=LABEL_PT + 1)
            ax.axis("off")
            fig.colorbar(im, ax=ax, fraction=0.046).set_label(units, fontsize=LABEL_PT)
        path = f"figures/example_zoom_{tag}.png"
        save(fig, os.path.join(directory, path))
        made.append(("The example pair at the lesion, and the lesion without noise" + suffix, path,
                     "Left: the displayed example pair around the signal's projection, the observers' "
                     "region of interest in orange. Right: the signal alone over the same region, "
                     "without noise: the mean of the signal-present minus the signal-absent training "
                     f"images through the whole chain ({units}; one scale for both eyes)."))
    for key, label in (("side_by_side_parallel", "parallel viewing"), ("anaglyph", "red-cyan anaglyph")):
        made.append((f"Example stereo pair, {label}" + suffix, ex[key], "As displayed, for viewing."))

    # The mean signal through the whole chain and every observer's template, per eye; a volume
    # observer's as its central depth slice (x-y) and its central x-z plane.
    rows = [("mean signal (present - absent)", *eyes(load(directory, d["mean_signal"]), "stereo"))] if "mean_signal" in d else []
    for o in p["observers"]:
        if "template" in o:
            rows.append((f"template {o['name']}", *eyes(load(directory, o["template"]), o["view"])))
    if rows:
        fig, axes = plt.subplots(len(rows), 2, figsize=(6, 2.6 * len(rows)), squeeze=False)
        for r, (title, left, right, labels) in enumerate(rows):
            # One colour scale for both panels of a row: the eyes' weights compare directly.
            m = max(np.max(np.abs(img)) for img in (left, right) if img is not None) or 1.0
            for c, (img, eye) in enumerate(zip((left, right), labels)):
                ax = axes[r][c]
                ax.axis("off")
                if img is None:
                    continue
                im = ax.imshow(img, cmap="RdBu_r", vmin=-m, vmax=m)
                ax.set_title(f"{title}, {eye}" if right is not None else title, fontsize=LABEL_PT)
                fig.colorbar(im, ax=ax, fraction=0.046)
        path = f"figures/signal_templates_{tag}.png"
        save(fig, os.path.join(directory, path))
        made.append(("Mean signal and observer templates" + suffix, path,
                     f"Over each eye's region of interest: the mean signal-present minus the mean "
                     f"signal-absent displayed image ({units}), and each observer's trained "
                     f"template on its input (channelized ones as the sum of their channels "
                     f"weighted by the template; volume observers: the central depth slice and "
                     f"the central x-z plane of the voxel cube); one colour scale per row, "
                     f"symmetric about 0."))

    # The channels of the channelized observers, on their inputs.
    channelized = [o for o in p["observers"] if "channels" in o]
    if channelized:
        per_row = 8
        blocks = []  # (observer, images), each observer's channels in rows of per_row
        for o in channelized:
            c = load(directory, o["channels"])
            if o["kind"] == "bcho":  # (2, J D, roi, roi): left and right of each pair, every disparity
                images = [(f"{'LR'[e]} {j}", c[e, j]) for j in range(c.shape[1]) for e in (0, 1)]
            elif c.ndim == 4:  # 3D: (channels, z, y, x), the central depth slice
                images = [(f"{j}", c[j, c.shape[1] // 2]) for j in range(c.shape[0])]
            else:
                images = [(f"{j}", c[j]) for j in range(c.shape[0])]
            blocks.append((o, images))
        rows_needed = sum((len(images) + per_row - 1) // per_row for _, images in blocks)
        fig, axes = plt.subplots(rows_needed, per_row, figsize=(1.6 * per_row, 1.9 * rows_needed), squeeze=False)
        r = 0
        for o, images in blocks:
            for start in range(0, len(images), per_row):
                for k in range(per_row):
                    ax = axes[r][k]
                    ax.axis("off")
                    if start + k < len(images):
                        name, img = images[start + k]
                        m = np.max(np.abs(img)) or 1.0
                        ax.imshow(img, cmap="RdBu_r", vmin=-m, vmax=m)
                        ax.set_title(f"{o['name']} {name}" if k == 0 else name, fontsize=LABEL_PT)
                r += 1
        path = f"figures/channels_{tag}.png"
        save(fig, os.path.join(directory, path))
        made.append(("Channels of the channelized observers" + suffix, path,
                     "Each observer's channel profiles on its input, all of them, 8 to a row: "
                     "2D channels over the region of interest, 3D channels as their central depth "
                     "slice, the msCHO's channels on each depth slice, the binocular CHO's pairs "
                     "as left (L) and right (R) profiles, disparity by disparity."))


def write_page(directory, page, figures):
    """DIR/report.html, written whole."""
    def write(temp):
        with open(temp, "w") as f:
            f.write(page)
    replace_atomically(os.path.join(directory, "report.html"), write)
    print(f"report: {os.path.join(directory, 'report.html')} ({figures} figures)")


def bound_text(b):
    if not b["bounded"]:
        return "unbounded"
    high = "inf" if b["ci"][1] is None else f"{b['ci'][1]:.3f}"
    return f"{b['std_dev']:.3f} [{b['ci'][0]:.3f}, {high}]"


def estimation_report(directory, results):
    """The estimation task: RMSE and bound against the true depth per input, and the bound
    against each swept setting."""
    points = results["points"]
    figures = os.path.join(directory, "figures")
    os.makedirs(figures, exist_ok=True)
    made, rows, gain_rows, eff_rows = [], [], [], []
    for p in points:
        e = p["estimation"]
        tag = p["directory"].replace("/", "_")
        inputs = e["inputs"]
        fig, axes = plt.subplots(1, len(inputs), figsize=(4.2 * len(inputs), 3.8), squeeze=False)
        for ax, inp in zip(axes[0], inputs):
            depth = np.array([b["depth"] for b in inp["bound"]])
            for key, label, color in (("others_unknown", "bound, others unknown", "#c44e52"),
                                      ("alone", "bound, depth alone", "#dd8452")):
                sd = np.array([b[key]["std_dev"] if b[key]["bounded"] else np.nan for b in inp["bound"]])
                ax.plot(depth, sd, "-", color=color, label=label)
                low = np.array([b[key]["ci"][0] if b[key]["ci"][0] is not None else np.nan for b in inp["bound"]])
                high = np.array([b[key]["ci"][1] if b[key]["ci"][1] is not None else np.nan for b in inp["bound"]])
                ax.fill_between(depth, low, high, color=color, alpha=0.15)
            for key, label, color in (("linear", "RMSE, linear", "#4c72b0"), ("ml", "RMSE, maximum likelihood", "#55a868")):
                rmse = np.array([b[key]["rmse"] for b in inp["bound"]])
                se = np.array([b[key]["rmse_se"] for b in inp["bound"]])
                ax.errorbar(depth, rmse, yerr=2 * se, fmt="o", color=color, label=label, capsize=3)
            ax.set_xlabel("true depth, voxels")
            ax.set_ylabel("depth error (standard deviation), voxels")
            ax.set_title(inp["input"])
            ax.set_ylim(bottom=0)
        legend_beside(axes[0][-1])
        path = f"figures/estimation_{tag}.png"
        save(fig, os.path.join(directory, path))
        made.append(("Depth: bounds and estimator errors per input" + (f" ({p['label']})" if p["label"] else ""), path,
                     "Lines: the Cramer-Rao bound on depth (with the other parameters unknown, and alone) at the "
                     "reference depths, bands their intervals; points: RMSE of the linear and the maximum-likelihood "
                     "estimators on held-out images nearest each reference depth, whiskers 2 standard errors. "
                     "The bound holds for unbiased estimators: the linear one pulls towards the middle of the "
                     "range, and both know the parameters' ranges, so near the ends of the range, or where a "
                     "nuisance is poorly told within its range, an estimator may fall below it."))
        gains = e.get("stereo_gain", [])
        if gains:
            fig, ax = plt.subplots(figsize=(5.5, 3.8))
            for g, color in zip(gains, ("#4c72b0", "#c44e52")):
                depth = np.array([b["depth"] for b in g["by_depth"]])
                ratio = np.array([b["ratio"] if b["defined"] else np.nan for b in g["by_depth"]])
                low = np.array([b["ci"][0] if b["ci"][0] is not None else np.nan for b in g["by_depth"]])
                high = np.array([b["ci"][1] if b["ci"][1] is not None else np.nan for b in g["by_depth"]])
                ax.errorbar(depth, ratio, yerr=[ratio - low, high - ratio], fmt="o-", color=color,
                            label=f"stereo / {g['eye']}", capsize=3)
            ax.axhline(1.0, color="#888", lw=0.8)
            ax.set_xlabel("reference depth, voxels")
            ax.set_ylabel("bound ratio (others unknown)")
            ax.set_ylim(bottom=0)
            legend_beside(ax)
            path = f"figures/stereo_gain_{tag}.png"
            save(fig, os.path.join(directory, path))
            confidence = gains[0]["by_depth"][0]["confidence"]
            made.append(("Stereo against one eye, depth by depth" + (f" ({p['label']})" if p["label"] else ""), path,
                         "The stereo pair's bound on depth over one eye's, both with the other parameters unknown: "
                         "below 1, stereo tells depth better. Whiskers: a joint "
                         f"{100 * confidence:.3g} % interval (each bound's own interval at half the error rate), "
                         "conservative. The gain is not one number: it changes with depth."))
            for g in gains:
                for b, bound in zip(g["by_depth"],
                                    next(i for i in inputs if i["input"] == g["eye"])["bound"]):
                    ratio = "n/a" if not b["defined"] else (
                        f"{b['ratio']:.3f} [{b['ci'][0]:.3f}, " +
                        ("inf" if b["ci"][1] is None else f"{b['ci'][1]:.3f}") + "]")
                    gain_rows.append("<tr><td>{}</td><td>{}</td><td>{:.4g}</td><td>{}</td></tr>".format(
                        html.escape(p["label"] or "-"), g["eye"], b["depth"], ratio))
        for inp in inputs:
            for b in inp["bound"]:
                ml = b["ml"]
                eff_rows.append("<tr><td>{}</td><td>{}</td><td>{:.4g}</td><td>{}</td><td>{}</td><td>{}</td></tr>".format(
                    html.escape(p["label"] or "-"), inp["input"], b["depth"], bound_text(b["others_unknown"]),
                    "-" if ml["n"] < 2 else f"{ml['rmse']:.3f}, {ml['bias']:+.3f} &plusmn; {ml['bias_se']:.3f} (n = {ml['n']})",
                    "-" if not ml["efficiency"] else f"{ml['efficiency']:.3f}"))
        mid = len(e["reference_depths"]) // 2
        for inp in inputs:
            b = inp["bound"][mid]
            rows.append("<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.3g}</td><td>{}</td><td>{}</td><td>{:.3f} ({:+.3f})</td><td>{:.3f} ({:+.3f})</td></tr>".format(
                html.escape(p["label"] or "-"), inp["input"], inp["dimension"], b["depth"], bound_text(b["alone"]),
                bound_text(b["others_unknown"]), inp["linear"]["rmse"], inp["linear"]["bias"],
                inp["ml"]["rmse"], inp["ml"]["bias"]))
    for sweep in results.get("sweep", []):
        key = sweep["key"]
        fig, ax = plt.subplots(figsize=(5.5, 3.8))
        names = [i["input"] for i in points[0]["estimation"]["inputs"]]
        for n in names:
            xs, ys = [], []
            for p in points:
                inp = next(i for i in p["estimation"]["inputs"] if i["input"] == n)
                b = inp["bound"][len(inp["bound"]) // 2]["others_unknown"]
                xs.append(p["parameters"][key])
                ys.append(b["std_dev"] if b["bounded"] else np.nan)
            ax.plot(xs, ys, "o-", label=n)
        ax.set_xlabel(key)
        ax.set_ylabel("depth bound (others unknown), voxels")
        legend_beside(ax)
        path = f"figures/estimation_sweep_{key.replace('.', '_')}.png"
        save(fig, os.path.join(directory, path))
        made.append((f"Depth bound against {key}", path, "At the middle reference depth; unbounded points are left out."))
    sections = "\n".join(
        f"<h2>{html.escape(t)}</h2>\n<img src=\"{html.escape(src)}\" alt=\"{html.escape(t)}\">"
        f"\n<p>{html.escape(cap)}</p>" for t, src, cap in made)
    page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>stereobs estimation study</title>
<style>{STYLE}</style></head>
<body>{estimation_header(results)}
{warnings_box(results)}
<table><tr><th>point</th><th>input</th><th>dim</th><th>reference depth</th>
<th>bound on depth alone [95 % CI], voxels</th><th>bound with the other parameters unknown [95 % CI]</th>
<th>RMSE (bias), linear estimator</th><th>RMSE (bias), maximum-likelihood estimator</th></tr>
{''.join(rows)}</table>
<h2>Stereo against one eye, by reference depth</h2>
<table><tr><th>point</th><th>eye</th><th>reference depth</th><th>bound ratio stereo / eye [joint interval]</th></tr>
{''.join(gain_rows)}</table>
<h2>The maximum-likelihood estimator by reference depth</h2>
<p>Test images nearest each reference depth; efficiency is the bound (others unknown) squared over the mean squared error.</p>
<table><tr><th>point</th><th>input</th><th>reference depth</th><th>bound, others unknown</th><th>RMSE, bias</th><th>efficiency</th></tr>
{''.join(eff_rows)}</table>
{sections}
{folded("Configuration", "<pre>" + html.escape(results['config_toml']) + "</pre>")}
</body></html>
"""
    write_page(directory, page, len(made))


def estimation_header(results):
    points = results["points"]
    return (f"<h1>stereobs estimation study: depth</h1>\n<p class=\"meta\">Saved "
            f"{html.escape(results.get('saved_at', 'n/a'))} by stereobs "
            f"{html.escape(results['software']['version'])}; seed "
            f"{html.escape(str(config_value(results, 'study.seed', '?')))}; {len(points)} point(s), "
            f"{results['images']} images rendered; {'complete' if results['complete'] else 'INCOMPLETE'}, "
            f"{results['seconds']:.1f} s on {results['threads']} threads.</p>")


STYLE = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;line-height:1.4}
img{max-width:100%;height:auto}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 8px}
pre{white-space:pre-wrap;overflow-wrap:anywhere;background:#f6f6f6;padding:.6em}
.meta{color:#444}.warnings{background:#fff4e0;border:1px solid #e0a040;padding:.4em 1em}
.verdict li{margin:.3em 0}details{margin:1em 0}summary{cursor:pointer;font-weight:bold}"""


def config_value(results, key, default=None):
    node = results.get("config", {})
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return default
        node = node[part]
    return node


def header(results, title):
    """The page's title and what a reader of a paper asks first: when, which software, which
    seed, how many images."""
    points = results["points"]
    first = points[0]
    counts = ""
    if first.get("observers"):
        o = first["observers"][0]
        counts = (f"; each point trains on {o['train']['absent']} + {o['train']['present']} and "
                  f"tests on {o['test']['absent']} + {o['test']['present']} images (absent + present)")
    per_class = config_value(results, "study.images_per_class")
    return (f"<h1>{html.escape(title)}</h1>\n<p class=\"meta\">Saved {html.escape(results.get('saved_at', 'n/a'))}"
            f" by stereobs {html.escape(results['software']['version'])}; seed "
            f"{html.escape(str(config_value(results, 'study.seed', '?')))}; {len(points)} point(s), "
            f"{results['images']} images in all"
            + (f", {per_class} per class per point" if per_class is not None else "") + counts +
            f"; {'complete' if results['complete'] else 'INCOMPLETE'}, {results['seconds']:.1f} s on "
            f"{results['threads']} threads.</p>")


def warnings_box(results):
    w = results.get("warnings", [])
    if not w:
        return ""
    items = [f"<li>{html.escape(x)}</li>" for x in w]
    more = (f"<details><summary>{len(items) - 2} more</summary><ul>{''.join(items[2:])}</ul></details>"
            if len(items) > 2 else "")
    return ("<div class=\"warnings\"><p><b>Warnings</b> (the results may mislead without them):</p><ul>"
            + "".join(items[:2]) + "</ul>" + more + "</div>")


def interval(m, digits=3, signed=False):
    f = f"{{:{'+' if signed else ''}.{digits}f}}"
    return f"{f.format(m['estimate'])} [{f.format(m['ci'][0])}, {f.format(m['ci'][1])}]"


def direction(m, better, worse):
    """The interval's word, and whether Holm's adjustment over the study's hypotheses keeps it."""
    lo, hi = m["ci"]
    word = better if lo > 0 else worse if hi < 0 else "no difference shown"
    if word != "no difference shown" and m.get("p_holm", 0) >= 1 - m.get("confidence", 0.95):
        word += f" by its interval, not after Holm's adjustment (p = {m['p_holm']:.2g})"
    elif "p_holm" in m:
        word += f" (p = {m['p_holm']:.2g} after Holm's adjustment)"
    return word


def verdict_section(results):
    """One plain sentence per comparison the study made, the answer first."""
    comp = results.get("comparisons") or {}
    points = {p["index"]: p for p in results["points"]}
    items = []
    for c in comp.get("between_observers", []):
        if "snr_ratio" not in c:
            continue  # efficiencies against hotelling:volume: in the comparisons table
        p = points.get(c["point"])
        where = f"{p['label']}: " if p and p["label"] else ""
        kind = c["observer"].split(":")[0]
        eye = c["against"].split(":")[1]
        auc = c["auc_difference"]
        verdict = direction(auc, "stereo detects better", "stereo detects worse")
        items.append(f"{html.escape(where)}stereo against the {html.escape(eye)} eye "
                     f"({html.escape(kind)}): AUC {interval(auc, signed=True)}; the held-out SNR ratio "
                     f"{interval(c['snr_ratio'], 2)} &mdash; <b>{verdict}</b>.")
    for c in comp.get("between_points", []):
        if c.get("identical_statistics"):
            continue  # the same statistics on both sides: no test
        auc, snr = c["auc_difference"], c["snr_difference"]
        verdict = direction(auc, "the AUC is higher than at the reference",
                            "the AUC is lower than at the reference")
        items.append(f"{html.escape(c['label'])} against {html.escape(c['reference_label'])}, "
                     f"{html.escape(c['observer'])}: AUC {interval(auc, signed=True)}; the held-out SNR "
                     f"{interval(snr, signed=True)} &mdash; <b>{verdict}</b>"
                     + ("" if c.get("paired", True) else " (unpaired: " + html.escape(c.get("unpaired_because", "")) + ")") + ".")
    if not items:
        return "<h2>Verdict</h2><p>This study made no comparison (one point, no stereo and eye observers).</p>"
    shown = 12
    head = "".join(f"<li>{i}</li>" for i in items[:shown])
    rest = "".join(f"<li>{i}</li>" for i in items[shown:])
    return ("<h2>Verdict</h2><p>Each comparison with its 95 % interval; a difference is shown when its "
            "interval excludes 0.</p><ul class=\"verdict\">" + head + "</ul>"
            + (f"<details><summary>{len(items) - shown} more comparisons</summary><ul class=\"verdict\">"
               f"{rest}</ul></details>" if rest else ""))


def sections_html(made):
    return "\n".join(
        f"<h2>{html.escape(t)}</h2>\n<img src=\"{html.escape(src)}\" alt=\"{html.escape(t)}\">"
        f"\n<p>{html.escape(cap)}</p>" for t, src, cap in made)


def folded(summary, body, open_=False):
    return f"<details{' open' if open_ else ''}><summary>{html.escape(summary)}</summary>{body}</details>"


def read_csv(path):
    import csv
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def search_report(directory, results):
    """The search task: LROC curves, the errors of detected lesions' marks, and the candidate
    grid drawn on the example pair, per point; a table of every observer's figures."""
    points = results["points"]
    os.makedirs(os.path.join(directory, "figures"), exist_ok=True)
    made, rows = [], []
    for p in points:
        tag = p["directory"].replace("/", "_")
        label = f" ({p['label']})" if p["label"] else ""
        s = p["search"]
        curves = read_csv(os.path.join(directory, p["files"]["lroc_curves"]))
        fig, ax = plt.subplots(figsize=(5.5, 4.2))
        for o in p["observers"]:
            pts = [(float(r["fpf"]), float(r["tpf"])) for r in curves if r["observer"] == o["name"]]
            ax.step([a for a, _ in pts], [b for _, b in pts], where="post",
                    label=f"{o['name']} ({o['lroc']['area']:.3f})")
        ax.plot([0, 1], [0, 0], color="#888", lw=0.6)
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_xlabel("false-positive fraction")
        ax.set_ylabel("fraction of lesions detected and localized")
        legend_beside(ax)
        path = f"figures/lroc_{tag}.png"
        save(fig, os.path.join(directory, path))
        made.append(("LROC curves" + label, path,
                     "Each observer's empirical LROC curve; its area in the legend. A mark localizes the lesion "
                     f"within {s['lateral_tolerance']:.3g} voxels laterally and, for the stereo pair and the "
                     f"volume, {s['depth_tolerance']:.3g} voxels in depth; one eye is scored laterally only."))
        errors = read_csv(os.path.join(directory, p["files"]["mark_errors"]))
        names = [o["name"] for o in p["observers"]]
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
        for n in names:
            lat = [float(r["lateral_error"]) for r in errors if r["observer"] == n]
            dep = [float(r["depth_error"]) for r in errors if r["observer"] == n]
            if lat:
                axes[0].hist(lat, bins=20, histtype="step", label=n)
                axes[1].hist(dep, bins=20, histtype="step", label=n)
        axes[0].set_xlabel("lateral distance of the mark from the lesion, voxels")
        axes[1].set_xlabel("depth error of the mark (mark - lesion), voxels")
        for ax in axes:
            ax.set_ylabel("lesions")
        legend_beside(axes[1])
        path = f"figures/mark_errors_{tag}.png"
        save(fig, os.path.join(directory, path))
        fpf = p["observers"][0]["detected"]["fpf"]
        made.append(("Errors of the marks of detected lesions" + label, path,
                     f"Present test images rated above the threshold at false-positive fraction {fpf:.3g}."))
        cands = read_csv(os.path.join(directory, p["files"]["candidates"]))
        from matplotlib import image as mpimg
        fig, axes = plt.subplots(1, 2, figsize=(10, 5))
        for ax, eye in zip(axes, ("left", "right")):
            ax.imshow(mpimg.imread(os.path.join(directory, p["example"][eye])), cmap="gray")
            z = np.array([float(c["z"]) for c in cands])
            sc = ax.scatter([float(c[eye + "_px"]) - 0.5 for c in cands],
                            [float(c[eye + "_py"]) - 0.5 for c in cands], c=z, s=4, cmap="viridis")
            ax.set_title(eye + " eye")
            ax.set_axis_off()
        fig.colorbar(sc, ax=list(axes), label="candidate depth, voxels", shrink=0.7)
        path = f"figures/candidates_{tag}.png"
        save(fig, os.path.join(directory, path))
        lesion = p["example"]["lesion"]
        made.append(("The candidate grid on the example pair" + label, path,
                     f"{s['candidates']} candidate locations ({s['candidate_depths']} depths) projected into "
                     "each eye, colored by depth, on present image 0 as displayed (its lesion at voxel "
                     f"({lesion[0]:.1f}, {lesion[1]:.1f}, {lesion[2]:.1f}))."))
        for o in p["observers"]:
            d = o["detected"]
            rows.append("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3f}</td>"
                        "<td>{:.3f}</td><td>{:.3f}</td><td>{}</td></tr>".format(
                            html.escape(p["label"] or "-"), html.escape(o["name"]),
                            ci_text(o["lroc"]["area"], o["lroc"]["ci"]),
                            ci_text(o["lroc_lateral"]["area"], o["lroc_lateral"]["ci"]),
                            ci_text(o["roc"]["area"], o["roc"]["ci"]),
                            ci_text(o["afroc"]["area"], o["afroc"]["ci"]), o["pcl_all"],
                            o["lateral_correct"], o["depth_correct"],
                            "-" if d["depth_error"]["n"] == 0 else
                            f"{d['depth_error']['rms']:.2f} (n = {d['depth_error']['n']})"))
    within = "".join(
        "<tr><td>{}</td><td>{} - {}</td><td>{}</td><td>{:.3g}</td></tr>".format(
            c["point"], html.escape(c["a"]), html.escape(c["b"]),
            ci_text(c["lroc_area"]["difference"], c["lroc_area"]["ci"]), c["lroc_p_holm"])
        for c in results.get("comparisons", {}).get("within_points", []))
    sections = "\n".join(
        f"<h2>{html.escape(t)}</h2>\n<img src=\"{html.escape(src)}\" alt=\"{html.escape(t)}\">"
        f"\n<p>{html.escape(cap)}</p>" for t, src, cap in made)
    page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>stereobs search study</title>
<style>{STYLE}</style></head>
<body>{estimation_header(results).replace("estimation study: depth", "search study: detection and localization")}
{warnings_box(results)}
<table><tr><th>point</th><th>observer</th><th>LROC area [95 % CI]</th><th>LROC area, lateral localization</th>
<th>ROC area of the highest rating</th><th>AFROC area</th><th>PCL(1)</th><th>lateral correct</th>
<th>depth correct</th><th>depth error RMS of detected lesions, voxels</th></tr>
{''.join(rows)}</table>
<h2>Stereo against one eye (lateral localization)</h2>
<table><tr><th>point</th><th>observers</th><th>LROC area difference [95 % CI]</th><th>p (Holm)</th></tr>
{within}</table>
{sections}
{folded("Configuration", "<pre>" + html.escape(results['config_toml']) + "</pre>")}
</body></html>
"""
    write_page(directory, page, len(made))


def main(directory):
    with open(os.path.join(directory, "results.json")) as f:
        results = json.load(f)
    points = results["points"]
    if not points:
        raise SystemExit("no finished points in results.json")
    if results.get("task") == "estimation":
        return estimation_report(directory, results)
    if results.get("task") == "search":
        return search_report(directory, results)
    figures = os.path.join(directory, "figures")
    os.makedirs(figures, exist_ok=True)
    summary, sweeps, forest = [], [], []
    observer_summary(directory, points, figures, summary)
    sweep_plots(directory, results, points, sweeps)
    comparisons = comparison_section(directory, results, forest)
    per_point = []
    for p in points:
        made = []
        point_figures(directory, p, made)
        per_point.append((p, made))

    rows = []
    for p in points:
        for o in p["observers"]:
            rows.append(
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3f}</td><td>{}</td><td>{}</td></tr>".format(
                    html.escape(p["label"] or "-"), html.escape(o["name"]), o["dimension"],
                    ci_text(o["snr"]["corrected"], o["snr"]["ci"])
                    + (" (held-out)" if o["snr"].get("correction") == "held-out" else ""),
                    ci_text(o["snr_held_out"]["value"], o["snr_held_out"]["ci"]),
                    ci_text(o["auc"]["value"], o["auc"]["ci"]), o["auc_from_snr"],
                    f"{o['efficiency_ideal']:.3f}" if "efficiency_ideal" in o else "-",
                    f"{o['efficiency_held_out']:.3f}" if "efficiency_held_out" in o else "-"))
    failed = "".join(f"<li>{html.escape(f['label'] or 'point ' + str(f['index']))}: {html.escape(f['error'])}</li>"
                     for f in results.get("failed_points", []))
    table = f"""<table><tr><th>point</th><th>observer</th><th>dim</th>
<th>SNR of the ideal template, bias-corrected [95 % CI]</th>
<th>SNR of the trained template on held-out images [95 % CI]</th>
<th>AUC on held-out images [95 % CI]</th>
<th>AUC a Gaussian statistic with the held-out SNR would have</th>
<th>ideal efficiency (corrected ideal SNR / that of the Hotelling observer on the same input)^2</th>
<th>held-out efficiency (held-out SNR / that of the Hotelling observer on the same input)^2</th></tr>
{''.join(rows)}</table>"""
    point_html = []
    for k, (p, made) in enumerate(per_point):
        title = "Figures of " + (p["label"] or "the study")
        point_html.append(folded(title, sections_html(made), open_=(k == 0)))
    page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>stereobs study</title>
<style>{STYLE}</style></head>
<body>{header(results, "stereobs study")}
{warnings_box(results)}
{'<p>Failed points:</p><ul>' + failed + '</ul>' if failed else ''}
{verdict_section(results)}
{sections_html(sweeps)}
{sections_html(summary)}
{sections_html(forest)}
{folded(f"Every observer at every point ({len(rows)} rows)", table, open_=len(rows) <= 12)}
{comparisons}
{''.join(point_html)}
{folded("Configuration", "<pre>" + html.escape(results['config_toml']) + "</pre>")}
</body></html>
"""
    write_page(directory, page, len(summary) + len(sweeps) + len(forest) + sum(len(m) for _, m in per_point))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    main(sys.argv[1])
