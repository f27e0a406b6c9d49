// Model subjects for evaluation (evaluation_engine.h): batched guided sampling of clip requests.
#include <unistd.h>

#include <filesystem>
#include <memory>

#include "freetalker/base/error.h"
#include "freetalker/engine/evaluation_engine.h"
#include "freetalker/engine/model_file.h"
#include "freetalker/engine/sampler.h"
#include "freetalker/engine/text_encoder.h"
#include "freetalker/engine/threads.h"

namespace ft {
namespace {

struct LoadedModel {
  std::string path;
  ModelBundle bundle;
  TextEncoder text = TextEncoder::none();
  std::string temporary;   // a file to remove with the subject (the untrained model)

  ~LoadedModel() {
    std::error_code ignored;
    if (!temporary.empty()) std::filesystem::remove(temporary, ignored);
  }
};

std::vector<Matrix> sample_requests(LoadedModel& m, const EvalSamplingConfig& config, const std::vector<ClipRequest>& requests) {
  const ThreadCountScope threads(config.threads);
  torch::NoGradGuard no_grad;
  const DenoiserConfig& net = m.bundle.config;
  const NoiseSchedule schedule = NoiseSchedule::cosine(net.diffusion_steps);
  for (size_t i = 0; i < requests.size(); ++i) {
    const ClipRequest& r = requests[i];
    if (r.frames < 2 || r.frames > net.max_frames)
      throw Error("eval: request " + std::to_string(i) + " has " + std::to_string(r.frames) + " frames; the model " + m.path +
                  " takes 2.." + std::to_string(net.max_frames));
    if (r.audio.size() > 0 && (r.audio.rows() != r.frames || r.audio.cols() != net.audio_dim))
      throw Error("eval: request " + std::to_string(i) + " has audio of the wrong shape for " + m.path);
  }
  // Every clip is sampled in the model's full window and cropped, as DoubleTake does: the network was
  // trained on full windows (short clips zero-padded), so shorter sequences are out of its distribution.
  const int frames = net.max_frames;
  std::vector<Matrix> out(requests.size());
  const torch::Tensor mean = m.bundle.mean.to(torch::kFloat), std = m.bundle.std.to(torch::kFloat);
  for (size_t first = 0; first < requests.size(); first += size_t(config.max_batch)) {
    const size_t count = std::min(requests.size() - first, size_t(config.max_batch));
    const int64_t b = int64_t(count);
    GuidedConditions cond;
    std::vector<std::string> prompts;
    cond.audio = torch::zeros({b, frames, net.audio_dim});
    for (size_t k = 0; k < count; ++k) {
      const ClipRequest& r = requests[first + k];
      prompts.push_back(r.text);
      cond.has_text.push_back(!r.text.empty());
      cond.gamma.push_back(r.gamma);
      if (r.audio.size() > 0)
        std::copy(r.audio.data(), r.audio.data() + r.audio.size(), cond.audio[int64_t(k)].data_ptr<float>());
    }
    cond.text = m.text.encode(prompts);
    SamplerConfig sampler;
    sampler.steps = std::min(config.steps, net.diffusion_steps);
    sampler.method = config.method == "ddim" ? SamplerMethod::ddim : SamplerMethod::ddpm;
    std::vector<std::uint64_t> seeds;
    for (size_t k = 0; k < count; ++k) seeds.push_back(requests[first + k].seed);
    SampleHooks hooks;
    hooks.noise = per_item_noise(seeds);   // a request's motion does not depend on its batch
    const torch::Tensor x0 = sample(guided_predictor(m.bundle.denoiser, cond), {b, frames, net.motion_dim}, schedule, sampler, hooks);
    const torch::Tensor rows = (x0 * std + mean).to(torch::kDouble).contiguous();
    for (size_t k = 0; k < count; ++k) {
      const torch::Tensor one = rows[int64_t(k)].narrow(0, 0, requests[first + k].frames).contiguous();
      out[first + k] = Eigen::Map<const Matrix>(one.data_ptr<double>(), requests[first + k].frames, net.motion_dim);
    }
  }
  return out;
}

EvalSubject subject_for(const std::string& name, std::shared_ptr<LoadedModel> m, const EvalSamplingConfig& config) {
  EvalSubject s;
  s.name = name;
  s.sample = [m, config](const std::vector<ClipRequest>& requests) { return sample_requests(*m, config, requests); };
  s.generate_timeline = [m, config](const Timeline& timeline, bool handshakes) {
    GenerateConfig g;
    g.model = m->temporary.empty() ? m->path : m->temporary;
    g.steps = config.steps;
    g.method = config.method;
    g.max_batch = config.max_batch;
    g.threads = config.threads;
    g.handshakes = handshakes;
    return generate(timeline, g);
  };
  return s;
}

std::shared_ptr<LoadedModel> load(const std::string& path) {
  auto m = std::make_shared<LoadedModel>();
  m->path = path;
  m->bundle = load_model(path);
  m->bundle.denoiser->eval();
  m->text = TextEncoder::from_bundle(m->bundle, std::filesystem::path(path).parent_path().string());
  m->text.train(false);
  return m;
}

}  // namespace

void EvalSamplingConfig::validate() const {
  if (steps < 1 || steps > 1000) throw Error("eval: 'steps' must be in [1, 1000]");
  if (method != "ddpm" && method != "ddim") throw Error("eval: 'method' must be ddpm or ddim, got '" + method + "'");
  if (max_batch < 1) throw Error("eval: 'max_batch' must be ≥ 1");
  if (threads < 0) throw Error("eval: 'threads' must be 0 (all cores) or positive");
}

EvalSubject model_subject(const std::string& name, const std::string& model_path, const EvalSamplingConfig& config) {
  config.validate();
  return subject_for(name, load(model_path), config);
}

EvalSubject untrained_subject(const std::string& name, const std::string& model_path, const EvalSamplingConfig& config,
                              std::uint64_t seed) {
  config.validate();
  std::shared_ptr<LoadedModel> m = load(model_path);
  ModelBundle fresh = ModelBundle::create(m->bundle.config, seed);
  fresh.mean = m->bundle.mean;
  fresh.std = m->bundle.std;
  fresh.text_encoder = m->bundle.text_encoder;
  fresh.text_encoder_tensors = m->bundle.text_encoder_tensors;
  fresh.audio = m->bundle.audio;
  fresh.card = {{"name", "untrained"}, {"description", "evaluation baseline: " + model_path + " with random denoiser weights"}};
  fresh.denoiser->eval();
  m->bundle = std::move(fresh);
  m->temporary = (std::filesystem::temp_directory_path() /
                  ("freetalker-untrained-" + std::to_string(getpid()) + "-" + std::to_string(seed) + ".ftm")).string();
  save_model(m->temporary, m->bundle);
  return subject_for(name, m, config);
}

int model_max_frames(const std::string& model_path) { return load_model(model_path).config.max_frames; }

}  // namespace ft
