// Diffusion noise schedules (DESIGN §8), computed in double precision, torch-free.
//
//   ft::NoiseSchedule base = ft::NoiseSchedule::cosine(1000);       // β₀ = 4.128e-5, ᾱ[899] = 0.02409
//   ft::NoiseSchedule draft = base.respaced(ft::evenly_spaced_timesteps(1000, 50));   // 50 steps
//   int model_t = draft.timestep_map[k];   // the timestep the network sees at step k
//   ft::NoiseSchedule noisier = ft::NoiseSchedule::cosine(1000, ft::kCosineMaxBeta, 4.0);   // SNR ÷ 16 at every t
//
// A respaced schedule keeps the kept steps' ᾱ and derives new β from them (improved-diffusion's
// space_timesteps), so DDPM and DDIM over any subset of steps use the same formulas as the full one.
#pragma once

#include <vector>

namespace ft {

// The cosine schedule's cap on β (improved-diffusion's): the last step stays a finite one.
inline constexpr double kCosineMaxBeta = 0.999;
// The largest SNR shift a schedule takes (SNR ÷ 4096): beyond it every step but the first few is noise.
inline constexpr double kMaxNoiseShift = 64.0;

struct NoiseSchedule {
  std::vector<double> betas;
  std::vector<double> alphas_cumprod;        // ᾱ_t
  std::vector<double> alphas_cumprod_prev;   // ᾱ_{t−1}, 1 at t = 0
  std::vector<double> sqrt_alphas_cumprod, sqrt_one_minus_alphas_cumprod;
  std::vector<double> posterior_variance;              // fixed-small σ²_t = β_t(1−ᾱ_{t−1})/(1−ᾱ_t)
  std::vector<double> posterior_log_variance_clipped;  // log σ²_t with t = 0 taking σ²₁
  std::vector<double> posterior_mean_coef1, posterior_mean_coef2;  // μ = c1·x̂0 + c2·x_t
  std::vector<int> timestep_map;  // network timestep of each step (identity for a base schedule)

  int num_steps() const { return static_cast<int>(betas.size()); }
  // shift > 1 divides the signal-to-noise ratio ᾱ/(1 − ᾱ) of every step by shift² (log-SNR lowered by
  // 2 ln shift, the "shifted" schedules of Hoogeboom et al. 2023, simple diffusion): for data as
  // redundant as motion features, the plain schedule leaves x0 readable from x_t until its last few
  // percent of steps (docs/MODEL.md, "Where text can act"). shift = 1 is the plain cosine, bit for bit.
  static NoiseSchedule cosine(int steps = 1000, double max_beta = kCosineMaxBeta, double shift = 1.0);
  static NoiseSchedule from_betas(const std::vector<double>& betas);  // throws ft::Error for β ∉ (0, 1]
  // A schedule over the given base timesteps (sorted, unique, within range).
  NoiseSchedule respaced(const std::vector<int>& use_timesteps) const;
};

// `count` timesteps spread evenly over [0, base_steps), always including 0 and base_steps − 1.
std::vector<int> evenly_spaced_timesteps(int base_steps, int count);

}  // namespace ft
