#!/usr/bin/env python3
"""Golden values for the noise schedule and the samplers (native/src/engine/schedule.cc, sampler.cc).

Re-run from the repository root with plain numpy (no torch, never the project itself):

    /usr/bin/python3 tests/golden/make_sampler_golden.py

This is an INDEPENDENT implementation written from the math in DESIGN notes §5 and
improved-diffusion's conventions (cosine betas, posterior coefficients, fixed-small clipped log
variance, space_timesteps, SpacedDiffusion, p_sample, ddim_sample with eta = 0). It deliberately uses
the reference formulas (e.g. eps from sqrt_recip_alphas_cumprod, the posterior mean at t = 0) rather
than the C++ shortcuts, so agreement checks the math and not a transcription.

Both sides use the analytic x0 predictor  x0_hat = tanh(0.5 * x_t) * (1 - t / 1000) + 0.1  (t = network
timestep per batch item). The noise is drawn here with fixed seeds, stored as float32, and fed to the
C++ sampler through SampleHooks::noise in its documented order:
  [0]   the starting noise (x_T, or the q(x_t | x_start) noise for partial re-noising),
  [1..] DDPM only: one draw per step k > 0, in sampling order (k = first .. 1).
Expected outputs are float64 computed from the float32 noise promoted to float64.
"""
import math
import os

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
T = 1000


def cosine_betas(steps, max_beta=0.999):
    def alpha_bar(s):
        return math.cos((s + 0.008) / 1.008 * math.pi / 2) ** 2
    return np.array([min(1 - alpha_bar((i + 1) / steps) / alpha_bar(i / steps), max_beta)
                     for i in range(steps)], dtype=np.float64)


class Diffusion:
    def __init__(self, betas, timestep_map=None):
        self.betas = np.asarray(betas, dtype=np.float64)
        n = len(self.betas)
        self.timestep_map = list(range(n)) if timestep_map is None else list(timestep_map)
        alphas = 1.0 - self.betas
        self.alphas_cumprod = np.cumprod(alphas)
        self.alphas_cumprod_prev = np.append(1.0, self.alphas_cumprod[:-1])
        self.sqrt_alphas_cumprod = np.sqrt(self.alphas_cumprod)
        self.sqrt_one_minus_alphas_cumprod = np.sqrt(1.0 - self.alphas_cumprod)
        self.sqrt_recip_alphas_cumprod = np.sqrt(1.0 / self.alphas_cumprod)
        self.sqrt_recipm1_alphas_cumprod = np.sqrt(1.0 / self.alphas_cumprod - 1)
        self.posterior_variance = self.betas * (1.0 - self.alphas_cumprod_prev) / (1.0 - self.alphas_cumprod)
        self.posterior_log_variance_clipped = np.log(
            np.append(self.posterior_variance[1], self.posterior_variance[1:]))
        self.posterior_mean_coef1 = self.betas * np.sqrt(self.alphas_cumprod_prev) / (1.0 - self.alphas_cumprod)
        self.posterior_mean_coef2 = ((1.0 - self.alphas_cumprod_prev) * np.sqrt(alphas)
                                     / (1.0 - self.alphas_cumprod))

    def rows(self):
        return np.stack([self.betas, self.alphas_cumprod, self.alphas_cumprod_prev, self.posterior_variance,
                         self.posterior_log_variance_clipped, self.posterior_mean_coef1,
                         self.posterior_mean_coef2])


def space_timesteps(num_timesteps, count):
    # improved-diffusion's space_timesteps(num_timesteps, [count]) (one section).
    frac_stride = 1 if count <= 1 else (num_timesteps - 1) / (count - 1)
    cur, taken = 0.0, []
    for _ in range(count):
        taken.append(round(cur))
        cur += frac_stride
    return sorted(set(taken))


def respaced(base, use):
    use = set(use)
    last, betas, tmap = 1.0, [], []
    for i, ab in enumerate(base.alphas_cumprod):
        if i in use:
            betas.append(1 - ab / last)
            last = ab
            tmap.append(i)
    return Diffusion(betas, tmap)


def predict_x0(x, t_model):
    return np.tanh(0.5 * x) * (1.0 - t_model / 1000.0) + 0.1


def run(diff, method, noise, start_fraction=1.0, x_start=None, mask=None, target=None):
    noise = noise.astype(np.float64)
    n = len(diff.betas)
    draws = iter(noise)
    if start_fraction < 1.0:
        first = int(math.floor(start_fraction * n + 0.5)) - 1
        x = diff.sqrt_alphas_cumprod[first] * x_start + diff.sqrt_one_minus_alphas_cumprod[first] * next(draws)
    else:
        first = n - 1
        x = next(draws)
    for k in range(first, -1, -1):
        x0 = predict_x0(x, float(diff.timestep_map[k]))
        if mask is not None:
            x0 = x0 * (1 - mask) + target * mask
        if method == "ddpm":
            mean = diff.posterior_mean_coef1[k] * x0 + diff.posterior_mean_coef2[k] * x
            z = next(draws) if k > 0 else np.zeros_like(x)
            x = mean + (1.0 if k > 0 else 0.0) * np.exp(0.5 * diff.posterior_log_variance_clipped[k]) * z
        else:
            eps = (diff.sqrt_recip_alphas_cumprod[k] * x - x0) / diff.sqrt_recipm1_alphas_cumprod[k]
            ab_prev = diff.alphas_cumprod_prev[k]
            x = x0 * np.sqrt(ab_prev) + np.sqrt(1 - ab_prev) * eps
    assert next(draws, None) is None, "noise count does not match the documented order"
    return x


def noise_for(seed, count, shape):
    return np.random.default_rng(seed).standard_normal((count,) + shape).astype(np.float32)


def save(name, array):
    np.save(os.path.join(HERE, name + ".npy"), np.ascontiguousarray(array))


def main():
    base = Diffusion(cosine_betas(T))
    assert abs(base.betas[0] - 4.128e-5) < 1e-8 and abs(base.alphas_cumprod[899] - 0.02409) < 1e-5

    indices = np.array([0, 1, 2, 10, 100, 500, 899, 998, 999], dtype=np.int64)
    save("sched_indices", indices)
    save("sched_base", base.rows()[:, indices])
    resp50 = respaced(base, space_timesteps(T, 50))
    save("sched_resp50", resp50.rows())
    save("sched_resp50_map", np.array(resp50.timestep_map, dtype=np.int64))

    counts = [2, 3, 7, 10, 50, 100, 250, 999, 1000]
    save("spaced_counts", np.array(counts, dtype=np.int64))
    save("spaced_steps", np.concatenate([space_timesteps(T, c) for c in counts]).astype(np.int16))

    small, full_shape = (2, 6, 5), (2, 3, 2)
    # Full 1000-step DDPM on a smaller shape so the stored noise stays ~50 kB.
    noise = noise_for(1, T, full_shape)
    save("ddpm1000_noise", noise)
    save("ddpm1000_out", run(base, "ddpm", noise))

    spaced10 = respaced(base, space_timesteps(T, 10))
    noise = noise_for(2, 10, small)
    save("ddpm10_noise", noise)
    save("ddpm10_out", run(spaced10, "ddpm", noise))

    # Soft inpainting on the same noise: per-frame mask broadcast over the feature axis.
    rng = np.random.default_rng(3)
    mask = np.array([[1.0, 0.85, 0.5, 0.2, 0.0, 1.0], [0.0, 0.0, 0.3, 0.6, 0.9, 1.0]]).reshape(2, 6, 1)
    target = rng.standard_normal(small)
    save("inpaint_mask", mask)
    save("inpaint_target", target)
    save("ddpm10_inpaint_out", run(spaced10, "ddpm", noise, mask=mask, target=target))

    noise = noise_for(4, 1, small)
    save("ddim10_noise", noise)
    save("ddim10_out", run(spaced10, "ddim", noise))

    # Partial re-noising at 0.9 of 10 steps: starts at step index 8.
    x_start = np.random.default_rng(5).standard_normal(small)
    save("partial_x_start", x_start)
    noise = noise_for(6, 9, small)
    save("ddpm10_partial_noise", noise)
    save("ddpm10_partial_out", run(spaced10, "ddpm", noise, start_fraction=0.9, x_start=x_start))
    noise = noise_for(7, 1, small)
    save("ddim10_partial_noise", noise)
    save("ddim10_partial_out", run(spaced10, "ddim", noise, start_fraction=0.9, x_start=x_start))


if __name__ == "__main__":
    main()
