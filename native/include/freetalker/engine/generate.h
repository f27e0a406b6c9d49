// A timeline → one seamless SMPL-X motion (DESIGN §9), in the pipeline's order: load the model →
// plan the clips → conditions (conditions.h) → DoubleTake → decode → the timeline's fps. What
// `freetalker generate`, Python and the add-on call.
//
//   ft::Timeline timeline = ft::load_timeline("talk.json");
//   ft::GenerateConfig cfg;  cfg.model = "assets/models/tiny-random.ftm";  cfg.steps = 50;
//   ft::GeneratedMotion m = ft::generate(timeline, cfg, [](const ft::GenerateProgress& p) {...}, &cancel);
//   m.clip, m.positions, m.frame_segment, m.report   // timeline/generated_motion.h
//
// Speech and text conditions are built once by the conditions stage (conditions.h): audio aligned with
// the frames it conditions however the planner lays out the clips, and each clip's seed the segment's
// (else the timeline's) mixed with the clip's index in the plan: the same timeline, model, steps and seed
// give the same motion.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "freetalker/base/assets.h"
#include "freetalker/base/constants.h"
#include "freetalker/timeline/generated_motion.h"
#include "freetalker/timeline/timeline.h"

namespace ft {

struct GenerateConfig {
  std::string model;                 // .ftm path; empty = default_model_path() (base/assets.h)
  int steps = 50;                    // respaced steps (1000 = the full chain)
  std::string method = "ddpm";       // ddpm | ddim
  double eta = 0.0;                  // DDIM's stochasticity in [0, 1] (sampler.h); ignored by DDPM
  double smoothing = 0.0;            // σ (model frames) of the Gaussian over the finished motion (sampler.h)
  double speech_smoothing = kDefaultSpeechSmoothing;  // σ (model frames) of a Gaussian over the frames with speech only
                                                      // (guidance.h, speech_smoothing_weight); 0 = off
  double speech_guidance = kDefaultSpeechGuidance;    // > 1 strengthens what speech adds to the upper body (guidance.h); 1 = off
  int speech_guidance_from = 0;      // ... only at network timesteps ≥ this (0 = all steps)
  int text_guidance_from = 500;      // a segment's γ > 1 only at network timesteps ≥ this, 1 below (guidance.h; 0 = all)
  std::optional<std::uint64_t> seed; // overrides the timeline's seed
  int max_batch = 8;                 // clips per batched forward
  int threads = 0;                   // 0 = all cores
  std::string device = "cpu";        // cpu | cuda | auto
  bool second_take = true;
  bool handshakes = true;            // false = independently sampled clips joined as they are (naive baseline)
  bool foot_planting = true;         // a foot on the floor does not slide: the body moves over it (motion/foot_planting.h)
  void validate() const;             // throws ft::Error naming the bad field
};

struct GenerateProgress {
  std::string stage;        // "conditions", "first take", "second take", "decoding"
  double fraction = 0;      // of the whole job
  int step = 0, steps = 0;  // within the current batch of a take
  int batch = 0, batches = 0;
};

// Streaming, for outputs of talks too long to hold (the CLI's): the motion goes to the sink as it is
// decoded, and the GeneratedMotion returned carries no clip, positions or features (its report,
// frame_segment and transitions as always), so memory stays flat however long the talk is.
struct MotionSink {
  std::function<void(int frames, int model_rows)> start;  // the sizes, before the first chunk
  std::function<void(int first_frame, const MotionClip& frames, const Matrix& positions)> frames;  // in order
  std::function<void(int first_row, const MatrixF& features)> features;  // de-normalised model rows, in order
};

GeneratedMotion generate(const Timeline& timeline, const GenerateConfig& config,
                         const std::function<void(const GenerateProgress&)>& progress = {},
                         const std::atomic<bool>* cancel = nullptr, const MotionSink* sink = nullptr);

}  // namespace ft
