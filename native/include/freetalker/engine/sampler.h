// Sampling (DESIGN §8): DDPM ancestral from x̂0, respaced DDPM, DDIM (any η in [0, 1]), inpainting,
// smoothing of the result. The x̂0 predictor is any function; guidance.h makes the text-guided one.
//
//   ft::NoiseSchedule schedule = ft::NoiseSchedule::cosine(1000);
//   ft::SamplerConfig config;  config.steps = 50;  config.method = ft::SamplerMethod::ddim;  config.seed = 7;
//   torch::Tensor x0 = ft::sample(ft::guided_predictor(net, cond), {B, N, 659}, schedule, config, hooks);
#pragma once

#include <torch/torch.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>

#include "freetalker/engine/denoiser.h"
#include "freetalker/engine/schedule.h"

namespace ft {

// A SampleHooks::noise source where each batch row draws from its own generator (seeded by seeds[row]),
// so an item's motion does not depend on which batch it shares (DoubleTake, evaluation).
std::function<torch::Tensor(at::IntArrayRef shape)> per_item_noise(const std::vector<std::uint64_t>& seeds);

// x̂0 for noisy motions x_t [B, N, D] at NETWORK timesteps t [B] (int64).
using X0Predictor = std::function<torch::Tensor(const torch::Tensor& x_t, const torch::Tensor& t)>;

enum class SamplerMethod { ddpm, ddim };

inline constexpr double kMaxSmoothingFrames = 10.0;

struct SamplerConfig {
  int steps = 1000;                       // respaced evenly over the base schedule when < its length
  SamplerMethod method = SamplerMethod::ddpm;
  // DDIM's stochasticity (Song et al. 2021, eq. 16): 0 = the deterministic walk, 1 = the DDPM posterior's
  // variance. In between, each step keeps part of the predicted noise and draws the rest afresh: at 10–15
  // steps η = 0 loses action and seams, DDPM damps the motion, η 0.8 keeps the kinetics of 50 steps
  // (docs/MODEL.md, "The draft model"). Ignored by DDPM.
  double eta = 0.0;
  // σ in frames of a Gaussian over time applied to the finished motion (0 = off; at most
  // kMaxSmoothingFrames). A few-step distilled model leaves frame-to-frame jitter a 50-step chain does
  // not; σ 0.6 removes it (docs/MODEL.md, "The draft model"). Inpainted frames stay exact.
  double smoothing = 0.0;
  // σ in frames of a second Gaussian, blended in frame by frame by SampleHooks::smoothing_weight and
  // applied before `smoothing` (0 or no weight = off; at most kMaxSmoothingFrames). generate and eval
  // give it the frames with speech (speech_smoothing_weight, guidance.h): the jitter speech guidance
  // brings is taken off there, and text-only motion keeps its own (docs/CONDITIONS.md).
  double weighted_smoothing = 0.0;
  std::uint64_t seed = 0;
  // Partial re-noising (DoubleTake's second take): start from q(x_t | x_start) at this fraction of the
  // chain: step index round(start_fraction·steps) − 1, so 0.9 of 1000 starts at t = 899 (the official
  // "skip 100") and 0.9 of 50 at index 44. 1 = start from pure noise.
  double start_fraction = 1.0;
  // The chain's tensors (x_t, x̂0, masks) live here. Seeded noise is always drawn on the CPU in float32
  // and then moved, so a seed gives the same motion on any device and precision (up to rounding).
  torch::Device device = torch::kCPU;
  torch::ScalarType dtype = torch::kFloat32;
  void validate() const;  // throws ft::Error naming the bad field (steps ≤ 0, start_fraction ∉ (0, 1], η ∉ [0, 1], …)
};

struct SampleProgress {
  int step = 0;          // 1-based count of finished steps
  int total = 0;
  int timestep = 0;      // network timestep of the finished step
  const torch::Tensor* x0_hat = nullptr;  // the step's (inpainted) x̂0 prediction, for previews
};

struct SampleHooks {
  // x̂0 ← (1 − mask)·x̂0 + mask·target before the posterior; empty tensors = off. The target is
  // [B, N, D]; the soft mask (values in [0, 1]) is [B, N, D] or broadcasts to it (e.g. [B, N, 1]).
  torch::Tensor inpaint_mask, inpaint_target;
  // Called every step on x̂0 after inpainting and before the posterior step (DoubleTake's handshake
  // blending edits it in place or reassigns it); `step` is the schedule index k, counting down to 0.
  std::function<void(torch::Tensor& x0_hat, int step)> edit_x0;
  std::function<void(const SampleProgress&)> progress;
  const std::atomic<bool>* cancel = nullptr;  // checked every step; throws ft::Cancelled
  // Noise source replacing the seeded generator (tests inject fixed noise): returns N(0, 1) of `shape`.
  // Draw order (the seeded generator uses the same one): first the starting noise (x_T, or the
  // q(x_t | x_start) noise when start_fraction < 1), then, for DDPM and DDIM with η > 0, one draw per
  // step k > 0 in sampling order. DDIM with η = 0 and every final step k = 0 draw nothing.
  std::function<torch::Tensor(at::IntArrayRef shape)> noise;
  torch::Tensor x_start;  // required when start_fraction < 1: the motion to re-noise
  // [B, N, 1], values in [0, 1]: how much of SamplerConfig::weighted_smoothing each frame takes
  // (x ← x + w·(smooth(x) − x)); empty = none.
  torch::Tensor smoothing_weight;
};

// x [B, N, D] filtered along N by a normalised Gaussian of σ = sigma frames (radius ⌈3σ⌉, edges
// replicated); sigma 0 returns x itself. Throws ft::Error for sigma < 0 or another shape.
torch::Tensor smooth_over_time(const torch::Tensor& x, double sigma);

// Runs the chain and returns x_0 ([B, N, D], config.dtype on config.device); the last step returns
// the (inpainted, edited) x̂0 itself, smoothed where hooks.smoothing_weight says when
// config.weighted_smoothing > 0, then everywhere when config.smoothing > 0. Throws ft::Error for bad
// shapes/config, ft::Cancelled on cancel.
torch::Tensor sample(const X0Predictor& predict, at::IntArrayRef shape, const NoiseSchedule& base,
                     const SamplerConfig& config, const SampleHooks& hooks = {});

}  // namespace ft
