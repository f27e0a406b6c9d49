#!/usr/bin/env python3
"""Loss curve of a FreeTalker model file's training record (the `training` section of its manifest).

    /usr/bin/python3 tools/plot_training_loss.py MODEL.ftm --out loss.png [--run-ends 5522,6522,…]

A run that stops off a multiple of log_every logs its last, shorter interval too, so a model trained in
phases has more losses than steps / log_every. The record's loss_steps place each loss; a record written
before they were kept needs the steps its runs ended at (--run-ends; docs/MODEL.md names the default
model's), or the plot refuses rather than draw the curve on the wrong steps. A change of noise schedule
(schedule_changes) is marked, since the loss jumps there, and so are a change of text gain
(text_gain_changes) and of the output skip's gain (output_skip_changes).

Needs numpy and matplotlib (Debian: python3-numpy python3-matplotlib).
"""
import argparse
import json

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def logged_steps(training, losses, every, run_ends, path):
    """The step each loss was logged at."""
    if len(training.get("loss_steps", [])) == len(losses):
        return np.array(training["loss_steps"])
    last = training.get("step", len(losses) * every)
    ends = [int(s) for s in run_ends.split(",")] if run_ends else []
    steps = sorted(set(range(every, last + 1, every)) | {s for s in ends + [last] if s % every})
    if len(steps) != len(losses):
        raise SystemExit(f"{path}: {len(losses)} losses but {len(steps)} log steps up to step {last}; the record has "
                         f"no loss_steps, so give the steps its runs ended at (--run-ends)")
    return np.array(steps)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("model", help=".ftm file")
    p.add_argument("--out", required=True, help="PNG to write")
    p.add_argument("--run-ends", help="for a record without loss_steps: the steps, comma-separated, its runs "
                                      "ended at off a multiple of log_every")
    a = p.parse_args()
    manifest = json.loads(str(np.load(a.model)["manifest"]))
    training = manifest.get("training") or {}
    losses = training.get("losses") or []
    if not losses:
        raise SystemExit(f"{a.model}: no training record (losses) in the manifest")
    every = training.get("log_every", 1)
    steps = logged_steps(training, losses, every, a.run_ends, a.model)
    config = training.get("config", {})
    fig, ax = plt.subplots(figsize=(7, 3.6), dpi=110)
    ax.plot(steps, losses, lw=1.5)
    # Each change of the network's setup is marked: the loss jumps at a new noise schedule; a new text
    # gain or output skip gain is the same function, learning at its new pace from there.
    marks = [("schedule_changes", "noise_shift", "noise shift", "--"), ("text_gain_changes", "text_gain", "text gain", ":"),
             ("output_skip_changes", "output_skip", "output skip", "-.")]
    for row, (key, field, label, style) in enumerate(marks, start=1):
        for change in training.get(key, []):
            ax.axvline(change["step"], color="grey", ls=style, lw=1)
            ax.annotate(f"{label} {change[field + '_from']:g} → {change[field + '_to']:g}",
                        (change["step"], 1), xycoords=("data", "axes fraction"), xytext=(4, -12 * row),
                        textcoords="offset points", fontsize=8, color="grey")
    ax.set_yscale("log")
    ax.set_xlabel("step")
    ax.set_ylabel(f"{config.get('loss', 'huber')} loss (mean per {every} steps)")
    hours = training.get("wall_seconds", 0) / 3600
    ax.set_title(f"{a.model.split('/')[-1]}: {training.get('step', steps[-1])} steps, batch {config.get('batch', '?')}, "
                 f"{hours:.1f} h on {training.get('device', '?')}", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.out)
    print(f"plot_training_loss: wrote {a.out} ({len(losses)} points)")


if __name__ == "__main__":
    main()
