#!/usr/bin/env python3
"""Nearest-caption accuracy of text encoders (docs/CONDITIONS.md): for each held-out prompt, the training
caption its embedding lies closest to (cosine) — right when that caption describes the prompted action.

    build/bin/freetalker synth --out /tmp/captions --clips 2400 --seed 1 --speech-fraction 0
    PYTHONPATH=build/python /usr/bin/python3 tools/measure_text_encoders.py /tmp/captions \\
        --model assets/models/default.ftm

Encoders: `builtin` (the model's own, from --model: a builtin-encoder model), `minilm` (the pretrained
all-MiniLM-L6-v2, installed by ./setup.sh). Prompt sets: assets/eval/heldout_prompts.json (the
evaluation's held-out phrasings, built from the corpus' words) and assets/eval/everyday_prompts.json
(everyday synonyms and idioms). Prints a markdown table; --json writes the per-prompt answers.
"""
import argparse
import json
import os
import sys

import numpy as np

import freetalker as ft

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PROMPT_SETS = {"held-out phrasings": "assets/eval/heldout_prompts.json",
               "everyday phrasings": "assets/eval/everyday_prompts.json"}
LOCOMOTION = {"walk_forward", "walk_backward", "walk_left", "walk_right", "walk_circle", "turn_left", "turn_right",
              "turn_around", "step_aside_left", "step_aside_right"}
HEAD = {"nod", "shake_head", "look_around"}


def family(action):  # as the evaluation's action_family (native/src/eval/evaluation_scoring.cc)
    if action in LOCOMOTION:
        return "locomotion"
    if action in HEAD:
        return "head"
    return action if action in ("idle", "speech") else "arms"


def training_captions(corpus):
    """caption → action, from the train split's single-action text clips."""
    labels = {c["id"]: c for c in json.load(open(os.path.join(corpus, "labels.json")))["clips"]}
    out = {}
    for clip in json.load(open(os.path.join(corpus, "dataset.json")))["clips"]:
        label = labels.get(clip["id"])
        if clip.get("split") != "train" or label is None or len(label.get("actions", [])) != 1:
            continue
        for caption in clip.get("captions", []):
            out.setdefault(caption, label["action"])
    return out


def score(embed, captions, prompts):
    names = list(captions)
    rows = embed(names)
    rows = rows / np.maximum(np.linalg.norm(rows, axis=1, keepdims=True), 1e-12)
    answers, exact, same_family = [], 0, 0
    for action, phrasings in prompts.items():
        queries = embed(phrasings)
        queries = queries / np.maximum(np.linalg.norm(queries, axis=1, keepdims=True), 1e-12)
        for phrasing, q in zip(phrasings, queries):
            best = int(np.argmax(rows @ q))
            guess = captions[names[best]]
            exact += guess == action
            same_family += family(guess) == family(action)
            answers.append({"prompt": phrasing, "action": action, "nearest": names[best], "as": guess})
    n = len(answers)
    return exact / n, same_family / n, n, answers


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("corpus", help="a choreographer corpus (freetalker synth) whose train captions are compared")
    parser.add_argument("--model", default=os.path.join(REPO, "assets", "models", "default.ftm"),
                        help="a model with a builtin text encoder (default: the default model)")
    parser.add_argument("--json", help="write every prompt's nearest caption here")
    args = parser.parse_args()
    captions = training_captions(args.corpus)
    if not captions:
        sys.exit(f"{args.corpus}: no single-action training captions (is it a freetalker synth corpus?)")
    encoders = {"builtin (" + os.path.basename(args.model) + ")": lambda p: ft.text_embeddings(args.model, p),
                "minilm (all-MiniLM-L6-v2)": lambda p: ft.pretrained_text_embeddings(p)}
    print(f"{len(captions)} distinct training captions of {len(set(captions.values()))} actions from {args.corpus}\n")
    print("| encoder | prompt set | prompts | nearest caption: same action | same kind of action |")
    print("|---|---|---|---|---|")
    report = {}
    for name, embed in encoders.items():
        for set_name, path in PROMPT_SETS.items():
            prompts = json.load(open(os.path.join(REPO, path)))["prompts"]
            exact, fam, n, answers = score(embed, captions, prompts)
            report[f"{name} / {set_name}"] = {"exact": exact, "family": fam, "answers": answers}
            print(f"| {name} | {set_name} | {n} | {exact:.1%} | {fam:.1%} |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=1)


if __name__ == "__main__":
    main()
