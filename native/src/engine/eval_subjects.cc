// Model subjects for evaluation (eval_subjects.h): batched guided sampling of clip requests.
#include "freetalker/engine/eval_subjects.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <memory>

#include "freetalker/base/constants.h"
#include "freetalker/base/error.h"
#include "freetalker/engine/conditions.h"
#include "freetalker/engine/generate.h"
#include "freetalker/engine/guidance.h"
#include "freetalker/engine/inference_model.h"
#include "freetalker/engine/model_file.h"
#include "freetalker/engine/sampler.h"
#include "freetalker/engine/threads.h"
#include "freetalker/motion/foot_planting.h"
#include "freetalker/motion/skeleton.h"

namespace ft {
namespace {

struct LoadedModel {
  InferenceModel model;
  std::string temporary;   // a file to remove with the subject (the untrained model)

  ~LoadedModel() {
    std::error_code ignored;
    if (!temporary.empty()) std::filesystem::remove(temporary, ignored);
  }
};

void check_requests(const InferenceModel& m, const std::vector<ClipRequest>& requests) {
  const DenoiserConfig& net = m.bundle.config;
  for (size_t i = 0; i < requests.size(); ++i) {
    const ClipRequest& r = requests[i];
    if (r.frames < 2 || r.frames > net.max_frames)
      throw Error("eval: request " + std::to_string(i) + " has " + std::to_string(r.frames) + " frames; the model " + m.path +
                  " takes 2.." + std::to_string(net.max_frames));
    if (r.audio.size() > 0 && (r.audio.rows() != r.frames || r.audio.cols() != net.audio_dim))
      throw Error("eval: request " + std::to_string(i) + " has audio of the wrong shape for " + m.path);
  }
}

std::vector<Matrix> sample_requests(InferenceModel& m, const EvalSamplingConfig& config, const std::vector<ClipRequest>& requests) {
  const ThreadCountScope threads(config.threads);
  torch::NoGradGuard no_grad;
  check_requests(m, requests);
  const DenoiserConfig& net = m.bundle.config;
  const NoiseSchedule schedule = net.noise_schedule();
  // Every clip is sampled in the model's full window and cropped, as DoubleTake does: the network was
  // trained on full windows (short clips zero-padded), so shorter sequences are out of its distribution.
  const int frames = net.max_frames;
  std::vector<Matrix> out(requests.size());
  const Skeleton skeleton = Skeleton::smplx_neutral();
  const torch::Tensor mean = m.bundle.mean.to(torch::kFloat), std = m.bundle.std.to(torch::kFloat);
  for (size_t first = 0; first < requests.size(); first += size_t(config.max_batch)) {
    const size_t count = std::min(requests.size() - first, size_t(config.max_batch));
    std::vector<ClipCondition> batch;
    std::vector<std::uint64_t> seeds;
    for (size_t k = 0; k < count; ++k) {
      const ClipRequest& r = requests[first + k];
      batch.push_back({r.text, r.gamma, r.audio.size() > 0 ? &r.audio : nullptr});
      seeds.push_back(r.seed);
    }
    SampleHooks hooks;
    hooks.noise = per_item_noise(seeds);   // a request's motion does not depend on its batch
    GuidedConditions conditions = batch_conditions(m, batch, frames);
    conditions.speech_scale = config.speech_guidance;
    conditions.speech_from = config.speech_guidance_from;
    conditions.text_from = config.text_guidance_from;
    SamplerConfig sampler = m.sampler(config.steps, config.method, config.eta, config.smoothing);
    sampler.weighted_smoothing = config.speech_smoothing;
    if (config.speech_smoothing > 0.0) hooks.smoothing_weight = speech_smoothing_weight(conditions.audio);
    const torch::Tensor x0 = sample(guided_predictor(m.bundle.denoiser, conditions),
                                    {int64_t(count), frames, net.motion_dim}, schedule, sampler, hooks);
    const torch::Tensor rows = (x0 * std + mean).to(torch::kDouble).contiguous();
    for (size_t k = 0; k < count; ++k) {
      const torch::Tensor one = rows[int64_t(k)].narrow(0, 0, requests[first + k].frames).contiguous();
      out[first + k] = Eigen::Map<const Matrix>(one.data_ptr<double>(), requests[first + k].frames, net.motion_dim);
      if (config.foot_planting) {
        FootPlanting planting(skeleton, kModelFps);
        plant_feet(planting, out[first + k]);
      }
    }
  }
  return out;
}

EvalSubject subject_for(const std::string& name, std::shared_ptr<LoadedModel> m, const EvalSamplingConfig& config) {
  EvalSubject s;
  s.name = name;
  s.sample = [m, config](const std::vector<ClipRequest>& requests) { return sample_requests(m->model, config, requests); };
  s.generate_timeline = [m, config](const Timeline& timeline, bool handshakes) {
    GenerateConfig g;
    g.model = m->temporary.empty() ? m->model.path : m->temporary;
    g.steps = config.steps;
    g.method = config.method;
    g.eta = config.eta;
    g.smoothing = config.smoothing;
    g.speech_smoothing = config.speech_smoothing;
    g.speech_guidance = config.speech_guidance;
    g.speech_guidance_from = config.speech_guidance_from;
    g.text_guidance_from = config.text_guidance_from;
    g.max_batch = config.max_batch;
    g.threads = config.threads;
    g.handshakes = handshakes;
    g.foot_planting = config.foot_planting;
    return generate(timeline, g);
  };
  return s;
}

std::shared_ptr<LoadedModel> load(const std::string& path) {
  auto m = std::make_shared<LoadedModel>();
  m->model = InferenceModel::load(path);
  return m;
}

}  // namespace

void EvalSamplingConfig::validate() const {
  if (steps < 1 || steps > 1000) throw Error("eval: 'steps' must be in [1, 1000]");
  if (method != "ddpm" && method != "ddim") throw Error("eval: 'method' must be ddpm or ddim, got '" + method + "'");
  if (!(eta >= 0.0 && eta <= 1.0)) throw Error("eval: 'eta' must lie in [0, 1], got " + std::to_string(eta));
  if (!(smoothing >= 0.0 && smoothing <= kMaxSmoothingFrames))
    throw Error("eval: 'smoothing' must lie in [0, " + std::to_string(kMaxSmoothingFrames) + "] frames");
  if (!(speech_smoothing >= 0.0 && speech_smoothing <= kMaxSmoothingFrames))
    throw Error("eval: 'speech_smoothing' must lie in [0, " + std::to_string(kMaxSmoothingFrames) + "] frames");
  if (!(speech_guidance >= 0 && std::isfinite(speech_guidance))) throw Error("eval: 'speech_guidance' must be a finite number ≥ 0");
  if (max_batch < 1) throw Error("eval: 'max_batch' must be ≥ 1");
  if (text_guidance_from < 0 || text_guidance_from > 1000) throw Error("eval: 'text_guidance_from' must be a network timestep in [0, 1000]");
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
  ModelBundle fresh = ModelBundle::create(m->model.bundle.config, seed);
  fresh.mean = m->model.bundle.mean;
  fresh.std = m->model.bundle.std;
  fresh.text_encoder = m->model.bundle.text_encoder;
  fresh.text_encoder_tensors = m->model.bundle.text_encoder_tensors;
  fresh.audio = m->model.bundle.audio;
  fresh.card = {{"name", "untrained"}, {"description", "evaluation baseline: " + model_path + " with random denoiser weights"}};
  fresh.denoiser->eval();
  m->model.bundle = std::move(fresh);
  m->temporary = (std::filesystem::temp_directory_path() /
                  ("freetalker-untrained-" + std::to_string(getpid()) + "-" + std::to_string(seed) + ".ftm")).string();
  save_model(m->temporary, m->model.bundle);
  return subject_for(name, m, config);
}

int model_max_frames(const std::string& model_path) { return load_model(model_path).config.max_frames; }

}  // namespace ft
