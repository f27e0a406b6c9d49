#!/usr/bin/env bash
# The recipe of the default model (docs/MODEL.md; the shipped assets/models/default.ftm was made by this
# script): corpus, training, evaluation, card.
#
#   tools/train_default_model.sh [WORK_DIR] [STEPS]        # FINE_STEPS=1000 by default
#
# WORK_DIR (default build-model/) gets the dataset (data/, ~1.8 GB), the model (default.ftm, the
# checkpoint: run the script again to resume it) and the evaluation (eval/). Training runs to STEPS
# (default 4522) at lr 3e-4, then FINE_STEPS (1000) more at each of 1e-4, 5e-5 and 2e-5, then the same
# weights retuned to a noisier schedule (--noise-shift 8) for 2 × FINE_STEPS at 1e-4 and FINE_STEPS at
# each of 5e-5 and 2e-5, then a second such cycle of 4, 1.5 and 1.5 × FINE_STEPS (18522 steps), then a
# third with the text gain raised to √384 (--text-gain 19.6; 25522 steps), then a fourth with it doubled
# (--text-gain 39.2; 32522 steps in all); Ctrl-C saves a checkpoint at any time. Needs the build
# (./setup.sh) and ../shared/data beside the repository. FT_THREADS (default 0 = all cores) and FT_DEVICE (auto) pass
# on to `freetalker train`; on a CUDA build of libtorch, FT_DEVICE=cuda and a larger --batch are the
# way to scale it (see docs/MODEL.md).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
work="${1:-$repo/build-model}"
steps="${2:-4522}"
ft="$repo/${FT_BUILD_DIR:-build}/bin/freetalker"
mkdir -p "$work"
data="$work/data"

"$repo/tools/make_default_dataset.sh" "$data"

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

# Each cycle on the shifted schedule: FIRST steps at 1e-4, then LATER steps each at 5e-5 and 2e-5,
# seeds SEED_BASE + 1, 2, 3; further arguments go to every phase's `freetalker train`.
shifted=$((steps + 3 * fine))
shifted_cycle() {
  local first=$1 later=$2 seed_base=$3 phase=0 lr
  shift 3
  for lr in 1e-4 5e-5 2e-5; do
    phase=$((phase + 1))
    shifted=$((shifted + (phase == 1 ? first : later)))
    "$ft" train "$data" --model "$work/default.ftm" --batch 16 --lr "$lr" --steps "$shifted" --noise-shift 8 \
      "$@" --log-every 100 --checkpoint-every 500 --seed "$((seed_base + phase))" --loss mse \
      --threads "${FT_THREADS:-0}" --device "${FT_DEVICE:-auto}"
  done
}

# Then the noise schedule is retuned: SNR divided by 8² at every step (--noise-shift 8), where the plain
# cosine let the network read x0 from x_t until its last 3 % of steps, so text decided only those
# (docs/MODEL.md, "Where text can act"). Same weights, 2000 steps at 1e-4, then 1000 each at 5e-5 and 2e-5.
shifted_cycle $((2 * fine)) "$fine" 10

# Then a second cycle of falling rates on the shifted schedule (a warm restart): 4 × FINE_STEPS at 1e-4,
# then 1.5 × FINE_STEPS each at 5e-5 and 2e-5. It doubled the held-out phrasings performed exactly and took
# the same kind from 60 % to 83 % (docs/MODEL.md, "The 18522-step default").
shifted_cycle $((4 * fine)) $((3 * fine / 2)) 13

# Then a third such cycle with the model regrown to text gain √384 (--text-gain 19.6: token 0 reads the
# sentence embedding at the other inputs' scale; the same function at the start, so only how fast text
# learns changes). The same cycle without it left the phrasings where they were; with it, 44 % more were
# performed exactly (docs/MODEL.md, "Text at the other inputs' pace").
shifted_cycle $((4 * fine)) $((3 * fine / 2)) 16 --text-gain 19.6
# Then a fourth such cycle with the gain doubled (--text-gain 39.2, again the same function at the start):
# the held-out phrasings performed exactly went from one in three to one in two (docs/MODEL.md, "The text
# gain doubled").
shifted_cycle $((4 * fine)) $((3 * fine / 2)) 19 --text-gain 39.2

"$ft" eval "$work/default.ftm" --data "$data" --out "$work/eval" --clips 30 --steps 50 --sweep-clips 2 \
  --baselines none --threads "${FT_THREADS:-0}"
"$repo/tools/make_unseen_speech.sh" "$work/unseen-speech"
"$ft" eval "$work/default.ftm" --data "$data" --out "$work/eval-speech" --speech "$work/unseen-speech" --speech-seconds 30 \
  --speech-seeds 1 2 --speech-only --steps 50 --threads "${FT_THREADS:-0}"
# The card names the add-on's Draft setting, 10 DDIM steps at η 0.8: on this recipe's model the held-out
# phrasings within 2 % of 50 DDPM steps, the realism within 10 % and the captions 0.94× over the test and
# validation splits (docs/PERFORMANCE.md, "Few steps"); a model trained otherwise should be measured again.
/usr/bin/python3 "$repo/tools/make_model_card.py" "$work/default.ftm" --data "$data" --eval "$work/eval/eval.json" \
  --draft-sampling 10,ddim,0.8 \
  --speech-eval "$work/eval-speech/eval.json"
echo "train_default_model: model $work/default.ftm, evaluation $work/eval/eval.json"
