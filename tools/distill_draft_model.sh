#!/usr/bin/env bash
# The recipe of the draft model (docs/MODEL.md, "The draft model"; issue 20): the default model distilled
# into a student that takes 10 DDIM steps, each learnt from 4 of the teacher's, and whose finished motion
# is smoothed over time by a Gaussian of SMOOTHING frames (default 0.6: the student's own output has
# frame-to-frame jitter the 50-step chain does not), and which takes γ as an input (guidance-aware
# distillation, docs/TRAINING.md). Copied to assets/models/draft.ftm, the add-on's Draft preset runs it
# beside the default model (docs/MODEL.md, "The draft model").
#
#   tools/distill_draft_model.sh [WORK_DIR] [STEPS]      # default build-model/ and 1500 (+ FINE_STEPS = 500)
#
# WORK_DIR gets the dataset (data/, tools/make_default_dataset.sh; shared with the default model's
# recipe), the student (draft.ftm, its own checkpoint: run the script again to resume) and the
# evaluation (eval-draft/, eval-draft-speech/): the student at its setting against the teacher at 50
# DDPM steps in the same runs; then its card (tools/make_model_card.py --draft). FT_THREADS (default 0 =
# all cores) and FT_DEVICE (auto) pass on to `freetalker train`.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
work="${1:-$repo/build-model}"
steps="${2:-1500}"
ft="$repo/${FT_BUILD_DIR:-build}/bin/freetalker"
teacher="${TEACHER:-$repo/assets/models/default.ftm}"
mkdir -p "$work"
data="$work/data"
"$repo/tools/make_default_dataset.sh" "$data"

# Per branch: STEPS at lr 1e-4, then FINE_STEPS (500) at 2e-5: the lower rate smooths the student as it
# does the default model (docs/MODEL.md, "The draft model": jerk 2.77 → 2.44 × the ground truth's).
# Then guidance-aware (GUIDANCE, default 4; 0 skips it): the student grows a γ input and learns the
# teacher's guided walk for γ in [0, GUIDANCE], GUIDED_STEPS (1000) at 1e-4, so a text segment at γ 2.5
# acts in the draft more as it does at 50 steps (docs/MODEL.md, "Guidance-aware distillation"). No
# lower-rate phase after it: 300 steps at 2e-5 undid the γ response (same-kind action 26 % → 17 %).
guidance="${GUIDANCE:-4}"
fine=$((steps + ${FINE_STEPS:-500}))
phases=("1e-4 $steps 0" "2e-5 $fine 0")
if [[ "$guidance" != 0 ]]; then phases+=("1e-4 $((fine + ${GUIDED_STEPS:-1000})) $guidance"); fi
phase=0
for spec in "${phases[@]}"; do
  read -r lr until phase_guidance <<<"$spec"
  phase=$((phase + 1))
  "$ft" train "$data" --model "$work/draft.ftm" --distill-from "$teacher" --distill-steps 10 --distill-substeps 4 \
    --distill-guidance "$phase_guidance" --batch 16 --lr "$lr" --steps "$until" --log-every 50 --checkpoint-every 250 \
    --seed "$((20 + phase))" --threads "${FT_THREADS:-0}" --device "${FT_DEVICE:-auto}"
done

# The student at its setting against the teacher at 50 DDPM (the add-on's Draft before it).
smoothing="${SMOOTHING:-0.6}"
cp "$teacher" "$work/default-50.ftm"
"$ft" eval "$work/default-50.ftm" --data "$data" --out "$work/eval-draft" --compare "$work/draft.ftm" \
  --compare-steps 10 --compare-method ddim --compare-smoothing "$smoothing" --clips 30 --steps 50 --text-gamma 1 \
  --sweep-clips 0 --seam-segments 8 --baselines none --threads "${FT_THREADS:-0}"
"$repo/tools/make_unseen_speech.sh" "$work/unseen-speech"
"$ft" eval "$work/default-50.ftm" --data "$data" --out "$work/eval-draft-speech" --compare "$work/draft.ftm" \
  --compare-steps 10 --compare-method ddim --compare-smoothing "$smoothing" --speech "$work/unseen-speech" \
  --speech-seconds 30 --speech-seeds 1 2 --speech-only --steps 50 --threads "${FT_THREADS:-0}"
# Text segments that must act set γ 2–3: the student against the teacher there too.
"$ft" eval "$work/default-50.ftm" --data "$data" --out "$work/eval-draft-gamma" --compare "$work/draft.ftm" \
  --compare-steps 10 --compare-method ddim --compare-smoothing "$smoothing" --clips 10 --steps 50 --text-gamma 2.5 \
  --sweep-clips 0 --seam-segments 0 --baselines none --threads "${FT_THREADS:-0}"
/usr/bin/python3 "$repo/tools/make_model_card.py" "$work/draft.ftm" --data "$data" --eval "$work/eval-draft/eval.json" \
  --speech-eval "$work/eval-draft-speech/eval.json" --subject draft --draft "$smoothing"
echo "distill_draft_model: student $work/draft.ftm, evaluations $work/eval-draft/, $work/eval-draft-gamma/ and $work/eval-draft-speech/"
echo "  copy it to $repo/assets/models/draft.ftm when it measures better than the one there"
