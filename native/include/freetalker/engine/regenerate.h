// Regenerate some segments of an earlier motion and keep the rest (issue 19 §2): the segments are
// sampled again — a new seed, another γ, another prompt — while every frame outside them and their two
// transitions stays bit-identical to the earlier result.
//
//   ft::GeneratedMotion base = ft::generate(timeline, cfg);
//   timeline.segments[1].seed = 99;                                  // or another γ or prompt
//   ft::GeneratedMotion again = ft::regenerate(timeline, cfg, base, {1});
//   again.report["regenerated"]["spans"][0]["frames"];              // [first, end) output frames that changed
//
// How: DoubleTake samples the clips that overlap the regenerated segments (and one clip of context on
// each side) with the base as an inpainting constraint on x̂0 (DoubleTakeIo::keep_target): weight 1
// outside, 0 inside the segment, a linear ramp over the h = 20 model frames (1 s) of transition on each
// side, so the transition frames are sampled under the constraint of both sides and the second take
// re-blends them as it does every hand-over. The span's root yaw and ground velocities are then nudged
// (weighted by 1 − mask, so not at all where the base is kept) so it ends where the base went on: the
// root path is integrated, and without it everything after the span would be turned and shifted. Last,
// the base's frames are copied verbatim outside the span (output frames, and the model-rate feature rows).
//
// Segments are named by their position in the timeline JSON's "segments" list (TimelineSegment::index),
// as every message names them. The base must come from the same timeline layout: fps, duration, segment
// count and which segment each frame belongs to; anything else is an ft::Error naming the mismatch.
#pragma once

#include <atomic>
#include <functional>
#include <vector>

#include "freetalker/engine/generate.h"
#include "freetalker/timeline/generated_motion.h"
#include "freetalker/timeline/timeline.h"
#include "freetalker/timeline/timeline_plan.h"

namespace ft {

// One stretch the regeneration may change; everything outside every span is the base's.
struct RegeneratedSpan {
  int model_begin = 0, model_end = 0;  // model rows [begin, end) at 20 fps: the segments and their transitions
  int frame_begin = 0, frame_end = 0;  // output frames [begin, end) at the timeline's fps they can reach
};

// Per model frame: how much the regenerated motion keeps the base there (1 outside, 0 inside the
// segments, r / (h + 1) for the r-th frame of a transition, counted outwards). `segments` are JSON
// positions; an unknown one is an ft::Error.
std::vector<double> regeneration_mask(const Timeline& timeline, const TimelinePlan& plan, const std::vector<int>& segments);

// The contiguous stretches where the mask is below 1, with the output frames each can affect.
std::vector<RegeneratedSpan> regenerated_spans(const std::vector<double>& mask, const TimelinePlan& plan,
                                               const Timeline& timeline);

// Throws ft::Error naming the mismatch unless `base` is a generation of this timeline's layout.
void check_base(const Timeline& timeline, const TimelinePlan& plan, const GeneratedMotion& base);

// generate() with `segments` sampled again and the rest of `base` kept; the report gains "regenerated":
// {"segments": [...], "spans": [{"frames": [b, e), "seconds": [b, e), "model_frames": [b, e)}], "sampled_clips": [first, last]}.
GeneratedMotion regenerate(const Timeline& timeline, const GenerateConfig& config, const GeneratedMotion& base,
                           const std::vector<int>& segments,
                           const std::function<void(const GenerateProgress&)>& progress = {},
                           const std::atomic<bool>* cancel = nullptr);

}  // namespace ft
