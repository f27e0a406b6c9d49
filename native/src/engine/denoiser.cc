// The MDM-style denoiser (DESIGN §7, DESIGN notes §4.2).
#include "freetalker/engine/denoiser.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "freetalker/base/error.h"
#include "freetalker/engine/threads.h"

namespace ft {
namespace {

// Generous ceilings: a model file is untrusted input, and its config decides how much memory the
// constructor allocates before any weight is compared.
constexpr int kMaxFeatureDim = 1 << 16;
constexpr int kMaxLatentDim = 1 << 13;
constexpr int kMaxFeedForwardDim = 1 << 15;
constexpr int kMaxLayers = 128;
constexpr int kMaxFrames = 1 << 16;
constexpr int kMaxDiffusionSteps = 1 << 20;
constexpr double kMaxGuidance = 100.0;
// γ is embedded by the timesteps' sinusoids at position 2γ: over the range a student learns (0–4) the
// fastest channel turns about once, so the embedding is smooth in γ and a student trained on random γ
// interpolates between them (at the timesteps' scale, 0.01 of γ would turn it a full radian).
constexpr double kGuidanceEmbeddingScale = 2.0;

void require_in_range(const char* field, int value, int lowest, int highest) {
  if (value < lowest || value > highest)
    throw Error("denoiser config: '" + std::string(field) + "' = " + std::to_string(value) + " must be in [" +
                std::to_string(lowest) + ", " + std::to_string(highest) + "]");
}

std::string shape_text(const torch::Tensor& tensor) {
  std::string text = "[";
  for (int64_t i = 0; i < tensor.dim(); ++i) text += (i ? ", " : "") + std::to_string(tensor.size(i));
  return text + "]";
}

// pe[p, 2i] = sin(p·10000^(−2i/d)), pe[p, 2i+1] = cos(p·10000^(−2i/d)) at real-valued positions p
// ([B] → [B, dim], sin and cos interleaved), in the positions' dtype.
torch::Tensor sinusoids_at(const torch::Tensor& positions, int dim) {
  const auto options = positions.options();
  const torch::Tensor channel = torch::arange(0, dim / 2, options.dtype(torch::kDouble));
  const torch::Tensor frequency = torch::pow(10000.0, -2.0 * channel / dim).to(options);
  const torch::Tensor angle = positions.unsqueeze(1) * frequency.unsqueeze(0);  // [B, dim/2]
  return torch::stack({angle.sin(), angle.cos()}, -1).flatten(1);
}

// The table at positions 0 … rows − 1, computed in double so it does not depend on float rounding of
// large p·ω products, stored as float.
torch::Tensor sinusoidal_table(int rows, int dim) {
  return sinusoids_at(torch::arange(rows, torch::kDouble), dim).to(torch::kFloat);
}

}  // namespace

void DenoiserConfig::validate() const {
  require_in_range("motion_dim", motion_dim, 1, kMaxFeatureDim);
  require_in_range("audio_dim", audio_dim, 1, kMaxFeatureDim);
  require_in_range("text_dim", text_dim, 1, kMaxFeatureDim);
  require_in_range("latent_dim", latent_dim, 2, kMaxLatentDim);
  require_in_range("layers", layers, 1, kMaxLayers);
  require_in_range("heads", heads, 1, latent_dim);
  require_in_range("ff_dim", ff_dim, 1, kMaxFeedForwardDim);
  require_in_range("max_frames", max_frames, 1, kMaxFrames);
  require_in_range("diffusion_steps", diffusion_steps, 1, kMaxDiffusionSteps);
  require_in_range("text_frames", text_frames, 0, 1);
  if (latent_dim % heads != 0)
    throw Error("denoiser config: 'latent_dim' = " + std::to_string(latent_dim) + " is not divisible by 'heads' = " +
                std::to_string(heads));
  if (latent_dim % 2 != 0)  // the sinusoidal table pairs sin/cos channels
    throw Error("denoiser config: 'latent_dim' = " + std::to_string(latent_dim) + " must be even");
  if (!(dropout >= 0.0 && dropout < 1.0))  // also rejects NaN
    throw Error("denoiser config: 'dropout' = " + std::to_string(dropout) + " must be in [0, 1)");
  if (!(noise_shift >= 1.0 && noise_shift <= kMaxNoiseShift))  // also rejects NaN
    throw Error("denoiser config: 'noise_shift' = " + std::to_string(noise_shift) + " must be in [1, " +
                std::to_string(static_cast<int>(kMaxNoiseShift)) + "]");
  if (!(text_gain > 0.0 && text_gain <= kMaxTextGain))
    throw Error("denoiser config: 'text_gain' = " + std::to_string(text_gain) + " must be in (0, " +
                std::to_string(static_cast<int>(kMaxTextGain)) + "]");
  if (!(output_skip >= 0.0 && output_skip <= kMaxTextGain))
    throw Error("denoiser config: 'output_skip' = " + std::to_string(output_skip) + " must be in [0, " +
                std::to_string(static_cast<int>(kMaxTextGain)) + "]");
  if (!(guidance_max >= 0.0 && guidance_max <= kMaxGuidance))
    throw Error("denoiser config: 'guidance_max' = " + std::to_string(guidance_max) + " must be in [0, " +
                std::to_string(static_cast<int>(kMaxGuidance)) + "]");
}

int64_t DenoiserConfig::parameter_count() const {
  auto linear = [](int64_t in, int64_t out) { return in * out + out; };
  const int64_t d = latent_dim;
  const int64_t per_layer = linear(d, 3 * d) + linear(d, d) + linear(d, ff_dim) + linear(ff_dim, d) + 4 * d;
  return linear(motion_dim, d) + linear(audio_dim, d) + linear(text_dim, d) + linear(2 * d, d) +
         2 * linear(d, d) + layers * per_layer + linear(d, motion_dim) + (text_frames ? linear(text_dim, d) : 0) +
         (guidance_max > 0 ? 2 * linear(d, d) : 0) + (output_skip > 0 ? linear(motion_dim, motion_dim) : 0);
}

nlohmann::json DenoiserConfig::to_json() const {
  nlohmann::json j = {{"motion_dim", motion_dim}, {"audio_dim", audio_dim},   {"text_dim", text_dim},
                      {"latent_dim", latent_dim}, {"layers", layers},         {"heads", heads},
                      {"ff_dim", ff_dim},         {"max_frames", max_frames}, {"dropout", dropout},
                      {"diffusion_steps", diffusion_steps}};
  if (text_frames) j["text_frames"] = text_frames;  // absent: the files of models without it stay as they were
  if (guidance_max > 0) j["guidance_max"] = guidance_max;
  if (noise_shift != 1.0) j["noise_shift"] = noise_shift;
  if (text_gain != 1.0) j["text_gain"] = text_gain;
  if (output_skip > 0) j["output_skip"] = output_skip;
  return j;
}

DenoiserConfig DenoiserConfig::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw Error("denoiser config: expected a JSON object, got " + std::string(j.type_name()));
  DenoiserConfig config;
  const std::pair<const char*, int*> integer_fields[] = {
      {"motion_dim", &config.motion_dim}, {"audio_dim", &config.audio_dim}, {"text_dim", &config.text_dim},
      {"latent_dim", &config.latent_dim}, {"layers", &config.layers},       {"heads", &config.heads},
      {"ff_dim", &config.ff_dim},         {"max_frames", &config.max_frames},
      {"diffusion_steps", &config.diffusion_steps}, {"text_frames", &config.text_frames}};
  const std::pair<const char*, double*> real_fields[] = {
      {"dropout", &config.dropout}, {"guidance_max", &config.guidance_max}, {"noise_shift", &config.noise_shift},
      {"text_gain", &config.text_gain}, {"output_skip", &config.output_skip}};
  for (const auto& [key, value] : j.items()) {
    double* real = nullptr;
    for (const auto& [name, field] : real_fields)
      if (key == name) real = field;
    if (real) {
      if (!value.is_number()) throw Error("denoiser config: '" + key + "' must be a number");
      *real = value.get<double>();
      continue;
    }
    int* target = nullptr;
    for (const auto& [name, field] : integer_fields)
      if (key == name) target = field;
    if (!target) throw Error("denoiser config: unknown key '" + key + "'");
    if (!value.is_number_integer()) throw Error("denoiser config: '" + key + "' must be an integer");
    const auto number = value.get<int64_t>();
    if (number < std::numeric_limits<int>::min() || number > std::numeric_limits<int>::max())
      throw Error("denoiser config: '" + key + "' = " + std::to_string(number) + " is out of range");
    *target = static_cast<int>(number);
  }
  return config;
}

DenoiserImpl::DenoiserImpl(const DenoiserConfig& config) : config_(config) {
  config_.validate();
  const int d = config_.latent_dim;
  motion_in_ = register_module("motion_in", torch::nn::Linear(config_.motion_dim, d));
  audio_in_ = register_module("audio_in", torch::nn::Linear(config_.audio_dim, d));
  text_in_ = register_module("text_in", torch::nn::Linear(config_.text_dim, d));
  // Shared by token 0 ([text ; time]) and the frame tokens ([audio ; motion]), as in the official model.
  token_in_ = register_module("token_in", torch::nn::Linear(2 * d, d));
  time_mlp_ = register_module(
      "time_mlp", torch::nn::Sequential(torch::nn::Linear(d, d), torch::nn::SiLU(), torch::nn::Linear(d, d)));
  const auto layer_options = torch::nn::TransformerEncoderLayerOptions(d, config_.heads)
                                 .dim_feedforward(config_.ff_dim)
                                 .dropout(config_.dropout)
                                 .activation(torch::kGELU);
  // libtorch's encoder layer is post-norm only; the official model uses PyTorch's post-norm default too.
  // The encoder clones one initialised layer, so all layers start equal, as PyTorch's deepcopy does;
  // training separates them because each layer sees different inputs.
  encoder_ = register_module("encoder", torch::nn::TransformerEncoder(
                                            torch::nn::TransformerEncoderOptions(layer_options, config_.layers)));
  if (config_.text_frames) {
    text_frames_in_ = register_module("text_frames_in", torch::nn::Linear(config_.text_dim, d));
    torch::NoGradGuard no_grad;
    text_frames_in_->weight.zero_();
    text_frames_in_->bias.zero_();
  }
  if (config_.guidance_max > 0) {
    // Shaped like time_mlp; its last layer zero-initialised like text_frames_in, so a student grown
    // from an unguided one starts as it was.
    guidance_mlp_ = register_module(
        "guidance_mlp", torch::nn::Sequential(torch::nn::Linear(d, d), torch::nn::SiLU(), torch::nn::Linear(d, d)));
    torch::NoGradGuard no_grad;
    auto last = guidance_mlp_->ptr<torch::nn::LinearImpl>(2);
    last->weight.zero_();
    last->bias.zero_();
  }
  motion_out_ = register_module("motion_out", torch::nn::Linear(d, config_.motion_dim));
  if (config_.output_skip > 0) {
    skip_ = register_module("skip", torch::nn::Linear(config_.motion_dim, config_.motion_dim));
    torch::NoGradGuard no_grad;
    skip_->weight.zero_();
    skip_->bias.zero_();
    signal_share_ = torch::tensor(config_.noise_schedule().alphas_cumprod, torch::kDouble).to(torch::kFloat);
  }
  position_dropout_ = register_module("position_dropout", torch::nn::Dropout(config_.dropout));
  // One table serves frame positions (rows 0..N) and timestep embeddings (rows t), like the official pe.
  const int rows = std::max(config_.max_frames + 1, config_.diffusion_steps);
  positions_ = register_buffer("positions", sinusoidal_table(rows, d));
}

torch::Tensor DenoiserImpl::forward(const torch::Tensor& x_t, const torch::Tensor& t, const torch::Tensor& text,
                                    const torch::Tensor& audio, const torch::Tensor& gamma) {
  const auto fail = [](const std::string& why) { throw Error("denoiser input: " + why); };
  for (const auto& [name, tensor] : {std::pair<const char*, const torch::Tensor*>{"x_t", &x_t},
                                     {"t", &t}, {"text", &text}, {"audio", &audio}})
    if (!tensor->defined()) fail(std::string(name) + " is undefined");
  if (x_t.dim() != 3 || x_t.size(2) != config_.motion_dim)
    fail("x_t must be [B, N, " + std::to_string(config_.motion_dim) + "], got " + shape_text(x_t));
  const int64_t batch = x_t.size(0), frames = x_t.size(1);
  if (batch < 1 || frames < 1) fail("x_t " + shape_text(x_t) + " is empty");
  if (frames > config_.max_frames)
    fail("x_t has " + std::to_string(frames) + " frames, the model takes at most " +
         std::to_string(config_.max_frames));
  if (t.dim() != 1 || t.size(0) != batch)
    fail("t must be [" + std::to_string(batch) + "], got " + shape_text(t));
  if (t.is_floating_point() || t.is_complex() || t.scalar_type() == torch::kBool)
    fail("t must hold integer timesteps");
  if (text.dim() != 2 || text.size(0) != batch || text.size(1) != config_.text_dim)
    fail("text must be [" + std::to_string(batch) + ", " + std::to_string(config_.text_dim) + "], got " +
         shape_text(text));
  if (audio.dim() != 3 || audio.size(0) != batch || audio.size(1) != frames || audio.size(2) != config_.audio_dim)
    fail("audio must be [" + std::to_string(batch) + ", " + std::to_string(frames) + ", " +
         std::to_string(config_.audio_dim) + "], got " + shape_text(audio));
  if (gamma.defined() && config_.guidance_max <= 0)
    fail("this model takes no γ input (it is not a guided student); guidance.h mixes its two branches instead");
  if (gamma.defined() && (gamma.dim() != 1 || gamma.size(0) != batch || !gamma.is_floating_point()))
    fail("gamma must be [" + std::to_string(batch) + "] floating, got " + shape_text(gamma));
  const torch::Tensor row_gamma = config_.guidance_max <= 0 ? torch::Tensor()
                                  : gamma.defined()         ? gamma.to(x_t.options())
                                                            : torch::ones({batch}, x_t.options());
  const int64_t t_min = t.min().item<int64_t>(), t_max = t.max().item<int64_t>();
  if (t_min < 0 || t_max >= config_.diffusion_steps)
    fail("timestep " + std::to_string(t_min < 0 ? t_min : t_max) + " is outside [0, " +
         std::to_string(config_.diffusion_steps) + ")");

  const bool inference = !is_training() && !torch::GradMode::is_enabled();
  const int parts = inference && x_t.device().is_cpu() ? row_parts(batch) : 1;
  if (parts == 1) return predict(x_t, t, text, audio, row_gamma);
  // Sampling on CPU: the rows are independent, so each core takes a slice of them (threads.h).
  std::vector<torch::Tensor> slices(parts);
  run_row_parts(batch, [&](int part, int64_t from, int64_t count) {
    slices[part] = predict(x_t.narrow(0, from, count), t.narrow(0, from, count), text.narrow(0, from, count),
                           audio.narrow(0, from, count),
                           row_gamma.defined() ? row_gamma.narrow(0, from, count) : row_gamma);
  });
  return torch::cat(slices, 0);
}

torch::Tensor DenoiserImpl::predict(const torch::Tensor& x_t, const torch::Tensor& t, const torch::Tensor& text,
                                    const torch::Tensor& audio, const torch::Tensor& gamma) {
  const int64_t frames = x_t.size(1);
  torch::Tensor time_token = time_mlp_->forward(positions_.index_select(0, t.to(torch::kLong)));
  torch::Tensor guidance_token;
  if (gamma.defined()) {
    guidance_token = guidance_mlp_->forward(sinusoids_at(gamma * kGuidanceEmbeddingScale, config_.latent_dim));
    time_token = time_token + guidance_token;
  }
  const torch::Tensor text_token = text_in_->forward(config_.text_gain == 1.0 ? text : text * config_.text_gain);
  const torch::Tensor first = token_in_->forward(torch::cat({text_token, time_token}, -1)).unsqueeze(1);
  torch::Tensor frame_tokens = token_in_->forward(torch::cat({audio_in_->forward(audio), motion_in_->forward(x_t)}, -1));
  // γ reaches every frame token directly too: through token 0 alone (as text does) the measured
  // tiny student learnt to follow γ three times slower.
  if (gamma.defined()) frame_tokens = frame_tokens + guidance_token.unsqueeze(1);
  if (config_.text_frames) {
    // Sentence embeddings are unit length (values of rms 1/√dim): scaled to unit rms, the path's
    // weights learn at the pace of the other inputs' under Adam, whose steps do not scale with inputs.
    const double unit_rms = std::sqrt(static_cast<double>(config_.text_dim));
    frame_tokens = frame_tokens + text_frames_in_->forward(text * unit_rms).unsqueeze(1);
  }
  torch::Tensor tokens = torch::cat({first, frame_tokens}, 1) + positions_.slice(0, 0, frames + 1).unsqueeze(0);
  tokens = position_dropout_->forward(tokens);
  // No padding mask, as in the official model.
  const torch::Tensor encoded = (!is_training() && !torch::GradMode::is_enabled())
                                    ? encode_for_inference(tokens)
                                    : encoder_->forward(tokens.transpose(0, 1)).transpose(0, 1);  // sequence-first
  const torch::Tensor head = motion_out_->forward(encoded.slice(1, 1));
  if (config_.output_skip <= 0) return head;
  const torch::Tensor share = signal_share_.index_select(0, t.to(torch::kCPU, torch::kLong)).to(x_t.options());
  return head + (share * config_.output_skip).view({-1, 1, 1}) * skip_->forward(x_t);
}

// Sampling runs each layer as ATen's fused encoder-layer kernel (what PyTorch's own fast path uses):
// the same post-norm GELU layer, but without the C++ frontend's per-op attention overhead, which
// made small batches slower than a Python loop. Same weights, same result to float rounding (tested).
torch::Tensor DenoiserImpl::encode_for_inference(const torch::Tensor& tokens) const {
  const auto params = encoder_->named_parameters();
  torch::Tensor x = tokens;  // [B, N + 1, d], batch-first as the fused kernel expects
  for (int l = 0; l < config_.layers; ++l) {
    const std::string p = "layers." + std::to_string(l) + ".";
    x = at::_transformer_encoder_layer_fwd(
        x, config_.latent_dim, config_.heads, params[p + "self_attn.in_proj_weight"], params[p + "self_attn.in_proj_bias"],
        params[p + "self_attn.out_proj.weight"], params[p + "self_attn.out_proj.bias"], /*use_gelu=*/true,
        /*norm_first=*/false, /*eps=*/1e-5, params[p + "norm1.weight"], params[p + "norm1.bias"],
        params[p + "norm2.weight"], params[p + "norm2.bias"], params[p + "linear1.weight"], params[p + "linear1.bias"],
        params[p + "linear2.weight"], params[p + "linear2.bias"]);
  }
  return x;
}

int64_t DenoiserImpl::parameter_count() const {
  int64_t count = 0;
  for (const auto& parameter : parameters())
    if (parameter.defined()) count += parameter.numel();
  return count;
}

}  // namespace ft
