// DDPM ancestral sampling from x̂0, respaced DDPM and DDIM (η in [0, 1]), with inpainting (DESIGN §8;
// DESIGN notes §5.2). The schedule stays in double; only the per-step scalars enter the tensors.
#include "freetalker/engine/sampler.h"

#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "freetalker/base/error.h"

namespace ft {

std::function<torch::Tensor(at::IntArrayRef)> per_item_noise(const std::vector<std::uint64_t>& seeds) {
  auto generators = std::make_shared<std::vector<at::Generator>>();
  for (std::uint64_t s : seeds) generators->push_back(at::detail::createCPUGenerator(s));
  return [generators](at::IntArrayRef shape) {
    std::vector<torch::Tensor> rows;
    for (auto& g : *generators) rows.push_back(torch::randn(shape.slice(1), g, torch::kFloat32));
    return torch::stack(rows);
  };
}
namespace {

std::string shape_text(at::IntArrayRef shape) {
  std::ostringstream out;
  out << shape;
  return out.str();
}

// The schedule the chain walks: the base itself, or the base respaced evenly to `steps`.
NoiseSchedule schedule_for(const NoiseSchedule& base, int steps) {
  if (steps > base.num_steps()) {
    throw Error("sampler: steps " + std::to_string(steps) + " exceeds the schedule's " +
                std::to_string(base.num_steps()) + " steps");
  }
  if (steps == base.num_steps()) return base;
  return base.respaced(evenly_spaced_timesteps(base.num_steps(), steps));
}

// Either the caller's noise hook or a seeded CPU generator; one object so the draw order is the same
// whichever source is used.
class NoiseSource {
 public:
  NoiseSource(const SampleHooks& hooks, std::uint64_t seed, torch::TensorOptions chain_options)
      : hook_(hooks.noise), chain_options_(chain_options) {
    if (!hook_) generator_ = at::detail::createCPUGenerator(seed);
  }

  torch::Tensor draw(at::IntArrayRef shape) {
    torch::Tensor z;
    if (hook_) {
      z = hook_(shape);
      if (!z.defined() || z.sizes() != shape) {
        throw Error("sampler: noise hook returned " + (z.defined() ? shape_text(z.sizes()) : "nothing") +
                    ", expected " + shape_text(shape));
      }
    } else {
      // Drawn on the CPU in float32 whatever the chain's device and dtype: the seed alone fixes it.
      z = torch::randn(shape, generator_, torch::TensorOptions().dtype(torch::kFloat32));
    }
    return z.to(chain_options_);
  }

 private:
  std::function<torch::Tensor(at::IntArrayRef)> hook_;
  torch::TensorOptions chain_options_;
  at::Generator generator_;
};

struct Inpainting {
  torch::Tensor keep;  // m: how much of the target to keep
  torch::Tensor target;
  torch::Tensor free;  // 1 − m, computed once
  bool enabled() const { return keep.defined(); }
};

Inpainting prepare_inpainting(const SampleHooks& hooks, at::IntArrayRef shape, torch::TensorOptions options) {
  const bool has_mask = hooks.inpaint_mask.defined() && hooks.inpaint_mask.numel() > 0;
  const bool has_target = hooks.inpaint_target.defined() && hooks.inpaint_target.numel() > 0;
  if (!has_mask && !has_target) return {};
  if (has_mask != has_target) throw Error("sampler: inpainting needs both inpaint_mask and inpaint_target");
  if (hooks.inpaint_target.sizes() != shape) {
    throw Error("sampler: inpaint_target shape " + shape_text(hooks.inpaint_target.sizes()) +
                " does not match the sample shape " + shape_text(shape));
  }
  const auto mask_shape = hooks.inpaint_mask.sizes();
  bool broadcasts = mask_shape.size() == shape.size();
  for (std::size_t i = 0; broadcasts && i < shape.size(); ++i) {
    broadcasts = mask_shape[i] == shape[i] || mask_shape[i] == 1;
  }
  if (!broadcasts) {
    throw Error("sampler: inpaint_mask shape " + shape_text(mask_shape) + " does not broadcast to " +
                shape_text(shape));
  }
  Inpainting in;
  in.keep = hooks.inpaint_mask.to(options);
  in.target = hooks.inpaint_target.to(options);
  if (in.keep.min().item<double>() < 0.0 || in.keep.max().item<double>() > 1.0) {
    throw Error("sampler: inpaint_mask values must lie in [0, 1]");
  }
  in.free = 1.0 - in.keep;
  return in;
}

// hooks.smoothing_weight on the chain's device, checked: [B, N, 1] with values in [0, 1].
torch::Tensor smoothing_weight(const SampleHooks& hooks, at::IntArrayRef shape, const torch::TensorOptions& options) {
  const torch::Tensor& w = hooks.smoothing_weight;
  if (w.dim() != 3 || w.size(0) != shape[0] || w.size(1) != shape[1] || w.size(2) != 1)
    throw Error("sampler: smoothing_weight must be [" + std::to_string(shape[0]) + ", " + std::to_string(shape[1]) +
                ", 1], got " + shape_text(w.sizes()));
  if (w.min().item<double>() < 0.0 || w.max().item<double>() > 1.0) throw Error("sampler: smoothing_weight values must lie in [0, 1]");
  return w.to(options);
}

// The step index the chain starts from: the last one for pure noise, else the partial re-noising
// point (0.9 of 1000 steps → index 899, the official second take's "skip 100").
int start_index(const SamplerConfig& config, int steps) {
  if (config.start_fraction >= 1.0) return steps - 1;
  const long rounded = std::lround(config.start_fraction * steps);
  if (rounded < 1) {
    throw Error("sampler: start_fraction " + std::to_string(config.start_fraction) + " leaves no step of " +
                std::to_string(steps));
  }
  return static_cast<int>(rounded) - 1;
}

// One DDIM step from x_t to x_{t−1} given x̂0: the noise x_t implies is kept with weight
// √(1 − ᾱ_{t−1} − σ²) and σ of fresh noise is added, σ² = η² β̃_t (the DDPM posterior's variance at η = 1).
torch::Tensor ddim_step(const torch::Tensor& x, const torch::Tensor& x0, const NoiseSchedule& schedule, std::size_t i,
                        double eta, NoiseSource& noise) {
  const double sqrt_one_minus = schedule.sqrt_one_minus_alphas_cumprod[i];
  const torch::Tensor eps = (x - x0 * schedule.sqrt_alphas_cumprod[i]) / sqrt_one_minus;
  const double alpha_bar_prev = schedule.alphas_cumprod_prev[i];
  if (eta == 0.0) return x0 * std::sqrt(alpha_bar_prev) + eps * std::sqrt(1.0 - alpha_bar_prev);
  const double alpha_bar = schedule.alphas_cumprod[i];
  const double sigma2 = eta * eta * (1.0 - alpha_bar_prev) / (sqrt_one_minus * sqrt_one_minus) *
                        (1.0 - alpha_bar / alpha_bar_prev);
  return x0 * std::sqrt(alpha_bar_prev) + eps * std::sqrt(std::max(0.0, 1.0 - alpha_bar_prev - sigma2)) +
         noise.draw(x.sizes()) * std::sqrt(sigma2);
}

}  // namespace

torch::Tensor smooth_over_time(const torch::Tensor& x, double sigma) {
  if (!(sigma >= 0.0)) throw Error("smooth_over_time: sigma must be ≥ 0, got " + std::to_string(sigma));
  if (sigma == 0.0) return x;
  if (x.dim() != 3) throw Error("smooth_over_time: x must be [B, N, D], got " + shape_text(x.sizes()));
  const int64_t radius = static_cast<int64_t>(std::ceil(3.0 * sigma));
  torch::Tensor kernel = torch::arange(-radius, radius + 1, x.options());
  kernel = torch::exp(-0.5 * kernel * kernel / (sigma * sigma));
  kernel = (kernel / kernel.sum()).view({1, 1, -1});
  const int64_t B = x.size(0), N = x.size(1), D = x.size(2);
  namespace F = torch::nn::functional;
  const torch::Tensor rows = F::pad(x.permute({0, 2, 1}).reshape({B * D, 1, N}),
                                    F::PadFuncOptions({radius, radius}).mode(torch::kReplicate));
  return torch::conv1d(rows, kernel).reshape({B, D, N}).permute({0, 2, 1}).contiguous();
}

void SamplerConfig::validate() const {
  if (steps <= 0) throw Error("sampler config: steps must be positive, got " + std::to_string(steps));
  if (!(start_fraction > 0.0 && start_fraction <= 1.0)) {
    throw Error("sampler config: start_fraction must lie in (0, 1], got " + std::to_string(start_fraction));
  }
  if (!(eta >= 0.0 && eta <= 1.0)) throw Error("sampler config: eta must lie in [0, 1], got " + std::to_string(eta));
  if (!(smoothing >= 0.0 && smoothing <= kMaxSmoothingFrames)) {
    throw Error("sampler config: smoothing must lie in [0, " + std::to_string(kMaxSmoothingFrames) + "] frames, got " +
                std::to_string(smoothing));
  }
  if (!(weighted_smoothing >= 0.0 && weighted_smoothing <= kMaxSmoothingFrames)) {
    throw Error("sampler config: weighted_smoothing must lie in [0, " + std::to_string(kMaxSmoothingFrames) +
                "] frames, got " + std::to_string(weighted_smoothing));
  }
  if (method != SamplerMethod::ddpm && method != SamplerMethod::ddim) {
    throw Error("sampler config: unknown method");
  }
  if (!(dtype == torch::kFloat32 || dtype == torch::kFloat64)) {
    throw Error("sampler config: dtype must be float32 or float64");
  }
}

torch::Tensor sample(const X0Predictor& predict, at::IntArrayRef shape_ref, const NoiseSchedule& base,
                     const SamplerConfig& config, const SampleHooks& hooks) {
  config.validate();
  if (!predict) throw Error("sampler: no predictor");
  const std::vector<int64_t> shape(shape_ref.begin(), shape_ref.end());
  if (shape.size() != 3 || shape[0] <= 0 || shape[1] <= 0 || shape[2] <= 0) {
    throw Error("sampler: shape must be [B, N, D] with positive sizes, got " + shape_text(shape));
  }
  const NoiseSchedule schedule = schedule_for(base, config.steps);
  const int first = start_index(config, schedule.num_steps());
  const auto options = torch::TensorOptions().dtype(config.dtype).device(config.device);
  const Inpainting inpaint = prepare_inpainting(hooks, shape, options);
  const bool renoise = config.start_fraction < 1.0;
  if (renoise) {
    if (!hooks.x_start.defined() || hooks.x_start.numel() == 0) {
      throw Error("sampler: start_fraction < 1 needs hooks.x_start, the motion to re-noise");
    }
    if (hooks.x_start.sizes() != at::IntArrayRef(shape)) {
      throw Error("sampler: x_start shape " + shape_text(hooks.x_start.sizes()) +
                  " does not match the sample shape " + shape_text(shape));
    }
  }

  torch::NoGradGuard no_grad;
  NoiseSource noise(hooks, config.seed, options);
  torch::Tensor x;
  if (renoise) {
    const auto k = static_cast<std::size_t>(first);
    x = hooks.x_start.to(options) * schedule.sqrt_alphas_cumprod[k] +
        noise.draw(shape) * schedule.sqrt_one_minus_alphas_cumprod[k];
  } else {
    x = noise.draw(shape);
  }

  const int total = first + 1;
  for (int k = first; k >= 0; --k) {
    if (hooks.cancel != nullptr && hooks.cancel->load()) throw Cancelled();
    const auto i = static_cast<std::size_t>(k);
    const int model_t = schedule.timestep_map[i];
    const torch::Tensor t = torch::full({shape[0]}, static_cast<int64_t>(model_t),
                                        torch::TensorOptions().dtype(torch::kInt64).device(config.device));
    torch::Tensor x0 = predict(x, t);
    if (!x0.defined() || x0.sizes() != at::IntArrayRef(shape)) {
      throw Error("sampler: predictor returned " + (x0.defined() ? shape_text(x0.sizes()) : "nothing") +
                  ", expected " + shape_text(shape));
    }
    x0 = x0.to(options);
    if (inpaint.enabled()) x0 = inpaint.free * x0 + inpaint.keep * inpaint.target;
    if (hooks.edit_x0) hooks.edit_x0(x0, k);

    if (k == 0) {
      // Both posteriors reduce to x̂0 at the last step (ᾱ_{−1} = 1). Returning it directly keeps
      // inpainted frames exact, where c1₀ = β₀ / (1 − ᾱ₀) would be 1 only up to rounding.
      x = x0;
    } else if (config.method == SamplerMethod::ddpm) {
      x = x0 * schedule.posterior_mean_coef1[i] + x * schedule.posterior_mean_coef2[i] +
          noise.draw(shape) * std::exp(0.5 * schedule.posterior_log_variance_clipped[i]);
    } else {
      x = ddim_step(x, x0, schedule, i, config.eta, noise);
    }

    if (hooks.progress) {
      SampleProgress progress;
      progress.step = total - k;
      progress.total = total;
      progress.timestep = model_t;
      progress.x0_hat = &x0;
      hooks.progress(progress);
    }
  }
  const bool weighted = config.weighted_smoothing > 0.0 && hooks.smoothing_weight.defined();
  if (weighted) {
    const torch::Tensor w = smoothing_weight(hooks, shape, options);
    x = x + w * (smooth_over_time(x, config.weighted_smoothing) - x);
  }
  if (config.smoothing > 0.0) x = smooth_over_time(x, config.smoothing);
  if ((weighted || config.smoothing > 0.0) && inpaint.enabled()) x = inpaint.free * x + inpaint.keep * inpaint.target;
  return x;
}

}  // namespace ft
