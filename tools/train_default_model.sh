#!/usr/bin/env bash
# The recipe of the default model (docs/MODEL.md; the shipped assets/models/default.ftm was made by this
# script): corpus, training, evaluation, card.
#
#   tools/train_default_model.sh [WORK_DIR] [STEPS]        # FINE_STEPS=1000 by default
#
# WORK_DIR (default build-model/) gets the dataset (data/, ~1.8 GB), the model (default.ftm, the
# checkpoint: run the script again to resume it) and the evaluation (eval/). Training runs to STEPS
# (default 4522) at lr 3e-4, then FINE_STEPS (1000) more at each of 1e-4, 5e-5 and 2e-5; Ctrl-C saves a
# checkpoint at any time. Needs the build (./setup.sh) and
# ../shared/data beside the repository. FT_THREADS (default 0 = all cores) and FT_DEVICE (auto) pass
# on to `freetalker train`; on a CUDA build of libtorch, FT_DEVICE=cuda and a larger --batch are the
# way to scale it (see docs/MODEL.md).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
work="${1:-$repo/build-model}"
steps="${2:-4522}"
ft="$repo/${FT_BUILD_DIR:-build}/bin/freetalker"
shared="$repo/../shared/data"
mkdir -p "$work"
data="$work/data"

if [[ ! -f "$data/dataset.json" ]]; then
  # 4000 procedural clips (60 % text-labelled stage actions, 40 % espeak-ng speech with beat gestures,
  # each speech clip heard through a random recording chain), then the real clips: BEAT2's minute of
  # paired speech and gesture, CMU's captioned BVH takes, SmartBody's labelled conversational gestures
  # (captioned from their labels) and the same gestures again with synthetic speech placed on their
  # strokes (`pair-speech`), 100STYLE's styled walks and AnimatedDrawings' wave / dab / zombie with the
  # captions of assets/captions/real_clips.csv. HDM05 stays out: its CC BY-SA terms do not fit the
  # model's CC BY-NC licence (docs/MODEL.md).
  "$ft" synth --out "$data" --clips 4000 --seed 1 --speech-fraction 0.4 --recording-chains
  "$ft" convert beat2 "$shared/beat2" --out "$data" --append
  "$ft" convert bvh "$shared"/cmu/*.bvh --captions "$shared/cmu/descriptions.csv" --out "$data" --append
  "$ft" convert smartbody "$shared/smartbody" --out "$data" --append
  "$ft" pair-speech "$data" --source smartbody --takes 2 --seed 1
  "$ft" convert bvh "$shared"/100style/*.bvh --map 100style --captions "$repo/assets/captions/real_clips.csv" \
    --source 100style --out "$data" --append
  "$ft" convert bvh "$shared"/animated-drawings/*.bvh --map animated_drawings \
    --captions "$repo/assets/captions/real_clips.csv" --source animated_drawings --out "$data" --append
  # Share of training windows per source: the real clips get half of them.
  /usr/bin/python3 - "$data/dataset.json" <<'EOF'
import json, os, sys
path = sys.argv[1]
d = json.load(open(path))
d["source_weights"] = {"synthetic_text": 0.28, "synthetic_speech": 0.20, "beat2": 0.17, "smartbody": 0.08,
                       "smartbody_speech": 0.12, "bvh": 0.04, "100style": 0.06, "animated_drawings": 0.05}
json.dump(d, open(path + ".tmp", "w"), indent=1)
os.replace(path + ".tmp", path)
EOF
fi

# MSE (the official code's loss; Huber's L1 tail picks one mode per frame, docs/MODEL.md diagnosis),
# window-weighted motion statistics and per-window speech standardisation (the trainer's defaults), the
# pretrained sentence encoder for text.
"$ft" train "$data" --model "$work/default.ftm" --latent 256 --layers 4 --heads 4 --ff 512 --frames 120 \
  --batch 16 --lr 3e-4 --steps "$steps" --log-every 100 --checkpoint-every 500 --seed 7 --loss mse \
  --text-encoder minilm --stats windows --speech-normalization span \
  --threads "${FT_THREADS:-0}" --device "${FT_DEVICE:-auto}"
# Then three phases of FINE_STEPS more at falling rates (a resumed run takes the new rate): without them
# the motion flickers (docs/MODEL.md: 14.9 % → 1.1 % fast frames on text after 1000 steps at 1e-4; on
# unseen speech jerk 6.3× → 4.0× real and fast frames 2.6 % → 1.3 % from 1e-4 to 2e-5).
fine=${FINE_STEPS:-1000}
phase=0
for lr in 1e-4 5e-5 2e-5; do
  phase=$((phase + 1))
  "$ft" train "$data" --model "$work/default.ftm" --batch 16 --lr "$lr" --steps "$((steps + phase * fine))" \
    --log-every 100 --checkpoint-every 500 --seed "$((7 + phase))" --loss mse \
    --threads "${FT_THREADS:-0}" --device "${FT_DEVICE:-auto}"
done

"$ft" eval "$work/default.ftm" --data "$data" --out "$work/eval" --clips 30 --steps 50 --text-gamma 1 --sweep-clips 2 \
  --baselines none --threads "${FT_THREADS:-0}"
"$repo/tools/make_unseen_speech.sh" "$work/unseen-speech"
"$ft" eval "$work/default.ftm" --data "$data" --out "$work/eval-speech" --speech "$work/unseen-speech" --speech-seconds 30 \
  --speech-seeds 1 2 --speech-only --steps 50 --threads "${FT_THREADS:-0}"
/usr/bin/python3 "$repo/tools/make_model_card.py" "$work/default.ftm" --data "$data" --eval "$work/eval/eval.json" \
  --speech-eval "$work/eval-speech/eval.json"
echo "train_default_model: model $work/default.ftm, evaluation $work/eval/eval.json"
