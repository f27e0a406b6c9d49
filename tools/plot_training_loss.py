#!/usr/bin/env python3
"""Loss curve of a FreeTalker model file's training record (the `training` section of its manifest).

    /usr/bin/python3 tools/plot_training_loss.py assets/models/default.ftm --out docs/images/default_model_loss.png

Needs numpy and matplotlib (Debian: python3-numpy python3-matplotlib).
"""
import argparse
import json

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("model", help=".ftm file")
    p.add_argument("--out", required=True, help="PNG to write")
    a = p.parse_args()
    manifest = json.loads(str(np.load(a.model)["manifest"]))
    training = manifest.get("training") or {}
    losses = training.get("losses") or []
    if not losses:
        raise SystemExit(f"{a.model}: no training record (losses) in the manifest")
    every = training.get("log_every", 1)
    steps = np.arange(1, len(losses) + 1) * every
    config = training.get("config", {})
    fig, ax = plt.subplots(figsize=(7, 3.6), dpi=110)
    ax.plot(steps, losses, lw=1.5)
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
