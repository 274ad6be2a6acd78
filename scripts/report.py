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
    replace_atomically(path, lambda temp: fig.savefig(temp, dpi=110, format="png"))
    plt.close(fig)


def main(directory):
    with open(os.path.join(directory, "results.json")) as f:
        results = json.load(f)
    points = results["points"]
    if not points:
        raise SystemExit("no finished points in results.json")
    figures = os.path.join(directory, "figures")
    os.makedirs(figures, exist_ok=True)
    made = []  # (title, relative path, caption)

    # SNR and AUC per observer with intervals, first point.
    p0 = points[0]
    names = [o["name"] for o in p0["observers"]]
    snr = np.array([o["snr"]["corrected"] for o in p0["observers"]])
    snr_ci = np.array([o["snr"]["ci"] for o in p0["observers"]])
    auc = np.array([o["auc"]["value"] for o in p0["observers"]])
    auc_ci = np.array([o["auc"]["ci"] for o in p0["observers"]])
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    x = np.arange(len(names))
    axes[0].bar(x, snr, yerr=[snr - snr_ci[:, 0], snr_ci[:, 1] - snr], capsize=4, color="#4c72b0")
    axes[0].set_ylabel("SNR (bias-corrected)")
    axes[1].bar(x, auc, yerr=[auc - auc_ci[:, 0], auc_ci[:, 1] - auc], capsize=4, color="#dd8452")
    axes[1].set_ylabel("AUC (held-out images)")
    axes[1].set_ylim(0.5, 1.0)
    for ax in axes:
        ax.set_xticks(x)
        ax.set_xticklabels(names, rotation=30, ha="right")
    title = "SNR and AUC per observer" + (f" ({p0['label']})" if p0["label"] else "")
    save(fig, os.path.join(figures, "snr_auc.png"))
    made.append((title, "figures/snr_auc.png", "Bars: estimates; whiskers: 95 % intervals "
                 "(exact noncentral-F interval for SNR, DeLong for AUC)."))

    # SNR against each swept parameter.
    for sweep in results["sweep"]:
        key = sweep["key"]
        fig, ax = plt.subplots(figsize=(6.5, 4))
        for i, name in enumerate(names):
            xs, ys, lo, hi = [], [], [], []
            for p in points:
                o = p["observers"][i]
                xs.append(p["parameters"][key])
                ys.append(o["snr"]["corrected"])
                lo.append(o["snr"]["ci"][0])
                hi.append(o["snr"]["ci"][1])
            order = np.argsort(xs)
            xs, ys, lo, hi = (np.array(v)[order] for v in (xs, ys, lo, hi))
            ax.errorbar(xs, ys, yerr=[ys - lo, hi - ys], marker="o", capsize=3, label=name)
        ax.set_xlabel(key)
        ax.set_ylabel("SNR (bias-corrected)")
        ax.legend(fontsize=7)
        path = f"figures/sweep_{key.replace('.', '_')}.png"
        save(fig, os.path.join(directory, path))
        made.append((f"SNR against {key}", path, "Each point is a full study; whiskers: 95 % intervals."))

    # ROC curves and the paper's Fig. 3 and 4, per point.
    for p in points:
        tag = p["directory"].replace("/", "_")
        suffix = f" ({p['label']})" if p["label"] else ""
        fig, ax = plt.subplots(figsize=(4.6, 4.6))
        for o in p["observers"]:
            present = np.load(os.path.join(directory, o["statistics"]["present"]))
            absent = np.load(os.path.join(directory, o["statistics"]["absent"]))
            fpf, tpf = roc(present, absent)
            ax.plot(fpf, tpf, label=f"{o['name']} (AUC {o['auc']['value']:.3f})")
        ax.plot([0, 1], [0, 1], ":", color="gray")
        ax.set_xlabel("false positive fraction")
        ax.set_ylabel("true positive fraction")
        ax.legend(fontsize=7, loc="lower right")
        path = f"figures/roc_{tag}.png"
        save(fig, os.path.join(directory, path))
        made.append(("ROC curves" + suffix, path, "Empirical ROC of the test statistics on held-out images."))

        d = p["diagnostics"]
        fig, ax = plt.subplots(figsize=(5, 3.5))
        before, after = d["volume_variance"], d["pixel_variance"] * 255.0 ** 2
        ax.bar(["voxels before S_g", "pixels after S_g"], [before, after], color=["#55a868", "#c44e52"])
        ax.set_ylabel("variance (gray levels$^2$)")
        ax.set_yscale("log")
        ax.set_title(f"mean {d['volume_mean']:.1f} before, {255 * d['pixel_mean']:.1f} after")
        path = f"figures/variance_{tag}.png"
        save(fig, os.path.join(directory, path))
        made.append(("Mean and variance before and after S_g (the paper's Fig. 3)" + suffix, path,
                     "Signal-absent training images; after S_g in rendered units times 255."))

        fig, axes = plt.subplots(1, 2, figsize=(9, 4.3))
        for ax, key, label in ((axes[0], "covariance_left", "K of g_l"), (axes[1], "covariance_stereo", "K of L_g (stereo)")):
            k = np.load(os.path.join(directory, d[key]))
            m = np.max(np.abs(k)) or 1.0
            im = ax.imshow(k, cmap="RdBu_r", vmin=-m, vmax=m)
            ax.set_title(label)
            fig.colorbar(im, ax=ax, fraction=0.046)
        path = f"figures/covariance_{tag}.png"
        save(fig, os.path.join(directory, path))
        made.append(("Covariance matrices (the paper's Fig. 4)" + suffix, path,
                     "Left: the left ROI's pixels. Right: both ROIs; the off-diagonal blocks are the "
                     "left-right cross-covariance."))

        for key, label in (("side_by_side_parallel", "parallel viewing"), ("anaglyph", "red-cyan anaglyph")):
            made.append((f"Example stereo pair, {label}" + suffix, p["example"][key],
                         "Image 0 of the signal-present class, as displayed."))

    rows = []
    for p in points:
        for o in p["observers"]:
            rows.append(
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.3f} [{:.3f}, {:.3f}]</td>"
                "<td>{:.3f} [{:.3f}, {:.3f}]</td><td>{:.3f}</td></tr>".format(
                    html.escape(p["label"] or "-"), html.escape(o["name"]), o["dimension"],
                    o["snr"]["corrected"], *o["snr"]["ci"], o["auc"]["value"], *o["auc"]["ci"],
                    o["auc_from_snr"]))
    sections = "\n".join(
        f"<h2>{html.escape(t)}</h2>\n<img src=\"{html.escape(src)}\" alt=\"{html.escape(t)}\">"
        f"\n<p>{html.escape(cap)}</p>" for t, src, cap in made)
    page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>stereobs study</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:2em auto}}img{{max-width:100%}}
table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:3px 8px}}</style></head>
<body><h1>stereobs study</h1>
<p>{len(points)} study point(s), {'complete' if results['complete'] else 'INCOMPLETE'},
{results['seconds']:.1f} s on {results['threads']} threads, stereobs {html.escape(results['software']['version'])}.</p>
<table><tr><th>point</th><th>observer</th><th>dim</th><th>SNR (corrected) [95 % CI]</th>
<th>AUC [95 % CI]</th><th>Phi(SNR_t / sqrt 2)</th></tr>
{''.join(rows)}</table>
{sections}
<h2>Configuration</h2><pre>{html.escape(results['config_toml'])}</pre>
</body></html>
"""
    def write_page(temp):
        with open(temp, "w") as f:
            f.write(page)
    replace_atomically(os.path.join(directory, "report.html"), write_page)
    print(f"report: {os.path.join(directory, 'report.html')} ({len(made)} figures)")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    main(sys.argv[1])
