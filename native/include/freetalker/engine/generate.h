// A timeline → one seamless SMPL-X motion (SPEC §9): conditions, planning, DoubleTake, decoding,
// resampling to the timeline's fps. What `freetalker generate`, Python and the add-on call.
//
//   ft::Timeline timeline = ft::load_timeline("talk.json");
//   ft::GenerateConfig cfg;  cfg.model = "assets/models/tiny-random.ftm";  cfg.steps = 50;
//   ft::GeneratedMotion m = ft::generate(timeline, cfg, [](const ft::GenerateProgress& p) {...}, &cancel);
//   m.clip;              // MotionClip at timeline.fps, exactly timeline.output_frames() frames, Y up, +Z forward
//   m.positions;         // frames × 165 joint positions (metres)
//   m.frame_segment;     // per output frame: the timeline segment index there, −1 in gaps
//   m.report;            // JSON: per segment frames, γ, unknown words, truncation; clips; timings; model
//
// Audio of every segment is decoded once per file and its features cut at the segment's audio_offset, so
// speech stays aligned with the frames it conditions however the planner lays out the clips. The seed
// of a clip is the segment's seed when it has one (else the timeline's), mixed with the clip's position
// in its segment: the same timeline, model, steps and seed give the same motion.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "freetalker/motion/motion_clip.h"
#include "freetalker/timeline/timeline.h"
#include "freetalker/base/types.h"

namespace ft {

struct GenerateConfig {
  std::string model;                 // .ftm path; empty = the bundled default (assets/models/default.ftm, else tiny-random)
  int steps = 50;                    // respaced steps (1000 = the full chain)
  std::string method = "ddpm";       // ddpm | ddim
  std::optional<std::uint64_t> seed; // overrides the timeline's seed
  int max_batch = 8;                 // clips per batched forward
  int threads = 0;                   // 0 = all cores
  std::string device = "cpu";        // cpu | cuda | auto
  bool second_take = true;
  bool handshakes = true;            // false = independently sampled clips joined as they are (naive baseline)
  void validate() const;             // throws ft::Error naming the bad field
};

struct GenerateProgress {
  std::string stage;        // "conditions", "first take", "second take", "decoding"
  double fraction = 0;      // of the whole job
  int step = 0, steps = 0;  // within the current batch of a take
  int batch = 0, batches = 0;
};

struct GeneratedMotion {
  MotionClip clip;                 // timeline fps
  Matrix positions;                // frames × 165
  std::vector<int> frame_segment;  // per output frame
  std::vector<double> transitions; // seconds where consecutive clips hand over (the naive seams)
  double fps = 30;
  nlohmann::json report;
};

GeneratedMotion generate(const Timeline& timeline, const GenerateConfig& config,
                         const std::function<void(const GenerateProgress&)>& progress = {},
                         const std::atomic<bool>* cancel = nullptr);

// The model generate() uses when GenerateConfig::model is empty.
std::string default_model_path();

}  // namespace ft
