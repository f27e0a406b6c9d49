// The denoiser (DESIGN §7): an MDM-style transformer encoder that predicts clean motion x̂0.
//
//   ft::DenoiserConfig config;                 // paper size: d 256, 8 layers, 4 heads, FFN 1024, 180 frames
//   ft::Denoiser net(config);
//   torch::Tensor x0 = net->forward(x_t,       // [B, N, 659] noisy normalised motion
//                                   t,         // [B] int64 timesteps
//                                   text,      // [B, 512] text embeddings (zeros = ∅)
//                                   audio);    // [B, N, 1133] audio features (zeros = none)
//   // A guided student (guidance_max > 0, issue 20) also takes each row's text guidance γ ([B] float):
//   torch::Tensor guided = net->forward(x_t, t, text, audio, gamma);
//
// Token 0 = in(text × text_gain, timestep), token i = in(audio_i, motion_i), sinusoidal positions, post-norm GELU
// encoder layers, dropout 0.1, output head back to 659 per frame (DESIGN notes §4); with output_skip the
// head's output is added to a learnt linear map of x_t, weighted by the timestep's ᾱ.
#pragma once

#include <torch/torch.h>

#include <nlohmann/json.hpp>

#include "freetalker/engine/schedule.h"

namespace ft {

inline constexpr double kMaxTextGain = 1000.0;  // DenoiserConfig::text_gain's upper bound, and output_skip's

struct DenoiserConfig {
  int motion_dim = 659;
  int audio_dim = 1133;
  int text_dim = 512;
  int latent_dim = 256;
  int layers = 8;
  int heads = 4;
  int ff_dim = 1024;
  int max_frames = 180;
  double dropout = 0.1;
  int diffusion_steps = 1000;
  // 1: the text embedding, scaled to unit rms, is also projected and added to every frame token (a
  // zero-initialised path, so a model grown from one without it starts as that model); 0: text reaches
  // the frames only through token 0 and attention, as in the official model. In the file only when 1.
  int text_frames = 0;
  // > 0: a guided student (guidance-aware distillation, train/distillation.h): each row's γ is an input,
  // embedded like a timestep and added to the time token and every frame token, and the network
  // predicts its teacher's GUIDED x̂0 (eq. 2) in one pass; this is the largest γ it was trained on
  // (guidance.h goes beyond it by extrapolating against the ∅ branch). 0: no γ input. In the file only
  // when > 0.
  double guidance_max = 0.0;
  // The cosine noise schedule's SNR shift (NoiseSchedule::cosine): the network is the same, but it is
  // trained for, and must be sampled with, x_t this much noisier at every timestep. 1 = the plain
  // cosine (every model before 2026-12-24). In the file only when ≠ 1.
  double noise_shift = 1.0;
  // Token 0 reads the text embedding times this. Sentence embeddings are unit length (values of rms
  // 1/√dim), so at 1 the text weights change the token ~√dim times slower under Adam than the other
  // inputs' weights change theirs; √text_dim puts text at the others' pace. A model regrown to another
  // gain (ModelBundle::set_text_gain) has its text weights divided by the change, so it starts as the
  // same function. 1 = every model before 2026-12-25. In the file only when ≠ 1.
  double text_gain = 1.0;
  // > 0: x̂0 = head(encoded) + output_skip × ᾱ_t × skip(x_t), with skip a learnt linear map of the
  // frame's features (zero-initialised, so a model grown from one without it starts as that model).
  // Given the clean clip (t 0) the measured model's x̂0 was off by as much as from a third of the
  // signal (t 300): the encoder carries x_t's coarse content, not its detail, and a gesture came back
  // at half its size (docs/MODEL.md, "Gestures at half their size"). A linear map of x_t explains 74 %
  // of that error (a per-feature gate 19 %, and trained it stalled at 0.1), so the skip lets the
  // network pass x_t through where x_t already is the answer. ᾱ_t, the signal's share of x_t's
  // variance, shapes it over the timesteps, so the noisy steps, where x_t is mostly noise, barely teach
  // it. The value is its gain, as text_gain is the text's. Measured, not shipped: at t 0 it also passes
  // the last step's noise, and the motion trembles (docs/MODEL.md, "The output skip"). 0: the head
  // alone, as in the official model. In the file only when > 0.
  double output_skip = 0.0;

  // The diffusion_steps-step schedule this network was trained on; every sampler and trainer uses it.
  NoiseSchedule noise_schedule() const { return NoiseSchedule::cosine(diffusion_steps, kCosineMaxBeta, noise_shift); }
  void validate() const;  // throws ft::Error naming the bad field
  // What DenoiserImpl::parameter_count() will be, without allocating the module (so an untrusted
  // model file can be checked against its config before anything big is built).
  int64_t parameter_count() const;
  nlohmann::json to_json() const;
  static DenoiserConfig from_json(const nlohmann::json& j);  // unknown keys are an error
};

class DenoiserImpl : public torch::nn::Module {
 public:
  explicit DenoiserImpl(const DenoiserConfig& config);
  // gamma: [B] floating γ per row, only for a guided student (undefined there means γ = 1, the text
  // branch as it is); a model without guidance_max refuses it.
  torch::Tensor forward(const torch::Tensor& x_t, const torch::Tensor& t, const torch::Tensor& text,
                        const torch::Tensor& audio, const torch::Tensor& gamma = {});
  const DenoiserConfig& config() const { return config_; }
  int64_t parameter_count() const;

 private:
  // forward without the checks, on rows the caller has validated (forward splits sampling over cores)
  torch::Tensor predict(const torch::Tensor& x_t, const torch::Tensor& t, const torch::Tensor& text,
                        const torch::Tensor& audio, const torch::Tensor& gamma);
  torch::Tensor encode_for_inference(const torch::Tensor& tokens) const;  // eval + no-grad fast path
  DenoiserConfig config_;
  torch::nn::Linear motion_in_{nullptr}, audio_in_{nullptr}, text_in_{nullptr}, token_in_{nullptr};
  torch::nn::Sequential time_mlp_{nullptr};
  torch::nn::TransformerEncoder encoder_{nullptr};
  torch::nn::Linear text_frames_in_{nullptr};  // only with config.text_frames
  torch::nn::Linear skip_{nullptr};  // only with config.output_skip
  torch::Tensor signal_share_;       // [diffusion_steps] ᾱ_t of the model's schedule (derived, not stored)
  torch::nn::Sequential guidance_mlp_{nullptr};  // only with config.guidance_max > 0
  torch::nn::Linear motion_out_{nullptr};
  torch::nn::Dropout position_dropout_{nullptr};
  torch::Tensor positions_;  // [max(max_frames + 1, diffusion_steps), latent] sinusoidal table (buffer)
};
TORCH_MODULE(Denoiser);

}  // namespace ft
