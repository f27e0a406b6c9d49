// Noise schedules (DESIGN §8; DESIGN notes §5.1–5.2). Everything is double precision: the cosine
// schedule's last steps have ᾱ near 1e-8, where float32 arithmetic would already distort the posterior.
#include "freetalker/engine/schedule.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "freetalker/base/error.h"

namespace ft {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Continuous-time ᾱ(s) of the cosine schedule (Nichol & Dhariwal), s ∈ [0, 1]; the 0.008 offset keeps
// β tiny but non-zero at the start.
double cosine_alpha_bar(double s) {
  const double angle = (s + 0.008) / 1.008 * kPi / 2.0;
  return std::cos(angle) * std::cos(angle);
}

// Fills every derived array from `betas` (improved-diffusion's GaussianDiffusion.__init__ semantics).
// `kept_alpha_bars`, when given, are used as ᾱ directly instead of the running product of 1 − β: near
// the end of a respaced cosine schedule 1 − β loses ~1e-10 of ᾱ's relative precision.
NoiseSchedule derive(const std::vector<double>& betas, std::vector<int> timestep_map,
                     const std::vector<double>* kept_alpha_bars = nullptr) {
  NoiseSchedule s;
  const std::size_t n = betas.size();
  s.betas = betas;
  s.timestep_map = std::move(timestep_map);
  s.alphas_cumprod.resize(n);
  s.alphas_cumprod_prev.resize(n);
  s.sqrt_alphas_cumprod.resize(n);
  s.sqrt_one_minus_alphas_cumprod.resize(n);
  s.posterior_variance.resize(n);
  s.posterior_log_variance_clipped.resize(n);
  s.posterior_mean_coef1.resize(n);
  s.posterior_mean_coef2.resize(n);

  double cumprod = 1.0;
  for (std::size_t i = 0; i < n; ++i) {
    s.alphas_cumprod_prev[i] = cumprod;
    const double alpha = kept_alpha_bars ? (*kept_alpha_bars)[i] / cumprod : 1.0 - betas[i];
    cumprod = kept_alpha_bars ? (*kept_alpha_bars)[i] : cumprod * alpha;
    s.alphas_cumprod[i] = cumprod;
    const double prev = s.alphas_cumprod_prev[i];
    s.sqrt_alphas_cumprod[i] = std::sqrt(cumprod);
    s.sqrt_one_minus_alphas_cumprod[i] = std::sqrt(1.0 - cumprod);
    s.posterior_variance[i] = betas[i] * (1.0 - prev) / (1.0 - cumprod);
    s.posterior_mean_coef1[i] = betas[i] * std::sqrt(prev) / (1.0 - cumprod);
    s.posterior_mean_coef2[i] = (1.0 - prev) * std::sqrt(alpha) / (1.0 - cumprod);
  }
  // σ²₀ is exactly 0, so its log would be −inf; like improved-diffusion, step 0 borrows σ²₁. Step 0
  // never adds noise, so the value only has to be finite. A one-step schedule has no σ²₁: use β₀.
  for (std::size_t i = 1; i < n; ++i) s.posterior_log_variance_clipped[i] = std::log(s.posterior_variance[i]);
  if (n > 0) {
    s.posterior_log_variance_clipped[0] = n > 1 ? s.posterior_log_variance_clipped[1] : std::log(betas[0]);
  }
  return s;
}

}  // namespace

NoiseSchedule NoiseSchedule::cosine(int steps, double max_beta, double shift) {
  if (steps <= 0) throw Error("cosine schedule: steps must be positive, got " + std::to_string(steps));
  if (!(max_beta > 0.0 && max_beta <= 1.0)) {
    throw Error("cosine schedule: max_beta must lie in (0, 1], got " + std::to_string(max_beta));
  }
  if (!(shift >= 1.0 && shift <= kMaxNoiseShift))
    throw Error("cosine schedule: shift must lie in [1, " + std::to_string(static_cast<int>(kMaxNoiseShift)) + "], got " +
                std::to_string(shift));
  std::vector<double> betas(static_cast<std::size_t>(steps));
  for (int i = 0; i < steps; ++i) {
    const double t1 = static_cast<double>(i) / steps;
    const double t2 = static_cast<double>(i + 1) / steps;
    betas[static_cast<std::size_t>(i)] =
        std::min(1.0 - cosine_alpha_bar(t2) / cosine_alpha_bar(t1), max_beta);
  }
  NoiseSchedule plain = from_betas(betas);
  if (shift == 1.0) return plain;
  // ᾱ/(1 − ᾱ) ÷ shift² at every step ⇔ ᾱ' = ᾱ / (ᾱ + shift²·(1 − ᾱ)), applied to the plain schedule's
  // own ᾱ (so the ratio is exact at every step, the clipped last one included).
  std::vector<double> shifted(betas.size());
  double previous = 1.0;
  for (std::size_t i = 0; i < betas.size(); ++i) {
    const double a = plain.alphas_cumprod[i];
    shifted[i] = a / (a + shift * shift * (1.0 - a));
    betas[i] = 1.0 - shifted[i] / previous;
    previous = shifted[i];
  }
  return derive(betas, plain.timestep_map, &shifted);
}

NoiseSchedule NoiseSchedule::from_betas(const std::vector<double>& betas) {
  if (betas.empty()) throw Error("noise schedule: no betas");
  for (std::size_t i = 0; i < betas.size(); ++i) {
    // β = 1 is allowed (ᾱ becomes 0: pure noise); β = 0 would make 1 − ᾱ₀ zero and the posterior 0/0.
    if (!(betas[i] > 0.0 && betas[i] <= 1.0)) {
      throw Error("noise schedule: beta[" + std::to_string(i) + "] = " + std::to_string(betas[i]) +
                  " is outside (0, 1]");
    }
  }
  std::vector<int> identity(betas.size());
  for (std::size_t i = 0; i < identity.size(); ++i) identity[i] = static_cast<int>(i);
  return derive(betas, std::move(identity));
}

NoiseSchedule NoiseSchedule::respaced(const std::vector<int>& use_timesteps) const {
  if (use_timesteps.empty()) throw Error("respaced schedule: no timesteps given");
  std::vector<double> new_betas;
  std::vector<int> new_map;
  std::vector<double> kept_alpha_bars;
  new_betas.reserve(use_timesteps.size());
  double last_kept_alpha_bar = 1.0;
  int previous = -1;
  for (int t : use_timesteps) {
    if (t < 0 || t >= num_steps()) {
      throw Error("respaced schedule: timestep " + std::to_string(t) + " outside [0, " +
                  std::to_string(num_steps()) + ")");
    }
    if (t <= previous)
      throw Error("respaced schedule: timesteps must be sorted and unique (" + std::to_string(previous) +
                  " then " + std::to_string(t) + ")");
    previous = t;
    // Chosen so that the cumulative product over the kept steps reproduces the base ᾱ at each of them.
    new_betas.push_back(1.0 - alphas_cumprod[static_cast<std::size_t>(t)] / last_kept_alpha_bar);
    last_kept_alpha_bar = alphas_cumprod[static_cast<std::size_t>(t)];
    kept_alpha_bars.push_back(last_kept_alpha_bar);
    // Respacing a respaced schedule must still address the network by its original timesteps.
    new_map.push_back(timestep_map[static_cast<std::size_t>(t)]);
  }
  for (std::size_t i = 0; i < new_betas.size(); ++i) {
    if (!(new_betas[i] > 0.0 && new_betas[i] <= 1.0)) {
      throw Error("respaced schedule: derived beta[" + std::to_string(i) +
                  "] = " + std::to_string(new_betas[i]) + " is outside (0, 1]");
    }
  }
  return derive(new_betas, std::move(new_map), &kept_alpha_bars);
}

std::vector<int> evenly_spaced_timesteps(int base_steps, int count) {
  if (base_steps <= 0) throw Error("evenly spaced timesteps: base steps must be positive");
  if (count <= 0 || count > base_steps) {
    throw Error("evenly spaced timesteps: count " + std::to_string(count) + " must lie in [1, " +
                std::to_string(base_steps) + "]");
  }
  // A single step must be the noisiest one: the sampler starts from pure noise, and a network told
  // t = 0 would treat that noise as an almost clean motion (improved-diffusion would keep 0 here).
  if (count == 1) return {base_steps - 1};
  // improved-diffusion's space_timesteps with one section: a fractional stride accumulated by addition
  // and rounded half-to-even (Python's round), so the chosen steps match it exactly.
  const double stride = static_cast<double>(base_steps - 1) / (count - 1);
  std::vector<int> steps;
  steps.reserve(static_cast<std::size_t>(count));
  double position = 0.0;
  for (int i = 0; i < count; ++i) {
    const int step = static_cast<int>(std::nearbyint(position));
    if (steps.empty() || step > steps.back()) steps.push_back(step);  // dedupe like Python's set()
    position += stride;
  }
  return steps;
}

}  // namespace ft
