// Text guidance, paper eq. (2) (DESIGN §8): x̂0 = γ·D(x, t, [d, a]) + (1 − γ)·D(x, t, [∅, a]) as an x̂0
// predictor for sampler.h. Items with text run both branches inside ONE batched forward, items without
// text run one branch; γ = 0 equals the audio-only prediction exactly. A guided student (denoiser.h,
// guidance_max > 0) learnt the guided prediction itself: it runs one branch with γ as its input.
// Speech guidance (issue 16's lever for gestures that are too small): with speech_scale s ≠ 1, items
// with speech also run their primary branch on silence, and x̂0 += (s − 1)·(D(x, t, [c, a]) −
// D(x, t, [c, 0])), c the item's primary text (its text when γ ≠ 0, else ∅). Silence (all-zero speech
// rows) is what the model is trained on for clips without speech. s = 1 adds nothing and no rows.
// speech_from limits it to the noisier steps (network timestep t ≥ speech_from): the gestures' size is
// decided there, and amplifying the last, fine steps only amplifies jitter (a guidance interval).
// It strengthens the upper body only (speech_guidance_columns): the root, the legs and the foot
// contacts stay as the model predicts them, so livelier gestures do not make the feet slide
// (docs/CONDITIONS.md, s 4 with smoothing 1.6: feet skating in 3.8 % of validation steps with the whole
// body amplified, 2.1 % without the legs).
// text_from is the same kind of interval for text: γ > 1 extrapolates only at the noisier steps, where
// text decides what the body does (docs/MODEL.md, "Where text can act"); below it an item's γ is capped
// at 1, the plain text prediction, so the fine steps are not pushed off real motion (docs/MODEL.md,
// "Text guidance on the noisier steps only"). γ ≤ 1 mixes, not extrapolates, and is kept. A guided
// student ignores it: its γ is an input it learnt, not a mix.
//
//   ft::GuidedConditions cond{text, has_text, audio, gamma};     // per batch item (conditions.h builds them)
//   torch::Tensor x0 = ft::sample(ft::guided_predictor(net, cond), {B, N, 659}, schedule, config, hooks);
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <vector>

#include "freetalker/engine/denoiser.h"
#include "freetalker/engine/sampler.h"

namespace ft {

struct GuidedConditions {
  torch::Tensor text;           // [B, text_dim]
  std::vector<bool> has_text;   // per item; false → ∅ and a single branch
  torch::Tensor audio;          // [B, N, audio_dim] (zeros where there is no speech)
  std::vector<double> gamma;    // per item; 0 = speech only, 1 = text fully, > 1 extrapolates
  double speech_scale = 1.0;    // s: 1 = the plain prediction, > 1 strengthens what the speech adds
  int speech_from = 0;          // speech guidance only at network timesteps ≥ this (0 = every step)
  int text_from = 0;            // γ > 1 only at network timesteps ≥ this, capped at 1 below (0 = every step)
};

// The predictor runs `net` under torch::NoGradGuard but does not change its mode: call net->eval()
// first (dropout would otherwise make every step random). Conditions must be on the net's device; the
// sampler's x_t must match their batch and frame count. Throws ft::Error for inconsistent conditions.
X0Predictor guided_predictor(Denoiser net, GuidedConditions conditions);

// The SMPL-X joints speech guidance leaves alone: pelvis, hips, knees, ankles, feet.
inline constexpr int kSpeechGuidanceFreeJoints[] = {0, 1, 2, 4, 5, 7, 8, 10, 11};

// [motion_dim] float: 1 on the columns speech guidance strengthens, 0 on the root channels, the
// columns of kSpeechGuidanceFreeJoints and the foot contacts. A width other than the 659-d layout
// (motion_features.h) has no joints to tell apart: all ones.
torch::Tensor speech_guidance_columns(int64_t motion_dim);

// Speech smoothing's weight (SampleHooks::smoothing_weight) for a batch's audio [B, N, audio_dim]:
// [B, N, 1], 1 on the frames with speech (a row not all zero) and easing to 0 over the
// kSpeechSmoothingFeatherFrames outside them, so where a text-only segment takes over the filter fades
// out instead of stopping in a frame.
inline constexpr double kSpeechSmoothingFeatherFrames = 3.0;  // σ of the fade (20-fps frames): 0 at ~0.5 s
torch::Tensor speech_smoothing_weight(const torch::Tensor& audio);

// How many rows the predictor's single batched forward has at network timestep `timestep`: one per
// item, plus one ∅-text row for each item with text and γ ∉ {0, 1} (γ = 1 needs only the text branch,
// γ = 0 only the ∅ branch; below text_from only the items with γ < 1), plus one silent row for each
// item with speech when speech_scale ≠ 1 (from speech_from on). For a guided student (its
// DenoiserConfig::guidance_max > 0, given here) γ is an input: ∅ rows only for γ > guidance_max.
// The default timestep, the noisiest, has the most rows.
inline constexpr int kNoisiestTimestep = 1 << 30;
int64_t guided_forward_rows(const GuidedConditions& conditions, double guidance_max = 0.0, int timestep = kNoisiestTimestep);

}  // namespace ft
