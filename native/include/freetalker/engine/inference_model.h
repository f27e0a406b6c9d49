// A trained model made ready to sample, loaded once: the .ftm bundle (denoiser in eval mode on its
// device), its text encoder, and the sampler settings a user's steps/method map to. generate() and the
// evaluation subjects both start here.
//
//   ft::InferenceModel m = ft::InferenceModel::load("assets/models/default.ftm", "auto");
//   torch::Tensor e = ft::encode_prompts(m, {"waves with the right hand"});   // [1, text_dim], CPU
//   ft::SamplerConfig s = m.sampler(50, "ddpm");                              // steps capped at the model's chain
//   ft::SamplerConfig d = m.sampler(12, "ddim", 0.8);                         // DDIM with η = 0.8
#pragma once

#include <string>
#include <vector>

#include <torch/torch.h>

#include "freetalker/engine/model_file.h"
#include "freetalker/engine/sampler.h"
#include "freetalker/engine/text_encoder.h"

namespace ft {

struct InferenceModel {
  std::string path;                        // the .ftm file it came from
  ModelBundle bundle;
  TextEncoder text = TextEncoder::none();
  torch::Device device = torch::kCPU;

  // Throws ft::Error naming the file (unreadable, wrong format) or the device (cuda without CUDA).
  static InferenceModel load(const std::string& path, const std::string& device = "cpu");

  std::string directory() const;   // where the model's relative paths (CLIP tower, WavLM module) resolve
  // method: ddpm | ddim; eta and smoothing as in SamplerConfig
  SamplerConfig sampler(int steps, const std::string& method, double eta = 0.0, double smoothing = 0.0) const;
};

// cpu | cuda | auto (CUDA when libtorch has it). Throws ft::Error for cuda without CUDA.
torch::Device inference_device(const std::string& name);

// The text embedding of each prompt, [N, text_dim] float32 on the CPU, without autograd.
torch::Tensor encode_prompts(InferenceModel& model, const std::vector<std::string>& prompts);

}  // namespace ft
