#!/usr/bin/env bash
# The default model's training corpus (docs/MODEL.md), from ../shared/data and the choreographer alone:
#
#   tools/make_default_dataset.sh [DATA_DIR]      # default build-model/data; ~1.8 GB, ~15 min on 2 cores
#
# Nothing is done when DATA_DIR/dataset.json exists. Used by tools/train_default_model.sh and by the
# distillation recipe (tools/distill_draft_model.sh). Needs the build (./setup.sh).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
data="${1:-$repo/build-model/data}"
ft="$repo/${FT_BUILD_DIR:-build}/bin/freetalker"
shared="$repo/../shared/data"
[[ -f "$data/dataset.json" ]] && exit 0
# Written beside the target and moved into place when complete, so an interrupted run starts over.
final="$data"
data="$final.partial"
rm -rf "$data"
mkdir -p "$(dirname "$data")"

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
mv "$data" "$final"
echo "make_default_dataset: $final"
