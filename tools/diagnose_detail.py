#!/usr/bin/env python3
"""Does the denoiser keep what x_t already holds? (docs/MODEL.md, "Gestures at half their size").

    PYTHONPATH=build/python /usr/bin/python3 tools/diagnose_detail.py [MODEL.ftm ...] [--data build-model/data]

First the mirror of the denoiser (tools/diagnose_speech_motion.py) is checked against the engine: the
same 50-step DDPM sample of a text prompt (γ 1, no speech guidance, smoothing or foot planting) from the
mirror on the model's own schedule and from `freetalker generate`, compared joint by joint.
Then, for training clips of the choreographer's stage actions, each model's x̂0 is predicted in ONE network
step from x_t = √ᾱ_t·x0 + √(1 − ᾱ_t)·ε on the model's own (shifted) schedule, with the clip's first
caption and no speech, at timesteps from 0 (x_t is the clip itself) to 999 (pure noise):
  reconstruction  the rms error of x̂0 against x0 (normalised units) per feature group, beside the
                  clip's own variation in that group: a denoiser that keeps its input has ~0 at t = 0;
  gestures        check_gesture_prompts.py's shrug and wave measures of x̂0, beside the clip's own.
Needs /usr/bin/python3 with numpy and torch (Debian python3-torch, for the mirror of the denoiser in
tools/diagnose_speech_motion.py), the `freetalker` module (build/python) and the CLI (build/bin/freetalker).
Single-threaded, ~1 min a model.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import freetalker as ft  # noqa: E402
import check_gesture_prompts as gestures  # noqa: E402
from diagnose_speech_motion import CLI, FPS, WINDOW, Mirror, mix_seed, respaced_schedule  # noqa: E402

TIMESTEPS = [0, 50, 300, 500, 700, 850, 999]
GROUPS = {"root": slice(0, 4), "ric": slice(4, 166), "rot": slice(166, 490), "vel": slice(490, 655), "contacts": slice(655, 659)}


def verify_mirror(model, mirror, torch, prompt="a person raises the right hand", seed=5, steps=50):
    """The largest joint difference (m) between the mirror's sample of `prompt` and the engine's."""
    chain = respaced_schedule(steps, alpha_bars=mirror.alpha_bars)
    kept, c1, c2, log_var = chain["map"], chain["c1"], chain["c2"], chain["log_var"]
    text = torch.tensor(ft.pretrained_text_embeddings([prompt])).float()
    shape = (WINDOW, mirror.config["motion_dim"])
    generator = torch.Generator().manual_seed(mix_seed(seed, 0))  # the engine's noise stream of clip 0
    x = torch.randn(shape, generator=generator).unsqueeze(0)
    silence = torch.zeros(1, WINDOW, mirror.config["audio_dim"])
    for k in range(len(kept) - 1, -1, -1):
        x0 = mirror.forward(x, torch.tensor([kept[k]]), silence, text)
        if k > 0:
            noise = torch.randn(shape, generator=generator).unsqueeze(0)
            x = x0 * c1[k] + x * c2[k] + noise * math.exp(0.5 * log_var[k])
    ours = mirror.joints(x0[0].double().numpy())
    with tempfile.TemporaryDirectory() as work:
        timeline, out = os.path.join(work, "verify.json"), os.path.join(work, "verify.npz")
        with open(timeline, "w") as f:
            json.dump({"fps": FPS, "seed": seed, "segments": [{"start": 0, "end": WINDOW / FPS, "text": prompt, "gamma": 1.0}]}, f)
        subprocess.run([CLI, "generate", timeline, "-o", out, "--threads", "1", "-q", "--model", model, "--steps", str(steps),
                        "--speech-guidance", "1", "--speech-smoothing", "0", "--foot-planting", "0"],
                       check=True, stdout=subprocess.DEVNULL)
        engine = np.load(out)["joints"]
    return float(np.abs(ours - engine).max())


def training_clips(manifest, data, action, count):
    """(motion rows, first caption) of `count` stage-action training clips (of `action`, or spread over all)."""
    clips = [c for c in manifest["clips"] if c["source"] == "synthetic_text" and c["split"] == "train"
             and (action is None or c["id"].endswith("_" + action))]
    step = max(1, len(clips) // count) if action is None else 1
    return [(np.load(os.path.join(data, c["motion"]))[:WINDOW], c["captions"][0]) for c in clips[::step][:count]]


def caption_embeddings(torch, clips):
    return torch.tensor(ft.pretrained_text_embeddings([caption for _, caption in clips])).float()


def one_step_x0(mirror, torch, clips, embeddings, alpha_bars, t, generator):
    """(x0, x̂0) in normalised units for each clip, x̂0 predicted from x_t at timestep t."""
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


def report(model, data, manifest):
    import torch
    mirror = Mirror(model, schedule_free=True)
    alpha_bars = mirror.alpha_bars
    generator = torch.Generator().manual_seed(3)
    print(f"{model} (noise_shift {mirror.config.get('noise_shift', 1.0)})")
    print(f"  verify: the mirror's 50-step sample against the engine's, max joint difference "
          f"{verify_mirror(model, mirror, torch):.1e} m")
    print("  reconstruction, 16 stage-action clips: rms error of x̂0 per group (the clips' own variation)")
    clips = training_clips(manifest, data, None, 16)
    embeddings = caption_embeddings(torch, clips)
    for t in TIMESTEPS:
        pairs = one_step_x0(mirror, torch, clips, embeddings, alpha_bars, t, generator)
        cells = []
        for name, cols in GROUPS.items():
            error = np.mean([np.sqrt(((p[:, cols] - z[:, cols]) ** 2).mean()) for z, p in pairs])
            own = np.mean([np.sqrt(((z[:, cols] - z[:, cols].mean(0)) ** 2).mean()) for z, _ in pairs])
            cells.append(f"{name} {error:.2f} ({own:.2f})")
        print(f"    t {t:3d} (√ᾱ {math.sqrt(alpha_bars[t]):.3f}): " + "  ".join(cells))
    for action, check in [("shrug", gestures.shrug), ("wave_right", gestures.waves)]:
        clips = training_clips(manifest, data, action, 6)
        embeddings = caption_embeddings(torch, clips)
        own = np.mean([check(joints(mirror, (m - mirror.mean) / mirror.std)) for m, _ in clips])
        row = []
        for t in TIMESTEPS:
            pairs = one_step_x0(mirror, torch, clips, embeddings, alpha_bars, t, generator)
            row.append(f"t {t} {np.mean([check(joints(mirror, p)) for _, p in pairs]):+.3f}")
        print(f"  {action} ({check.__name__}, 6 clips; the clips' own {own:+.3f}): " + ", ".join(row))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="*", default=[ft.default_model_path()])
    parser.add_argument("--data", default="build-model/data", help="the training dataset (tools/make_default_dataset.sh)")
    args = parser.parse_args()
    with open(os.path.join(args.data, "dataset.json")) as f:
        manifest = json.load(f)
    for model in args.models:
        report(model, args.data, manifest)
    return 0


if __name__ == "__main__":
    sys.exit(main())
