#include "freetalker/engine/inference_model.h"

#include <algorithm>
#include <filesystem>

#include "freetalker/base/error.h"

namespace ft {

torch::Device inference_device(const std::string& name) {
  const bool cuda = torch::cuda::is_available();
  if (name == "cuda" && !cuda) throw Error("generate: device 'cuda' requested but CUDA is not available; use cpu or auto");
  return (name == "cpu" || !cuda) ? torch::Device(torch::kCPU) : torch::Device(torch::kCUDA);
}

InferenceModel InferenceModel::load(const std::string& path, const std::string& device) {
  InferenceModel m;
  m.path = path;
  m.device = inference_device(device);
  m.bundle = load_model(path);
  m.text = TextEncoder::from_bundle(m.bundle, m.directory());
  m.bundle.denoiser->to(m.device);
  m.bundle.denoiser->eval();
  m.text.to(m.device);
  m.text.train(false);
  return m;
}

std::string InferenceModel::directory() const { return std::filesystem::path(path).parent_path().string(); }

SamplerConfig InferenceModel::sampler(int steps, const std::string& method, double eta, double smoothing) const {
  SamplerConfig s;
  s.steps = std::min(steps, bundle.config.diffusion_steps);
  s.method = method == "ddim" ? SamplerMethod::ddim : SamplerMethod::ddpm;
  s.eta = eta;
  s.smoothing = smoothing;
  s.device = device;
  return s;
}

torch::Tensor encode_prompts(InferenceModel& model, const std::vector<std::string>& prompts) {
  torch::NoGradGuard no_grad;
  return model.text.encode(prompts, model.device).to(torch::kCPU);
}

}  // namespace ft
