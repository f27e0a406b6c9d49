// The tiny network the engine tests share (latent 16, 2 heads, FFN 32: milliseconds per forward on one
// core). Tests vary only what they are about: depth, window, chain length.
#pragma once

#include "freetalker/engine/denoiser.h"

inline ft::DenoiserConfig tiny_denoiser_config(int layers, int max_frames, int diffusion_steps = 1000) {
  ft::DenoiserConfig config;
  config.latent_dim = 16;
  config.layers = layers;
  config.heads = 2;
  config.ff_dim = 32;
  config.max_frames = max_frames;
  config.diffusion_steps = diffusion_steps;
  return config;
}
