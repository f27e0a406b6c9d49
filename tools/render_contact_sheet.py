#!/usr/bin/env python3
"""Contact sheet of a synthetic choreographer corpus: one row per clip, a top view of the path and six
stick-figure frames seen from the audience (slightly from the side).

    freetalker synth --out /tmp/sheet --clips 29 --seed 3 --positions
    freetalker synth --out /tmp/sheet-speech --clips 2 --seed 5 --speech-fraction 1 --positions
    /usr/bin/python3 tools/render_contact_sheet.py /tmp/sheet /tmp/sheet-speech --out docs/images/choreographer_contact_sheet.png

A converted dataset works the same way (its positions are decoded from the stored features; without a
labels.json each row is titled by its clip id):

    freetalker convert bvh ../shared/data/100style/*.bvh --out /tmp/100style --positions
    /usr/bin/python3 tools/render_contact_sheet.py /tmp/100style --out docs/images/contact_100style.png \
        --title "100STYLE (CC BY 4.0), retargeted to SMPL-X by freetalker convert bvh"

Needs numpy and matplotlib (Debian: python3-numpy python3-matplotlib). Reads labels.json (optional),
dataset.json and positions/<id>.npy (T x 165 world joint positions, Y up, subject facing +Z, subject's
left = +X).
"""
import argparse
import json
import os

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# SMPL-X parents of the 55 joints (skeleton.h order).
PARENTS = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 15, 15, 15,
           20, 25, 26, 20, 28, 29, 20, 31, 32, 20, 34, 35, 20, 37, 38,
           21, 40, 41, 21, 43, 44, 21, 46, 47, 21, 49, 50, 21, 52, 53]
LEFT = {1, 4, 7, 10, 13, 16, 18, 20} | set(range(25, 40))
RIGHT = {2, 5, 8, 11, 14, 17, 19, 21} | set(range(40, 55))
VIEW_YAW = np.radians(-40.0)  # the camera stands in the audience a little to the subject's right


def colour(j):
    return "#2166ac" if j in LEFT else "#b2182b" if j in RIGHT else "#333333"


def project(p):
    """World (x, y, z) -> image (u, v) for a camera at +Z looking back at the subject."""
    c, s = np.cos(VIEW_YAW), np.sin(VIEW_YAW)
    return p[..., 0] * c + p[..., 2] * s, p[..., 1]


def load(folders):
    rows = []
    for folder in folders:
        manifest = {c["id"]: c for c in json.load(open(os.path.join(folder, "dataset.json")))["clips"]}
        labels_file = os.path.join(folder, "labels.json")
        if os.path.exists(labels_file):
            labels = json.load(open(labels_file))["clips"]
        else:  # a converted dataset: every clip that has positions, titled by its id
            labels = [{"id": i, "action": i} for i in sorted(manifest)
                      if os.path.exists(os.path.join(folder, "positions", i + ".npy"))]
        for label in labels:
            pos = np.load(os.path.join(folder, "positions", label["id"] + ".npy")).reshape(-1, 55, 3)
            caption = (manifest[label["id"]].get("captions") or [""])[0]
            if not caption and "speech" in label:
                caption = "(speech) \u201c" + " ".join(label["speech"]["text"].split()[:7]) + " \u2026\u201d"
            rows.append((label["action"], caption, pos))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folders", nargs="+", help="dataset folders written with --positions")
    ap.add_argument("--out", required=True)
    ap.add_argument("--frames", type=int, default=6)
    ap.add_argument("--title", default="FreeTalker procedural choreographer: one clip per action.",
                    help="what the sheet shows (the legend of the drawing follows it)")
    args = ap.parse_args()
    rows = load(args.folders)
    k = args.frames
    blocks = 2  # actions side by side, so the sheet is not one endless column
    per = (len(rows) + blocks - 1) // blocks
    height = 2.15 * per + 0.6
    fig = plt.figure(figsize=(blocks * (1.8 + 1.15 * k), height), dpi=64)
    top = 1 - 0.55 / height  # room for the legend line and the first row's titles, whatever the row count
    ratios = ([1.6] + [1] * k + [0.25]) * blocks
    grid = fig.add_gridspec(per, (k + 2) * blocks, width_ratios=ratios, hspace=0.45, wspace=0.02, top=top, bottom=0.01,
                            left=0.01, right=0.99)
    for index, (action, caption, pos) in enumerate(rows):
        r, col0 = index % per, (index // per) * (k + 2)
        # Top view of the pelvis path (audience at the bottom, subject's left on the right) + facing arrows.
        ax = fig.add_subplot(grid[r, col0])
        path = pos[:, 0, :]
        ax.plot(path[:, 0], path[:, 2], color="#999999", lw=1)
        for t in np.linspace(0, len(pos) - 1, 4).astype(int):
            across = pos[t, 1] - pos[t, 2]
            face = np.cross(across, [0, 1, 0])
            face = 0.25 * face / (np.linalg.norm(face) + 1e-9)
            ax.annotate("", xy=(path[t, 0] + face[0], path[t, 2] + face[2]), xytext=(path[t, 0], path[t, 2]),
                        arrowprops=dict(arrowstyle="->", color="#444444", lw=1))
        ax.plot(path[0, 0], path[0, 2], "o", color="#1b7837", ms=4)
        cx, cz = path[:, 0].mean(), path[:, 2].mean()
        half = max(0.6, 0.6 * np.ptp(path[:, 0]) + 0.3, 0.6 * np.ptp(path[:, 2]) + 0.3)
        ax.set_xlim(cx - half, cx + half)
        ax.set_ylim(cz + half, cz - half)  # +Z (toward the audience) points down
        ax.set_aspect("equal")
        ax.set_xticks([]), ax.set_yticks([])
        ax.set_title(action, fontsize=11, loc="left", fontweight="bold")
        wrapped = caption if len(caption) < 34 else caption[:caption.rfind(" ", 0, 34)] + "\n" + caption[caption.rfind(" ", 0, 34) + 1:][:34]
        ax.text(0.0, -0.06, wrapped, transform=ax.transAxes, fontsize=8, va="top")
        for c, t in enumerate(np.linspace(0, len(pos) - 1, k).round().astype(int)):
            ax = fig.add_subplot(grid[r, col0 + 1 + c])
            u, v = project(pos[t])
            u = u - u[0]
            for j in range(1, 55):
                p = PARENTS[j]
                ax.plot([u[p], u[j]], [v[p], v[j]], color=colour(j), lw=0.7 if j >= 25 else 2.2, solid_capstyle="round")
            ax.plot(u[15], v[15] + 0.08, "o", ms=8, mfc="white", mec="#333333")
            ax.axhline(0, color="#bbbbbb", lw=0.8)
            ax.set_xlim(-0.75, 0.75)
            ax.set_ylim(-0.05, 2.0)
            ax.set_aspect("equal")
            ax.axis("off")
            ax.text(0.5, -0.01, f"{t / 20:.1f} s", transform=ax.transAxes, fontsize=7, ha="center", va="top", color="#777777")
    fig.text(0.01, 1 - 0.12 / height, args.title + " Stick figures seen from the audience, "
             "a little from the subject's right (subject's left side blue, right side red); top view: audience below, "
             "green dot = start, arrows = facing.", fontsize=10, va="bottom", wrap=True)
    fig.savefig(args.out, bbox_inches="tight")
    print(f"{args.out}: {len(rows)} clips x {k} frames")


if __name__ == "__main__":
    main()
