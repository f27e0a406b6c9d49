// DoubleTake (DESIGN §9, paper §2.4, DESIGN notes §6): many model-length clips → one seamless motion.
//
//   std::vector<ft::TakeClip> clips = ...;            // from a TimelinePlan: start, length, text, γ, seed
//   torch::Tensor audio = ...;                         // [total, 1133] per output frame (20 fps), zeros = none
//   ft::DoubleTakeConfig cfg;  cfg.sampler.steps = 50;
//   torch::Tensor motion = ft::double_take(net, schedule, clips, audio, cfg, hooks);   // [total, 659], normalised
//
// First take: every clip is sampled (in batches of at most max_batch clips) and after every denoising
// step the h = 20 frames clip i shares with clip i−1 are blended linearly on x̂0 (α = k/h, 0 → the
// earlier clip, 1 → the later one). Second take: each transition gets a "sandwich" of the two clips'
// first-take motion (g_i | handshake | g_{i+1}) re-noised to T' = 0.9 of the chain and regenerated with
// soft inpainting masks that keep the handshake and let b = 10 frames on each side move (ramps 0.85 →
// 0.085 and 0 → 0.765, as the official code), speech-only guidance. Rebuild + unfold as the official
// code; audio is always taken from the output frames the motion covers (the official second take
// shifts it by h: we do not).
//
// Windows: the talk goes through in windows of max_batch clips — the window's first take in one batched
// forward, then the second take of every transition whose two clips are sampled, then each finished
// clip is handed to DoubleTakeIo::emit and dropped — so memory holds about two windows of clips however
// long the talk (progress alternates between take 1 and take 2). Where a window boundary cuts a chain, the later batch's first handshake copies the earlier
// batch's last clip (stored per step: steps × h × 659 floats), so the chain stays continuous; the
// blend there is one-sided and the second take smooths it like every other transition.
// Reproducible: each clip draws its noise from its own generator seeded by TakeClip::seed; the same
// clips, seeds and max_batch give the same motion (a different max_batch moves the one-sided batch
// boundaries, so the motion differs slightly).
#pragma once

#include <torch/torch.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>

#include "freetalker/engine/denoiser.h"
#include "freetalker/engine/sampler.h"
#include "freetalker/engine/schedule.h"

namespace ft {

struct TakeClip {
  int start = 0;              // output frame (20 fps) of row 0; clip i > 0 starts h frames before clip i−1 ends
  int length = 0;             // rows ≤ the model's max_frames
  torch::Tensor text;         // [text_dim] embedding (zeros when has_text is false)
  bool has_text = false;
  double gamma = 1.0;         // guidance weight when has_text
  std::uint64_t seed = 0;     // this clip's noise stream
};

struct DoubleTakeConfig {
  int handshake = 20;              // h
  int blend = 10;                  // b
  double second_take_fraction = 0.9;  // T' = 900 of 1000, scaled for respaced sampling
  int max_batch = 8;               // clips per batched forward
  bool second_take = true;         // false = first take only (for comparisons)
  bool handshakes = true;          // false (with second_take false) = independent clips: the naive baseline
  SamplerConfig sampler;           // steps, method, device; sampler.seed is unused (clips carry seeds);
                                   // its weighted_smoothing applies to the frames with speech (speech_smoothing_weight)
  double speech_guidance = 1.0;    // GuidedConditions::speech_scale of both takes (1 = off)
  int speech_guidance_from = 0;    // GuidedConditions::speech_from
  int text_guidance_from = 0;      // GuidedConditions::text_from of the first take
  void validate() const;           // throws ft::Error naming the bad field
};

struct DoubleTakeProgress {
  int take = 1;            // 1 or 2
  int batch = 0, batches = 0;  // 1-based batch within the take
  int step = 0, steps = 0;     // within the batch
  double fraction = 0;         // of the whole job, by network evaluations
};

struct DoubleTakeHooks {
  std::function<void(const DoubleTakeProgress&)> progress;
  const std::atomic<bool>* cancel = nullptr;  // checked every step; throws ft::Cancelled
};

// Where DoubleTake reads speech and writes motion, so a long talk never has to exist whole in memory.
struct DoubleTakeIo {
  int total = 0;  // output frames (20 fps) the clips cover
  // Rows [from, from + count) of the per-frame audio features: [count, audio_dim] float (zeros = no speech).
  std::function<torch::Tensor(int from, int count)> audio;
  // Finished rows in order, each call continuing the last: rows [from, from + n) of the [total, motion_dim]
  // normalised motion.
  std::function<void(int from, const torch::Tensor& rows)> emit;
  // Optional constraint (regenerating part of an earlier motion, regenerate.h): after every denoising
  // step of both takes, row f's x̂0 ← (1 − keep_mask[f])·x̂0 + keep_mask[f]·keep_target[f]. keep_target is
  // [total, motion_dim] normalised, keep_mask [total, 1] (whole rows, regenerate.h) or [total, motion_dim]
  // (single channels, pose keys) in [0, 1]; undefined = unconstrained. Rows at
  // mask 1 come out as the target (up to the handshake blend's rounding).
  torch::Tensor keep_target, keep_mask;
  // Optional: after every denoising step of the first take (after the handshake blend), each clip's x̂0
  // rows [from, from + rows.size(0)) of the talk, normalised; edit `rows` in place (a view). The arrival
  // steering (engine/arrival_steering.h) moves the root path here so the legs are sampled for it.
  std::function<void(int from, torch::Tensor rows)> steer;
};

// The streaming form: rows go to io.emit as their clips finish.
void double_take(Denoiser net, const NoiseSchedule& schedule, const std::vector<TakeClip>& clips, const DoubleTakeIo& io,
                 const DoubleTakeConfig& config, const DoubleTakeHooks& hooks = {});

// Clips must chain: clips[0].start == 0, clips[i].start == clips[i−1].start + clips[i−1].length − h,
// and the last clip ends at audio.size(0) (= the total). A single clip needs no handshake. Clips after
// the first must be ≥ 2h + 2b + 10 frames (the planner guarantees it). Returns [total, motion_dim].
torch::Tensor double_take(Denoiser net, const NoiseSchedule& schedule, const std::vector<TakeClip>& clips,
                          const torch::Tensor& audio, const DoubleTakeConfig& config, const DoubleTakeHooks& hooks = {});

// Joins independently sampled clips without any blending (clip i's rows from h on follow clip i−1): the
// naive baseline the seam benchmark compares DoubleTake against. first_take: [K, max_len, D] padded.
torch::Tensor unfold_clips(const std::vector<torch::Tensor>& clips, int handshake);

}  // namespace ft
