// generate(): load → plan → conditions → DoubleTake → decode → the timeline's fps (DESIGN §9).
#include "freetalker/engine/generate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "freetalker/base/constants.h"
#include "freetalker/base/error.h"
#include "freetalker/engine/conditions.h"
#include "freetalker/engine/double_take.h"
#include "freetalker/engine/inference_model.h"
#include "freetalker/engine/model_pool.h"
#include "freetalker/engine/threads.h"
#include "freetalker/motion/motion_stream.h"
#include "freetalker/motion/skeleton.h"
#include "freetalker/timeline/timeline_plan.h"
#include "arrival_steering.h"
#include "generate_stages.h"
#include "planted_rows.h"
#include "pose_keys.h"

namespace ft {

void GenerateConfig::validate() const {
  auto bad = [](const std::string& field, const std::string& why) { throw Error("generate: '" + field + "' " + why); };
  if (steps < 1 || steps > 1000) bad("steps", "must be in [1, 1000], got " + std::to_string(steps));
  if (method != "ddpm" && method != "ddim") bad("method", "must be ddpm or ddim, got '" + method + "'");
  if (!(eta >= 0.0 && eta <= 1.0)) bad("eta", "must lie in [0, 1], got " + std::to_string(eta));
  if (!(smoothing >= 0.0 && smoothing <= kMaxSmoothingFrames))
    bad("smoothing", "must lie in [0, " + std::to_string(kMaxSmoothingFrames) + "] frames, got " + std::to_string(smoothing));
  if (!(speech_smoothing >= 0.0 && speech_smoothing <= kMaxSmoothingFrames))
    bad("speech_smoothing", "must lie in [0, " + std::to_string(kMaxSmoothingFrames) + "] frames, got " + std::to_string(speech_smoothing));
  if (max_batch < 1) bad("max_batch", "must be ≥ 1");
  if (text_guidance_from < 0 || text_guidance_from > 1000)
    bad("text_guidance_from", "must be a network timestep in [0, 1000], got " + std::to_string(text_guidance_from));
  if (!(speech_guidance >= 0 && std::isfinite(speech_guidance))) bad("speech_guidance", "must be a finite number ≥ 0");
  if (threads < 0) bad("threads", "must be 0 (all cores) or positive");
  if (device != "cpu" && device != "cuda" && device != "auto") bad("device", "must be cpu, cuda or auto");
}

namespace generate_stages {

Eigen::RowVectorXd model_mean(const InferenceModel& model) {
  const torch::Tensor mean = model.bundle.mean.to(torch::kDouble).contiguous();
  return Eigen::Map<const Eigen::RowVectorXd>(mean.data_ptr<double>(), mean.numel());
}

Eigen::RowVectorXd model_std(const InferenceModel& model) {
  const torch::Tensor std = model.bundle.std.to(torch::kDouble).contiguous();
  return Eigen::Map<const Eigen::RowVectorXd>(std.data_ptr<double>(), std.numel());
}

namespace {

TimelinePlan plan_for(const Timeline& timeline, const InferenceModel& model) {
  PlanConfig config;
  config.model_fps = kModelFps;
  config.max_frames = model.bundle.config.max_frames;
  return plan_timeline(timeline, config);
}

DoubleTakeConfig take_config(const GenerateConfig& config, const TimelinePlan& plan, const InferenceModel& model) {
  DoubleTakeConfig take;
  take.handshake = plan.config.handshake;
  take.blend = plan.config.blend;
  take.max_batch = config.max_batch;
  take.second_take = config.second_take && config.handshakes;
  take.handshakes = config.handshakes;
  take.sampler = model.sampler(config.steps, config.method, config.eta, config.smoothing);
  take.sampler.weighted_smoothing = config.speech_smoothing;
  take.speech_guidance = config.speech_guidance;
  take.speech_guidance_from = config.speech_guidance_from;
  take.text_guidance_from = config.text_guidance_from;
  return take;
}

// Emitted rows → planted feet → exact arrivals, in that order: what `use(from, rows)` gets is final.
struct FinishingRows {
  PlantedRows& planted;
  ArrivalSteering& steering;

  template <typename Use>
  void push(int from, const torch::Tensor& rows, Use&& use) {
    auto [planted_from, planted_rows] = planted.push(from, rows);
    if (!planted_rows.defined() || planted_rows.size(0) == 0) return;
    auto [ready_from, ready] = steering.finish_rows(planted_from, planted_rows);
    use(ready_from, ready);
  }
  template <typename Use>
  void flush(Use&& use) {
    auto [last_from, last] = planted.flush();
    if (last.defined()) {
      auto [ready_from, ready] = steering.finish_rows(last_from, last);
      use(ready_from, ready);
    }
    auto [rest_from, rest] = steering.flush();
    use(rest_from, rest);
  }
};

// Samples the talk with DoubleTake, decoding each window's finished rows to the timeline's fps as they
// come, and returns the posed motion with its model-rate feature rows (GeneratedMotion::features).
GeneratedMotion sample_and_decode(const SampleInputs& in) {
  const Eigen::RowVectorXd mean = model_mean(in.model), std = model_std(in.model);
  StreamingDecoder decoder(Skeleton::smplx_neutral(), mean, std, kModelFps, in.timeline.fps, in.timeline.output_frames(),
                           in.plan.total_frames);
  GeneratedMotion out;
  if (in.sink) {
    if (in.sink->start) in.sink->start(in.timeline.output_frames(), in.plan.total_frames);
    decoder.set_sink(in.sink->frames);
  } else {
    out.features.resize(in.plan.total_frames, FeatureLayout::kDim);
  }
  DoubleTakeIo io;
  io.total = in.plan.total_frames;
  io.audio = [&](int from, int count) { return in.conditions.speech_rows(from, count); };
  io.keep_target = in.keys->target;
  io.keep_mask = in.keys->mask;
  const auto started = Clock::now();
  ArrivalSteering& steering = *in.steering;
  io.steer = steering.hook();
  FinishingRows finishing{*in.planted, steering};
  const auto discard = [](int, const torch::Tensor&) {};

  DoubleTakeHooks hooks = in.hooks;
  if (steering.needs_first_pass()) {  // targets in the talk's frame: find where their segments start
    const auto half = [&](double offset) {
      return [&in, offset](const DoubleTakeProgress& p) {
        DoubleTakeProgress q = p;
        q.fraction = offset + p.fraction / 2;
        in.hooks.progress(q);
      };
    };
    if (in.hooks.progress) hooks.progress = half(0.0);
    io.emit = [&](int from, const torch::Tensor& rows) { finishing.push(from, rows, discard); };
    double_take(in.model.bundle.denoiser, in.model.bundle.config.noise_schedule(), in.clips, io,
                in.take, hooks);
    finishing.flush(discard);
    steering.learn_start_poses();
    in.planted->restart();
    if (in.hooks.progress) hooks.progress = half(0.5);
  }
  const auto decode = [&](int from, torch::Tensor rows) {
    if (!rows.defined() || rows.size(0) == 0) return;
    const auto started = Clock::now();
    if (!in.keys->eased.empty()) {  // the keys' rotations eased in, on the final rows
      rows = rows.clone();
      ease_key_rotations(*in.keys, from, rows, in.model.bundle.mean, in.model.bundle.std);
    }
    const torch::Tensor cpu = rows.to(torch::kCPU, torch::kFloat).contiguous();
    const Eigen::Map<const MatrixF> normalised(cpu.data_ptr<float>(), cpu.size(0), cpu.size(1));
    decoder.push(normalised);
    const MatrixF features =
        ((normalised.cast<double>().array().rowwise() * std.array()).rowwise() + mean.array()).cast<float>();
    if (!in.sink) out.features.middleRows(from, normalised.rows()) = features;
    else if (in.sink->features) in.sink->features(from, features);
    in.seconds.decoding += seconds_since(started);
  };
  io.emit = [&](int from, const torch::Tensor& rows) { finishing.push(from, rows, decode); };
  double_take(in.model.bundle.denoiser, in.model.bundle.config.noise_schedule(), in.clips, io, in.take,
              hooks);
  finishing.flush(decode);
  in.seconds.sampling = seconds_since(started) - in.seconds.decoding;
  out.fps = in.timeline.fps;
  decoder.finish(out.clip, out.positions);
  return out;
}

// Where the clips hand over (the naive seams), and each output frame's segment.
void label_frames(const Timeline& timeline, const TimelinePlan& plan, GeneratedMotion& out) {
  for (size_t i = 1; i < plan.clips.size(); ++i)
    out.transitions.push_back(double(plan.clips[i].start + plan.config.handshake) / kModelFps);
  const int frames = timeline.output_frames();
  out.frame_segment.assign(size_t(frames), -1);
  for (int f = 0; f < frames; ++f) out.frame_segment[size_t(f)] = timeline.segment_at((f + 0.5) / timeline.fps);
}

// A distilled model (train/distillation.h) is made for one sampling setting; say so when run at another.
void note_distilled_sampling(const nlohmann::json& card, const GenerateConfig& config, std::vector<std::string>& notes) {
  const auto distilled = card.find("distillation");
  if (distilled == card.end() || !distilled->is_object() || !distilled->contains("sampling")) return;
  const nlohmann::json& made_for = (*distilled)["sampling"];
  const int steps = made_for.value("steps", 0);
  const std::string method = made_for.value("method", std::string("ddim"));
  const double smoothing = made_for.value("smoothing", 0.0);
  const auto setting = [](int n, const std::string& m, double sigma) {
    std::ostringstream text;
    text << n << " " << m << " steps";
    if (sigma > 0) text << " with smoothing " << sigma;
    return text.str();
  };
  if (steps == config.steps && method == config.method && smoothing == config.smoothing) return;
  notes.push_back("sampling: this model was distilled for " + setting(steps, method, smoothing) + "; it ran at " +
                  setting(config.steps, config.method, config.smoothing) + ", where its motion is not what it was made for");
}

// The plan's notes, one when more threads were asked for than the machine has, and one when a
// distilled model runs at another setting than its own.
std::vector<std::string> notes_for(const TimelinePlan& plan, const GenerateConfig& config, const nlohmann::json& card) {
  std::vector<std::string> notes = plan.notes;
  if (config.threads > hardware_threads())
    notes.push_back("threads: " + std::to_string(config.threads) + " asked for, capped at this machine's " +
                    std::to_string(hardware_threads()));
  note_distilled_sampling(card, config, notes);
  return notes;
}

// Each clip handover as the span of frames it blends: the h shared rows, and with the second take the b
// rows on each side its inpainting lets move (DESIGN §9); seconds, with the segments on either side.
nlohmann::json transition_report(const TimelinePlan& plan, const DoubleTakeConfig& take) {
  const int h = take.handshakes ? take.handshake : 0, b = take.second_take ? take.blend : 0;
  nlohmann::json out = nlohmann::json::array();
  for (size_t i = 1; i < plan.clips.size(); ++i) {
    const int start = plan.clips[i].start;
    out.push_back({{"seconds", double(start + plan.config.handshake) / kModelFps},
                   {"begin", double(std::max(0, start - b)) / kModelFps},
                   {"end", double(std::min(plan.total_frames, start + h + b)) / kModelFps},
                   {"before", plan.clips[i - 1].segment}, {"after", plan.clips[i].segment}});
  }
  return out;
}

nlohmann::json generation_report(const Timeline& timeline, const GenerateConfig& config, const InferenceModel& model,
                                 const TimelinePlan& plan, const DoubleTakeConfig& take, const TalkConditions& conditions,
                                 std::uint64_t seed, const StageSeconds& seconds, double total_seconds) {
  nlohmann::json clips = nlohmann::json::array();
  for (const PlannedClip& p : plan.clips)
    clips.push_back({{"start_frame", p.start}, {"frames", p.length}, {"segment", p.segment}, {"padded", p.padded}});
  nlohmann::json report = {
          {"model", model.path},
          {"model_card", model.bundle.card},
          {"text_encoder", model.text.type()},
          {"fps", timeline.fps},
          {"frames", timeline.output_frames()},
          {"model_frames", plan.total_frames},
          {"seed", seed},
          {"steps", take.sampler.steps},
          {"method", config.method},
          {"smoothing", config.smoothing},
          {"speech_smoothing", config.speech_smoothing},
          {"speech_guidance", {{"scale", config.speech_guidance}, {"from_timestep", config.speech_guidance_from}}},
          {"text_guidance_from_timestep", config.text_guidance_from},
          {"second_take", config.second_take},
          {"segments", conditions.segment_report},
          {"clips", clips},
          {"transitions", transition_report(plan, take)},
          {"notes", notes_for(plan, config, model.bundle.card)},
          {"seconds", {{"conditions", seconds.conditions}, {"sampling", seconds.sampling},
                       {"decoding", seconds.decoding}, {"total", total_seconds}}}};
  if (config.method == "ddim") report["eta"] = config.eta;   // DDPM has no η
  return report;
}

}  // namespace

GeneratedMotion generate_with(const Timeline& timeline, const GenerateConfig& config, const Stages& stages,
                              const std::function<void(const GenerateProgress&)>& progress,
                              const std::atomic<bool>* cancel, const MotionSink* sink) {
  config.validate();
  const auto started = Clock::now();
  const ThreadCountScope threads(config.threads);
  const auto report = [&](const std::string& stage, double fraction, const DoubleTakeProgress* p = nullptr) {
    if (!progress) return;
    GenerateProgress e;
    e.stage = stage;
    e.fraction = fraction;
    if (p) e.step = p->step, e.steps = p->steps, e.batch = p->batch, e.batches = p->batches;
    progress(e);
  };
  StageSeconds seconds;

  ModelLease lease = lease_model(config.model.empty() ? default_model_path() : config.model, config.device);
  InferenceModel& model = *lease;
  const TimelinePlan plan = plan_for(timeline, model);
  if (stages.planned) stages.planned(plan);

  report("conditions", 0.0);
  const auto conditions_started = Clock::now();
  TalkConditions conditions = TalkConditions::build(timeline, plan, model, cancel);
  const std::uint64_t seed = config.seed ? *config.seed : timeline.seed;
  const std::vector<TakeClip> clips = conditions.take_clips(timeline, plan, seed);
  seconds.conditions = seconds_since(conditions_started);

  const DoubleTakeConfig take = take_config(config, plan, model);
  DoubleTakeHooks hooks;
  hooks.cancel = cancel;
  hooks.progress = [&](const DoubleTakeProgress& p) {
    report(p.take == 1 ? "first take" : "second take", 0.05 + 0.9 * p.fraction, &p);
  };
  const KeyConstraint keys = key_constraint(timeline, plan, clips, model.bundle.mean, model.bundle.std);
  ArrivalSteering steering(timeline, plan, clips, model.bundle.mean, model.bundle.std, keys.waypoints);
  PlantedRows planted(model.bundle.mean, model.bundle.std, config.foot_planting);
  const SampleInputs inputs{timeline, plan, model, conditions, clips, take, hooks, seconds, sink, &steering, &keys, &planted};
  GeneratedMotion out = stages.sample ? stages.sample(inputs) : sample_and_decode(inputs);
  report("decoding", 0.96);
  conditions.release_speech();

  label_frames(timeline, plan, out);
  out.report = generation_report(timeline, config, model, plan, take, conditions, seed, seconds, seconds_since(started));
  if (steering.active() && !stages.sample) out.report["arrivals"] = steering.report();
  if (!timeline.keys.empty() && !stages.sample) out.report["keys"] = keys.report;
  if (!stages.sample) out.report["foot_planting"] = planted.report();
  out.report["model_reused"] = lease.reused();  // the pool's instance: no file read (model_pool.h)
  report("done", 1.0);
  return out;
}

}  // namespace generate_stages

GeneratedMotion generate(const Timeline& timeline, const GenerateConfig& config,
                         const std::function<void(const GenerateProgress&)>& progress, const std::atomic<bool>* cancel,
                         const MotionSink* sink) {
  return generate_stages::generate_with(timeline, config, {}, progress, cancel, sink);
}

}  // namespace ft
