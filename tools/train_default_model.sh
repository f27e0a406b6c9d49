#!/usr/bin/env bash
# The recipe of assets/models/default.ftm (docs/MODEL.md): corpus, training, evaluation, card.
#
#   tools/train_default_model.sh [WORK_DIR] [STEPS]
#
# WORK_DIR (default build-model/) gets the dataset (data/, ~1.8 GB), the model (default.ftm, the
# checkpoint: run the script again to resume it) and the evaluation (eval/). STEPS (default 20000) is
# where training stops; Ctrl-C saves a checkpoint at any time. Needs the build (./setup.sh) and
# ../shared/data beside the repository. FT_THREADS (default 0 = all cores) and FT_DEVICE (auto) pass
# on to `freetalker train`; on a CUDA build of libtorch, FT_DEVICE=cuda and a larger --batch are the
# way to scale it (see docs/MODEL.md).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
work="${1:-$repo/build-model}"
steps="${2:-20000}"
ft="$repo/${FT_BUILD_DIR:-build}/bin/freetalker"
shared="$repo/../shared/data"
mkdir -p "$work"
data="$work/data"

if [[ ! -f "$data/dataset.json" ]]; then
  # 4000 procedural clips (60 % text-labelled stage actions, 40 % espeak-ng speech with beat gestures),
  # then the real clips: BEAT2's minute of paired speech and gesture, CMU's two captioned BVH takes.
  "$ft" synth --out "$data" --clips 4000 --seed 1 --speech-fraction 0.4
  "$ft" convert beat2 "$shared/beat2" --out "$data" --append
  "$ft" convert bvh "$shared"/cmu/*.bvh --captions "$shared/cmu/descriptions.csv" --out "$data" --append
  # Share of training windows per source: the real minute of BEAT2 gets a fifth of them.
  /usr/bin/python3 - "$data/dataset.json" <<'EOF'
import json, sys
path = sys.argv[1]
d = json.load(open(path))
d["source_weights"] = {"synthetic_text": 0.45, "synthetic_speech": 0.30, "beat2": 0.20, "bvh": 0.05}
json.dump(d, open(path + ".tmp", "w"), indent=1)
import os
os.replace(path + ".tmp", path)
EOF
fi

"$ft" train "$data" --model "$work/default.ftm" --latent 256 --layers 4 --heads 4 --ff 512 --frames 120 \
  --batch 16 --lr 3e-4 --steps "$steps" --log-every 100 --checkpoint-every 500 --seed 7 \
  --threads "${FT_THREADS:-0}" --device "${FT_DEVICE:-auto}"

"$ft" eval "$work/default.ftm" --data "$data" --out "$work/eval" --clips 60 --steps 50 --threads "${FT_THREADS:-0}"
/usr/bin/python3 "$repo/tools/make_model_card.py" "$work/default.ftm" --data "$data" --eval "$work/eval/eval.json"
echo "train_default_model: model $work/default.ftm, evaluation $work/eval/eval.json"
