// What generating a timeline yields (engine/generate.h makes it; evaluation and the bindings read it):
// one motion at the timeline's fps with the segment of each frame and the report.
//
//   ft::GeneratedMotion m = ft::generate(timeline, config);
//   m.clip;              // MotionClip at timeline.fps, exactly timeline.output_frames() frames, Y up, +Z forward
//   m.positions;         // frames × 165 joint positions (metres)
//   m.frame_segment;     // per output frame: the timeline segment index there, −1 in gaps
//   m.features;          // the model's frames (20 fps) × 659, de-normalised: what regenerate.h inpaints from
//   m.report;            // JSON: per segment frames, γ, unknown words, truncation; clips; timings; model
#pragma once

#include <vector>

#include <nlohmann/json.hpp>

#include "freetalker/base/types.h"
#include "freetalker/motion/motion_clip.h"

namespace ft {

struct GeneratedMotion {
  MotionClip clip;                 // timeline fps
  Matrix positions;                // frames × 165
  std::vector<int> frame_segment;  // per output frame
  std::vector<double> transitions; // seconds where consecutive clips hand over (the naive seams)
  MatrixF features;                // model frames (20 fps) × 659, de-normalised (motion_features.h's layout)
  double fps = 30;
  nlohmann::json report;
};

}  // namespace ft
