#!/usr/bin/env python3
"""Where can text act? The denoiser's x̂0 error on training text windows, by noise level, with each
window's own caption, with ∅ and with another window's caption (docs/MODEL.md, "Where text can act").

    PYTHONPATH=build/python /usr/bin/python3 tools/diagnose_text_use.py assets/models/default.ftm \
        --data build-model/data [--clips 48] [--timesteps 50,400,800,900,950,970,985,999]

If the own caption's error equals ∅'s at a timestep, the network reads x0 from x_t alone there and text
cannot change what the sampler does at that step. Runs the network through a Python torch mirror of
denoiser.cc (the one tools/diagnose_speech_motion.py verifies against `freetalker generate`), one thread,
under a minute for 48 windows × 8 timesteps; the captions are read by the model's own text encoder.
Text-only windows only: their speech input is ∅ (zeros), as in training.
"""
import argparse
import json
import math
import os

import numpy as np

import freetalker as ft
from diagnose_speech_motion import Mirror   # the forward pass (verified against `freetalker generate`) and the model's ᾱ

WINDOW = 120                                                     # the default model's frames


def text_windows(data, count):
    """(normalised-later motion rows, caption) of the first `count` text-only training clips."""
    dataset = json.load(open(os.path.join(data, "dataset.json")))
    clips = [c for c in dataset["clips"] if c.get("split") == "train" and c.get("captions") and not c.get("audio")]
    return [(np.load(os.path.join(data, c["motion"]))[:WINDOW], c["captions"][0]) for c in clips[:count]]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("model")
    parser.add_argument("--data", default="build-model/data")
    parser.add_argument("--clips", type=int, default=48)
    parser.add_argument("--timesteps", default="50,400,800,900,950,970,985,999")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    import torch
    net = Mirror(args.model, schedule_free=True)
    alpha_bars = net.alpha_bars
    windows = text_windows(args.data, args.clips)
    if len(windows) < 2:
        raise SystemExit(f"{args.data}: fewer than two text-only training clips")
    # The model's own text encoder, as generate and the trainer read the captions.
    captions = sorted({caption for _, caption in windows})
    rows = ft.text_embeddings(args.model, captions)
    row_of = {caption: i for i, caption in enumerate(captions)}
    rng = np.random.default_rng(args.seed)
    print(f"{args.model}: noise_shift {net.config.get('noise_shift', 1.0)}, {len(windows)} text-only training windows")
    print(f"{'t':>5} {'log SNR':>8} {'own caption':>12} {'∅':>8} {'other':>8} {'text share':>11}")
    for t in [int(v) for v in args.timesteps.split(",")]:
        alpha_bar = float(alpha_bars[t])
        errors = {"own": [], "none": [], "other": []}
        for i, (motion, caption) in enumerate(windows):
            x0 = torch.from_numpy(((motion - net.mean) / net.std).astype(np.float32)).unsqueeze(0)
            noise = torch.from_numpy(rng.standard_normal(x0.shape).astype(np.float32))
            x_t = math.sqrt(alpha_bar) * x0 + math.sqrt(1 - alpha_bar) * noise
            audio = torch.zeros(1, x0.shape[1], net.config["audio_dim"])
            own = torch.from_numpy(rows[row_of[caption]]).unsqueeze(0)
            other = torch.from_numpy(rows[row_of[windows[(i + len(windows) // 3) % len(windows)][1]]]).unsqueeze(0)
            for name, text in (("own", own), ("none", torch.zeros_like(own)), ("other", other)):
                errors[name].append(float(((net.forward(x_t, torch.tensor([t]), audio, text) - x0) ** 2).mean()))
        own, none, other = (float(np.mean(errors[k])) for k in ("own", "none", "other"))
        log_snr = math.log(alpha_bar / (1 - alpha_bar)) if alpha_bar < 1 else float("inf")
        print(f"{t:5d} {log_snr:8.2f} {own:12.4f} {none:8.4f} {other:8.4f} {(none - own) / none:10.1%}")


if __name__ == "__main__":
    main()
