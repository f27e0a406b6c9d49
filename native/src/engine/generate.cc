// generate(): timeline → conditions → plan → DoubleTake → decode → timeline fps (SPEC §9).
#include "freetalker/engine/generate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>

#include "freetalker/engine/double_take.h"
#include "freetalker/base/error.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/engine/model_file.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/motion/motion_stream.h"
#include "freetalker/motion/skeleton.h"
#include "freetalker/engine/text_encoder.h"
#include "freetalker/engine/threads.h"
#include "freetalker/timeline/timeline_plan.h"
#include "freetalker/engine/wavlm.h"

namespace ft {
namespace {

constexpr int kModelFps = 20;

torch::Device device_for(const std::string& name) {
  const bool cuda = torch::cuda::is_available();
  if (name == "cuda" && !cuda) throw Error("generate: device 'cuda' requested but CUDA is not available; use cpu or auto");
  return (name == "cpu" || !cuda) ? torch::Device(torch::kCPU) : torch::Device(torch::kCUDA);
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

void GenerateConfig::validate() const {
  auto bad = [](const std::string& field, const std::string& why) { throw Error("generate: '" + field + "' " + why); };
  if (steps < 1 || steps > 1000) bad("steps", "must be in [1, 1000], got " + std::to_string(steps));
  if (method != "ddpm" && method != "ddim") bad("method", "must be ddpm or ddim, got '" + method + "'");
  if (max_batch < 1) bad("max_batch", "must be ≥ 1");
  if (threads < 0) bad("threads", "must be 0 (all cores) or positive");
  if (device != "cpu" && device != "cuda" && device != "auto") bad("device", "must be cpu, cuda or auto");
}

std::string default_model_path() {
  const std::filesystem::path models = std::filesystem::path(assets_dir()) / "models";
  if (std::filesystem::exists(models / "default.ftm")) return (models / "default.ftm").string();
  return (models / "tiny-random.ftm").string();
}

GeneratedMotion generate(const Timeline& timeline, const GenerateConfig& config,
                         const std::function<void(const GenerateProgress&)>& progress, const std::atomic<bool>* cancel) {
  config.validate();
  const auto started = std::chrono::steady_clock::now();
  const ThreadCountScope threads(config.threads);
  const auto report_progress = [&](const std::string& stage, double fraction, const DoubleTakeProgress* p = nullptr) {
    if (!progress) return;
    GenerateProgress e;
    e.stage = stage;
    e.fraction = fraction;
    if (p) e.step = p->step, e.steps = p->steps, e.batch = p->batch, e.batches = p->batches;
    progress(e);
  };
  const auto check_cancel = [&] {
    if (cancel && cancel->load()) throw Cancelled();
  };

  const std::string model_path = config.model.empty() ? default_model_path() : config.model;
  ModelBundle model = load_model(model_path);
  const std::string model_dir = std::filesystem::path(model_path).parent_path().string();
  TextEncoder text = TextEncoder::from_bundle(model, model_dir);
  const torch::Device device = device_for(config.device);
  model.denoiser->to(device);
  model.denoiser->eval();
  text.to(device);
  text.train(false);

  PlanConfig plan_config;
  plan_config.model_fps = kModelFps;
  plan_config.max_frames = model.config.max_frames;
  const TimelinePlan plan = plan_timeline(timeline, plan_config);
  const int total = plan.total_frames;

  // ---- Conditions: speech features per output frame, one embedding per text segment.
  report_progress("conditions", 0.0);
  const auto conditions_started = std::chrono::steady_clock::now();
  // Speech per output frame, looked up when a window of clips needs it (no whole-talk array).
  struct AudioSpan {
    int first_frame, end_frame, first_row;
    const MatrixF* features;
  };
  std::vector<AudioSpan> spans;
  std::map<std::string, MatrixF> decoded;
  nlohmann::json segments = nlohmann::json::array();
  std::vector<torch::Tensor> embedding(timeline.segments.size());
  for (size_t s = 0; s < timeline.segments.size(); ++s) {
    check_cancel();
    const TimelineSegment& seg = timeline.segments[s];
    const int f0 = int(std::lround(seg.start * kModelFps)), f1 = std::min(total, int(std::lround(seg.end * kModelFps)));
    nlohmann::json info = {{"index", seg.index}, {"start", seg.start}, {"end", seg.end}, {"frames", f1 - f0},
                           {"gamma", seg.gamma}, {"text", seg.text}, {"audio", seg.audio}};
    if (seg.has_audio()) {
      if (model.config.audio_dim != kAudioFeatureDim)
        throw Error(timeline.source + ": segment " + std::to_string(seg.index) + " has audio but the model takes " +
                    std::to_string(model.config.audio_dim) + " audio features, not " + std::to_string(kAudioFeatureDim));
      auto found = decoded.find(seg.audio);
      if (found == decoded.end()) {
        MatrixF feats;
        try {
          feats = speech_features_from_file(seg.audio, model.audio, model_dir, {}, {}, cancel);
        } catch (const Cancelled&) {
          throw;
        } catch (const Error& e) {
          throw Error(timeline.source + ": segment " + std::to_string(seg.index) + ": " + e.what());
        }
        found = decoded.emplace(seg.audio, std::move(feats)).first;
      }
      const MatrixF& feats = found->second;
      const int offset = int(std::lround(seg.audio_offset * kModelFps));
      // Frame f plays feature row offset + (f − f0); only rows inside the file have speech.
      const int first = std::min(f1, std::max(f0, f0 - offset));
      const int last = std::max(first, std::min(f1, f0 + int(feats.rows()) - offset));
      if (last > first) spans.push_back({first, last, offset + (first - f0), &feats});
      const int used = last - first;
      info["audio_frames"] = used;
      if (used < f1 - f0) info["audio_note"] = "the audio ends before the segment: the rest has no speech";
    }
    if (seg.has_text()) {
      const TextPromptInfo prompt = text.inspect(seg.text);
      info["unknown_words"] = prompt.unknown_words;
      info["truncated"] = prompt.truncated;
      torch::NoGradGuard no_grad;
      embedding[s] = text.encode({seg.text}, device)[0].to(torch::kCPU);
    }
    segments.push_back(info);
  }
  const double conditions_seconds = seconds_since(conditions_started);

  // ---- Clips and DoubleTake.
  const std::uint64_t timeline_seed = config.seed ? *config.seed : timeline.seed;
  std::vector<TakeClip> clips;
  nlohmann::json clip_report = nlohmann::json::array();
  for (size_t i = 0; i < plan.clips.size(); ++i) {
    const PlannedClip& p = plan.clips[i];
    TakeClip c;
    c.start = p.start;
    c.length = p.length;
    if (p.segment >= 0) {
      const TimelineSegment& seg = timeline.segments[size_t(p.segment)];
      if (seg.has_text() && embedding[size_t(p.segment)].defined()) {
        c.text = embedding[size_t(p.segment)];
        c.has_text = true;
        c.gamma = seg.gamma;
      }
      c.seed = mix_seed(seg.seed ? *seg.seed : timeline_seed, i);
    } else {
      c.seed = mix_seed(timeline_seed, i);
    }
    clips.push_back(c);
    clip_report.push_back({{"start_frame", p.start}, {"frames", p.length}, {"segment", p.segment}, {"padded", p.padded}});
  }
  DoubleTakeConfig take;
  take.handshake = plan_config.handshake;
  take.blend = plan_config.blend;
  take.max_batch = config.max_batch;
  take.second_take = config.second_take && config.handshakes;
  take.handshakes = config.handshakes;
  take.sampler.steps = std::min(config.steps, model.config.diffusion_steps);
  take.sampler.method = config.method == "ddim" ? SamplerMethod::ddim : SamplerMethod::ddpm;
  take.sampler.device = device;
  DoubleTakeHooks hooks;
  hooks.cancel = cancel;
  hooks.progress = [&](const DoubleTakeProgress& p) {
    report_progress(p.take == 1 ? "first take" : "second take", 0.05 + 0.9 * p.fraction, &p);
  };
  DoubleTakeIo io;
  io.total = total;
  io.audio = [&](int from, int count) {
    torch::Tensor rows = torch::zeros({count, model.config.audio_dim});
    for (const AudioSpan& span : spans) {
      const int a = std::max(from, span.first_frame), z = std::min(from + count, span.end_frame);
      if (z <= a) continue;
      const float* src = span.features->row(span.first_row + (a - span.first_frame)).data();
      std::copy(src, src + std::size_t(z - a) * std::size_t(model.config.audio_dim), rows[a - from].data_ptr<float>());
    }
    return rows;
  };
  // Decoded at 20 fps, resampled to the timeline's fps and posed as each window's clips finish.
  const torch::Tensor mean = model.mean.to(torch::kDouble).contiguous(), std = model.std.to(torch::kDouble).contiguous();
  const int frames = timeline.output_frames();
  const Skeleton skeleton = Skeleton::smplx_neutral();
  StreamingDecoder decoder(skeleton, Eigen::Map<const Eigen::RowVectorXd>(mean.data_ptr<double>(), mean.numel()),
                           Eigen::Map<const Eigen::RowVectorXd>(std.data_ptr<double>(), std.numel()), kModelFps, timeline.fps,
                           frames, total);
  double decoding_seconds = 0;
  io.emit = [&](int, const torch::Tensor& rows) {
    const auto decode_started = std::chrono::steady_clock::now();
    const torch::Tensor cpu = rows.to(torch::kCPU, torch::kFloat).contiguous();
    decoder.push(Eigen::Map<const MatrixF>(cpu.data_ptr<float>(), cpu.size(0), cpu.size(1)));
    decoding_seconds += seconds_since(decode_started);
  };
  const auto sampling_started = std::chrono::steady_clock::now();
  double_take(model.denoiser, NoiseSchedule::cosine(model.config.diffusion_steps), clips, io, take, hooks);
  const double sampling_seconds = seconds_since(sampling_started) - decoding_seconds;
  report_progress("decoding", 0.96);
  spans.clear();
  decoded.clear();
  GeneratedMotion out;
  out.fps = timeline.fps;
  decoder.finish(out.clip, out.positions);
  for (size_t i = 1; i < plan.clips.size(); ++i)
    out.transitions.push_back(double(plan.clips[i].start + plan_config.handshake) / kModelFps);
  out.frame_segment.assign(size_t(frames), -1);
  for (int f = 0; f < frames; ++f) out.frame_segment[size_t(f)] = timeline.segment_at((f + 0.5) / timeline.fps);
  out.report = {{"model", model_path},
                {"model_card", model.card},
                {"text_encoder", text.type()},
                {"fps", timeline.fps},
                {"frames", frames},
                {"model_frames", total},
                {"seed", timeline_seed},
                {"steps", take.sampler.steps},
                {"method", config.method},
                {"second_take", config.second_take},
                {"segments", segments},
                {"clips", clip_report},
                {"notes", plan.notes},
                {"seconds", {{"conditions", conditions_seconds}, {"sampling", sampling_seconds},
                             {"decoding", decoding_seconds},
                             {"total", seconds_since(started)}}}};
  report_progress("done", 1.0);
  return out;
}

}  // namespace ft
