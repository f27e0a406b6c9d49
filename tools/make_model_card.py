#!/usr/bin/env python3
"""Writes the default model's card (DESIGN §7: data, licence, steps, metrics) from its dataset, its
training record and an eval.json, and merges it into the model with `freetalker card --merge`.

    /usr/bin/python3 tools/make_model_card.py MODEL.ftm --data DATA_DIR --eval EVAL_DIR/eval.json \
        [--speech-eval SPEECH_DIR/eval.json]   # freetalker eval --speech … --speech-only

With --draft-sampling STEPS,METHOD,ETA the card names the draft setting measured for this model
(card.draft_sampling; the add-on's Draft preset runs it, docs/PERFORMANCE.md). With --draft SIGMA it
writes the draft model's card instead (tools/distill_draft_model.sh): the student's metrics are the
eval subject --subject (the --compare model's file stem), and its distillation setting gains the
smoothing it was measured with.
"""
import argparse
import collections
import json
import os
import subprocess
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LICENCES = {
    "synthetic_text": "procedural (this project's choreographer), no third-party data",
    "synthetic_speech": "procedural motion; speech synthesised with espeak-ng (GPL-3.0 program, output unrestricted) "
                        "from BEAT's English transcripts (CC BY-NC 4.0)",
    "beat2": "BEAT2 2_scott_0_1_1, CC BY-NC 4.0 (non-commercial)",
    "bvh": "CMU Graphics Lab Motion Capture Database 01_01 and 131_01: free for all uses, attribution requested",
    "smartbody": "SmartBody's ChrBrad/ChrGarza gesture library (USC ICT, LGPL-2.1 project data; ../shared/data/smartbody/SOURCES.md)",
    "smartbody_speech": "the SmartBody gestures again, with speech synthesised by espeak-ng from BEAT's transcripts "
                        "(CC BY-NC 4.0) placed on their strokes (freetalker pair-speech)",
    "100style": "100STYLE (I. Mason et al. 2022), CC BY 4.0: attribution required",
    "animated_drawings": "Meta AnimatedDrawings example motions (fair1), MIT, copyright Meta Platforms, Inc.",
}


def pick(d, *path):
    for p in path:
        if not isinstance(d, dict) or p not in d:
            return None
        d = d[p]
    return d


def draft_card(manifest, smoothing):
    """The keys in which the draft model's card differs from the default's."""
    distillation = dict(manifest.get("card", {}).get("distillation") or {})
    if "sampling" not in distillation:
        raise SystemExit("make_model_card: --draft needs a distilled model (freetalker train --distill-from)")
    distillation["sampling"] = dict(distillation["sampling"], smoothing=smoothing)
    steps = distillation["sampling"].get("steps")
    guidance = (distillation.get("guidance") or {}).get("gamma_max")
    guided = (f"; guidance-aware, γ in [0, {guidance:g}] an input of the network" if guidance else "")
    recipe_guided = f", then guided (--distill-guidance {guidance:g}) 1000 steps at 1e-4 (seed 23)" if guidance else ""
    return {
        "name": "draft",
        "description": f"FreeTalker's bundled draft model: the default model distilled into a student for {steps} DDIM "
                       f"steps{guided}, its motion smoothed by a Gaussian of {smoothing:g} frames; the add-on's Draft "
                       "preset. Recipe: tools/distill_draft_model.sh, docs/MODEL.md.",
        "recipe": "tools/distill_draft_model.sh (freetalker train --distill-from assets/models/default.ftm "
                  f"--distill-steps {steps} --distill-substeps {distillation.get('substeps')} --batch 16: 1500 steps at "
                  f"lr 1e-4 (seed 21), then 500 at 2e-5 (seed 22){recipe_guided}; smoothing measured with freetalker eval)",
        "distillation": distillation,
        "limitations": "A preview: as the default model it follows text rarely; its hands move at about a third of real "
                       "speed on unseen speech. See docs/MODEL.md, \"The draft model\".",
    }


def draft_sampling(text):
    """--draft-sampling's STEPS,METHOD,ETA as the card's draft_sampling entry."""
    try:
        steps, method, eta = text.split(",")
        setting = {"steps": int(steps), "method": method, "eta": float(eta)}
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected STEPS,METHOD,ETA (e.g. 10,ddim,0.8), got {text!r}") from None
    if setting["steps"] < 1 or method not in ("ddpm", "ddim") or not 0 <= setting["eta"] <= 1:
        raise argparse.ArgumentTypeError(f"steps ≥ 1, method ddpm or ddim, eta in [0, 1]; got {text!r}")
    return dict(setting, measured=f"docs/PERFORMANCE.md, \"Few steps\": freetalker eval at --steps {setting['steps']} "
                                  f"--method {method} --eta {eta} against --steps 50, the same seeds")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("model")
    p.add_argument("--data", required=True)
    p.add_argument("--eval", required=True)
    p.add_argument("--speech-eval", help="eval.json of `freetalker eval --speech DIR --speech-only` (unseen speech)")
    p.add_argument("--subject", default="model", help="the eval subject measured (the --compare model's file stem)")
    p.add_argument("--draft", type=float, metavar="SIGMA",
                   help="write the draft model's card: a distilled student run with this smoothing (frames)")
    p.add_argument("--draft-sampling", type=draft_sampling, metavar="STEPS,METHOD,ETA",
                   help="the few-step setting measured within 10 %% of 50 DDPM steps, e.g. 10,ddim,0.8")
    p.add_argument("--cli", default=os.path.join(ROOT, os.environ.get("FT_BUILD_DIR", "build"), "bin", "freetalker"))
    a = p.parse_args()
    manifest = json.loads(str(np.load(a.model)["manifest"]))
    training = manifest.get("training", {})
    dataset = json.load(open(os.path.join(a.data, "dataset.json")))
    report = json.load(open(a.eval))
    minutes = collections.Counter()
    clips = collections.Counter()
    for c in dataset["clips"]:
        if c["split"] == "train":
            clips[c["source"]] += 1
            minutes[c["source"]] += np.load(os.path.join(a.data, c["motion"]), mmap_mode="r").shape[0] / 20 / 60
    model = pick(report, "subjects", a.subject) or {}
    held = model.get("held_out", {})
    metrics = {
        "eval_data": "the dataset's test split, every source (freetalker eval, docs/EVALUATION.md)",
        "held_out_clips": report.get("held_out_clips"),
        "acceleration_ratio_to_ground_truth": pick(held, "acceleration", "ratio"),
        "jerk_ratio_to_ground_truth": pick(held, "jerk", "ratio"),
        "frechet_kinetic": held.get("frechet_kinetic"),
        "foot_skating": held.get("foot_skating"),
        "ssim_text_clips": pick(held, "ssim", "mean"),
        "beat_consistency": pick(held, "beat_consistency", "mean"),
        "beat_consistency_ground_truth": pick(held, "beat_consistency", "ground_truth"),
        "action_accuracy_test_captions": pick(held, "action_accuracy", "accuracy"),
        "action_accuracy_heldout_phrasings": pick(model, "phrasings", "accuracy"),
        "seams_doubletake": pick(model, "seams", "mean"),
        "seams_naive": pick(model, "seams", "naive_mean"),
        "sampling": report.get("sampling" if a.subject == "model" else "compare_sampling"),
    }
    if a.speech_eval:
        speech = json.load(open(a.speech_eval))["speech_realism"]
        measured = speech["subjects"][a.subject]
        metrics["unseen_speech"] = {
            "files": sorted({f["file"] for f in measured["files"]}), "seeds": speech.get("seeds"),
            "seconds_per_file": speech.get("max_seconds"), "mean": measured["mean"],
            "ratio_to_real_beat2": measured["ratio_to_reference"], "real_beat2": speech["reference"]["mean"],
            "targets_met": measured["targets"]}
    card = {
        "name": "default",
        "description": "FreeTalker's bundled default model: a small MDM-style denoiser trained on CPU on the procedural "
                       "choreographer corpus plus the real clips in ../shared/data. Recipe: tools/train_default_model.sh, "
                       "docs/MODEL.md.",
        "licence": "CC BY-NC 4.0 (non-commercial): it was trained on BEAT2 (CC BY-NC 4.0) and on speech made from "
                   "BEAT's transcripts; the CMU clips ask for attribution.",
        "data": {src: {"clips": clips[src], "minutes": round(minutes[src], 1), "weight": dataset.get("source_weights", {}).get(src),
                       "licence": LICENCES.get(src, "see its SOURCES.md")} for src in sorted(clips)},
        "recipe": "tools/train_default_model.sh (synth --clips 4000 --seed 1 --speech-fraction 0.4 --recording-chains; "
                  "convert beat2, bvh (CMU), smartbody, 100style, animated_drawings; pair-speech smartbody --takes 2; "
                  "train --latent 256 --layers 4 --heads 4 --ff 512 --frames 120 --batch 16 --loss mse --text-encoder "
                  "minilm --stats windows --speech-normalization span: 4522 steps at lr 3e-4 (seed 7), then 1000 each "
                  "at 1e-4, 5e-5 and 2e-5 (seeds 8, 9, 10); then retuned to the noise schedule with SNR / 64 (--noise-shift 8): "
                  "2000 steps at 1e-4 (seed 11), 1000 each at 5e-5 and 2e-5 (seeds 12, 13); then a second cycle on it: "
                  "4000 steps at 1e-4, 1500 each at 5e-5 and 2e-5 (seeds 14, 15, 16); then regrown to text gain 19.6 "
                  "(--text-gain, the same function) and a third such cycle (seeds 17, 18, 19); then regrown to text gain 39.2 "
                  "and a fourth such cycle (seeds 20, 21, 22))",
        "steps": training.get("step"),
        "training_hours": round(training.get("wall_seconds", 0) / 3600, 2),
        "training_device": training.get("device"),
        "final_loss": (training.get("losses") or [None])[-1],
        "metrics": metrics,
        "limitations": "Trained for about six and a half hours on 2 CPU cores, not days on GPUs; the real paired speech is one minute of "
                       "one speaker (BEAT2) plus synthesised speech. Measured as generate runs it by default (gamma 2.5 from "
                       "timestep 500, speech guidance 3 with speech smoothing 1.6, feet planted): on unseen speech its hands "
                       "move at eight tenths of real speed with body jerk 1.2x real's, but its beats are not timed to the "
                       "speech; held-out phrasings of actions are performed exactly one time in two and in the right family "
                       "nearly nine times in ten (six seeds); the feet slide in 1.2 % of held-out steps (real motion 0.6 %) "
                       "and walks glide. See docs/MODEL.md.",
    }
    if a.draft_sampling is not None:
        card["draft_sampling"] = a.draft_sampling
    if a.draft is not None:
        card.update(draft_card(manifest, a.draft))
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(card, f, indent=1)
    try:
        subprocess.run([a.cli, "card", a.model, "--merge", f.name], check=True)
    finally:
        os.unlink(f.name)


if __name__ == "__main__":
    main()
