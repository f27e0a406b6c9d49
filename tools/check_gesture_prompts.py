#!/usr/bin/env python3
"""Do prompts for the real gestures produce that gesture? A kinematic check per prompt (docs/MODEL.md).

    PYTHONPATH=build/python /usr/bin/python3 tools/check_gesture_prompts.py [MODEL.ftm ...] [--gamma 2.5]
        [--seeds 0,1,2] [--seconds 4] [--threads 0] [--json out.json]

Each prompt below is a phrasing of a SmartBody or AnimatedDrawings gesture that is not one of the
training captions. It is generated as a text-only segment (--seconds long, γ --gamma, each seed) and
the SMPL-X joints (model frame: Y up, the body starts facing +Z, the subject's left is +X) are checked
for the gesture's defining movement, measured against the same model's "stands still" control, so a
model that moves a lot everywhere does not pass by accident. A prompt passes when its check holds for
the majority of seeds. Several models are compared on the same prompts and seeds. Each runs as the
add-on's Draft runs it: a distilled model at the setting its card names (e.g. the bundled draft model's
10 DDIM steps with smoothing 0.6), any other at 50 DDPM steps.
"""
import argparse
import json
import os
import sys

import numpy as np

import freetalker as ft

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "addon"))
from freetalker_blender.core.sampling_presets import DRAFT_STEPS, distilled_setting  # noqa: E402  (bpy-free core)

PELVIS, SPINE3, NECK, HEAD = 0, 9, 12, 15
L_SHOULDER, R_SHOULDER, L_WRIST, R_WRIST = 16, 17, 20, 21
FPS = 20


def rise(j, joint):
    """How far a joint rises above where it starts (m)."""
    return float(np.max(j[:, joint, 1]) - j[0, joint, 1])


def lateral_reach(j, wrist, shoulder, sign):
    """How far a wrist gets out to one side of its shoulder (m, + = that side), in the body's start frame."""
    return float(np.max(sign * (j[:, wrist, 0] - j[:, shoulder, 0])))


def vertical_speed(j, wrist):
    return float(np.percentile(np.abs(np.diff(j[:, wrist, 1])) * FPS, 95))


def shrug(j):
    return min(rise(j, L_SHOULDER), rise(j, R_SHOULDER)) - rise(j, PELVIS)


def points_left_with_left(j):
    return lateral_reach(j, L_WRIST, L_SHOULDER, +1) - max(0.0, lateral_reach(j, R_WRIST, R_SHOULDER, -1))


def points_right_with_right(j):
    return lateral_reach(j, R_WRIST, R_SHOULDER, -1) - max(0.0, lateral_reach(j, L_WRIST, L_SHOULDER, +1))


def chops_with_both(j):
    return min(vertical_speed(j, L_WRIST), vertical_speed(j, R_WRIST))


def stop_with_both(j):
    """Both hands come up in front of the chest: the lower wrist's highest point above the spine3 joint."""
    return float(np.max(np.minimum(j[:, L_WRIST, 1], j[:, R_WRIST, 1]) - j[:, SPINE3, 1]))


def waves(j):
    """A hand above the head, moving side to side."""
    best = 0.0
    for wrist in (L_WRIST, R_WRIST):
        up = j[:, wrist, 1] > j[:, HEAD, 1]
        if up.sum() >= 4:
            best = max(best, float(np.std(j[up, wrist, 0])))
    return best


# prompt, check, margin over the control's value that counts as doing it
PROMPTS = [
    ("shrugs the shoulders", shrug, 0.02),
    ("points to the left with the left hand", points_left_with_left, 0.15),
    ("points to the right with the right hand", points_right_with_right, 0.15),
    ("chops the air with both hands", chops_with_both, 0.25),
    ("holds up both hands to say stop", stop_with_both, 0.10),
    ("waves hello", waves, 0.04),
]
CONTROL = "stands still"


THREADS = 0


def draft_setting(model):
    """The sampling options the model runs at: its card's distillation setting, else 50 DDPM steps."""
    own = distilled_setting(model)
    if own is None:
        return {"steps": DRAFT_STEPS, "method": "ddpm"}
    steps, method, smoothing = own
    return {"steps": steps, "method": method, "smoothing": smoothing}


def joints_for(model, prompt, gamma, seed, seconds):
    timeline = {"fps": FPS, "seed": seed, "segments": [{"start": 0, "end": seconds, "text": prompt, "gamma": gamma}]}
    return ft.generate(timeline, model=model, threads=THREADS, **draft_setting(model))["joints"]


def check_model(model, gamma, seeds, seconds):
    controls = {seed: joints_for(model, CONTROL, gamma, seed, seconds) for seed in seeds}
    rows = []
    for prompt, check, margin in PROMPTS:
        values, control_values = [], []
        for seed in seeds:
            values.append(check(joints_for(model, prompt, gamma, seed, seconds)))
            control_values.append(check(controls[seed]))
        hits = sum(v >= c + margin for v, c in zip(values, control_values))
        rows.append({"prompt": prompt, "check": check.__name__, "margin": margin, "values": values,
                     "control": control_values, "hits": hits, "passed": hits * 2 > len(seeds)})
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="*", default=[ft.default_model_path()])
    parser.add_argument("--gamma", type=float, default=2.5)
    parser.add_argument("--seeds", default="0,1,2")
    parser.add_argument("--seconds", type=float, default=4.0)
    parser.add_argument("--threads", type=int, default=0, help="CPU threads (0 = all cores)")
    parser.add_argument("--json")
    args = parser.parse_args()
    global THREADS
    THREADS = args.threads
    seeds = [int(s) for s in args.seeds.split(",")]
    report = {"gamma": args.gamma, "seeds": seeds, "seconds": args.seconds, "models": {}}
    for model in args.models:
        rows = check_model(model, args.gamma, seeds, args.seconds)
        report["models"][model] = rows
        setting = " ".join(f"{k} {v}" for k, v in draft_setting(model).items())
        print(f"{model} ({setting}, γ {args.gamma}, seeds {args.seeds}): {sum(r['passed'] for r in rows)}/{len(rows)} gestures")
        for r in rows:
            vals = " ".join(f"{v:+.3f}" for v in r["values"])
            ctrl = " ".join(f"{v:+.3f}" for v in r["control"])
            print(f"  {'PASS' if r['passed'] else 'fail'} {r['prompt']:42s} {r['check']:24s} {vals}  (control {ctrl}, margin {r['margin']})")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
