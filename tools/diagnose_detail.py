#!/usr/bin/env python3
"""Does the denoiser keep what x_t already holds? (docs/MODEL.md, "Gestures at half their size").

    PYTHONPATH=build/python /usr/bin/python3 tools/diagnose_detail.py [MODEL.ftm ...] [--data build-model/data]

For training clips of the choreographer's stage actions, each model's x̂0 is predicted in ONE network
step from x_t = √ᾱ_t·x0 + √(1 − ᾱ_t)·ε on the model's own (shifted) schedule, with the clip's first
caption and no speech, at timesteps from 0 (x_t is the clip itself) to 999 (pure noise):
  reconstruction  the rms error of x̂0 against x0 (normalised units) per feature group, beside the
                  clip's own variation in that group: a denoiser that keeps its input has ~0 at t = 0;
  gestures        check_gesture_prompts.py's shrug and wave measures of x̂0, beside the clip's own.
Needs /usr/bin/python3 with numpy and torch (Debian python3-torch, for the mirror of the denoiser in
tools/diagnose_speech_motion.py) and the `freetalker` module (build/python). Single-threaded, ~1 min a model.
"""
import argparse
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import freetalker as ft  # noqa: E402
import check_gesture_prompts as gestures  # noqa: E402
from diagnose_speech_motion import Mirror, cosine_alpha_bars  # noqa: E402

TIMESTEPS = [0, 50, 300, 500, 700, 850, 999]
GROUPS = {"root": slice(0, 4), "ric": slice(4, 166), "rot": slice(166, 490), "vel": slice(490, 655), "contacts": slice(655, 659)}
WINDOW = 120


def shifted_alpha_bars(mirror):
    """The model's ᾱ_t: the cosine schedule with its SNR divided by noise_shift² (schedule.cc)."""
    shift = mirror.config.get("noise_shift", 1.0)
    a = cosine_alpha_bars()
    return a / (a + shift * shift * (1.0 - a))


def training_clips(data, action, count):
    manifest = json.load(open(os.path.join(data, "dataset.json")))
    clips = [c for c in manifest["clips"] if c["source"] == "synthetic_text" and c["split"] == "train"
             and (action is None or c["id"].endswith("_" + action))]
    step = max(1, len(clips) // count) if action is None else 1
    return [(np.load(os.path.join(data, c["motion"]))[:WINDOW], c["captions"][0]) for c in clips[::step][:count]]


def one_step_x0(mirror, torch, clips, alpha_bars, t, generator):
    """(x0, x̂0) in normalised units for each clip, x̂0 predicted from x_t at timestep t."""
    embeddings = torch.tensor(ft.pretrained_text_embeddings([caption for _, caption in clips])).float()
    pairs = []
    for i, (motion, _) in enumerate(clips):
        z = (motion - mirror.mean) / mirror.std
        x0 = torch.tensor(z).float().unsqueeze(0)
        x_t = math.sqrt(alpha_bars[t]) * x0 + math.sqrt(1 - alpha_bars[t]) * torch.randn(x0.shape, generator=generator)
        silence = torch.zeros(1, x0.shape[1], mirror.config["audio_dim"])
        pairs.append((z, mirror.forward(x_t, torch.tensor([t]), silence, embeddings[i:i + 1])[0].double().numpy()))
    return pairs


def joints(mirror, z):
    return np.asarray(ft.decode(z * mirror.std + mirror.mean).positions)


def report(model, data):
    import torch
    mirror = Mirror(model, schedule_free=True)
    alpha_bars = shifted_alpha_bars(mirror)
    generator = torch.Generator().manual_seed(3)
    print(f"{model} (noise_shift {mirror.config.get('noise_shift', 1.0)})")
    print("  reconstruction, 16 stage-action clips: rms error of x̂0 per group (the clips' own variation)")
    clips = training_clips(data, None, 16)
    for t in TIMESTEPS:
        pairs = one_step_x0(mirror, torch, clips, alpha_bars, t, generator)
        cells = []
        for name, cols in GROUPS.items():
            error = np.mean([np.sqrt(((p[:, cols] - z[:, cols]) ** 2).mean()) for z, p in pairs])
            own = np.mean([np.sqrt(((z[:, cols] - z[:, cols].mean(0)) ** 2).mean()) for z, _ in pairs])
            cells.append(f"{name} {error:.2f} ({own:.2f})")
        print(f"    t {t:3d} (√ᾱ {math.sqrt(alpha_bars[t]):.3f}): " + "  ".join(cells))
    for action, check in [("shrug", gestures.shrug), ("wave_right", gestures.waves)]:
        clips = training_clips(data, action, 6)
        own = np.mean([check(joints(mirror, (m - mirror.mean) / mirror.std)) for m, _ in clips])
        row = []
        for t in TIMESTEPS:
            pairs = one_step_x0(mirror, torch, clips, alpha_bars, t, generator)
            row.append(f"t {t} {np.mean([check(joints(mirror, p)) for _, p in pairs]):+.3f}")
        print(f"  {action} ({check.__name__}, 6 clips; the clips' own {own:+.3f}): " + ", ".join(row))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="*", default=[ft.default_model_path()])
    parser.add_argument("--data", default="build-model/data", help="the training dataset (tools/make_default_dataset.sh)")
    args = parser.parse_args()
    for model in args.models:
        report(model, args.data)
    return 0


if __name__ == "__main__":
    sys.exit(main())
