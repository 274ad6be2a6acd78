#!/usr/bin/python3
"""Plots DIR/profile.png from DIR/profile.json (written by stereobs display-profile --out DIR):
each eye's luminance response, each eye's crosstalk surface (leakage luminance over intended and
unintended gray level) and the crosstalk's scale over the screen's height.

Usage: /usr/bin/python3 scripts/plot_display_profile.py DIR
Needs Debian's python3-numpy and python3-matplotlib.
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from report import replace_atomically  # noqa: E402  (one way of writing a file whole)


def main(directory):
    with open(os.path.join(directory, "profile.json")) as f:
        p = json.load(f)
    gray, axis = np.array(p["gray"]), np.array(p["surface_gray"])
    fig, axes = plt.subplots(1, 4, figsize=(18, 4.2))
    for eye, color in (("left", "#4c72b0"), ("right", "#c44e52")):
        axes[0].semilogy(gray, p["luminance"][eye], color=color, label=f"{eye} eye")
    axes[0].set_xlabel("gray level (fraction of the top level)")
    axes[0].set_ylabel("luminance at the screen, cd/m$^2$")
    axes[0].legend()
    axes[0].set_title("luminance response")
    leakage = {eye: np.array(p["leakage"][eye]) for eye in ("left", "right")}
    m = max(np.max(np.abs(v)) for v in leakage.values()) or 1.0
    for ax, eye in zip(axes[1:3], ("left", "right")):
        im = ax.imshow(leakage[eye], origin="lower", extent=[0, 1, 0, 1], cmap="RdBu_r", vmin=-m, vmax=m)
        ax.set_xlabel("gray level of the other eye's image (unintended)")
        ax.set_ylabel(f"gray level of the {eye} eye's image (intended)")
        ax.set_title(f"leakage into the {eye} eye")
        fig.colorbar(im, ax=ax, fraction=0.046).set_label("cd/m$^2$ (negative: less light)")
    for eye, color in (("left", "#4c72b0"), ("right", "#c44e52")):
        axes[3].plot(axis, p["row_scale"][eye], color=color, label=f"{eye} eye")
    axes[3].set_xlabel("screen row (0 top, 1 bottom)")
    axes[3].set_ylabel("crosstalk scale")
    axes[3].set_ylim(bottom=0)
    axes[3].legend()
    axes[3].set_title("crosstalk over the screen's height")
    fig.suptitle(p["name"], fontsize=11)
    fig.tight_layout()
    path = os.path.join(directory, "profile.png")
    replace_atomically(path, lambda temp: fig.savefig(temp, dpi=100, format="png"))
    plt.close(fig)
    print(f"plots: {path}")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    main(sys.argv[1])
