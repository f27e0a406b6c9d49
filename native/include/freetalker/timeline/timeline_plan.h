// Planning (DESIGN §9): a timeline → the chain of model clips that DoubleTake samples.
//
//   ft::TimelinePlan plan = ft::plan_timeline(ft::load_timeline("talk.json"));
//   for (const ft::PlannedClip& c : plan.clips)   // rows [c.start, c.start + c.length) at 20 fps
//     ...;                                          // conditioned by timeline.segments[c.segment] (−1 = gap)
//   for (const auto& note : plan.notes) std::cerr << note << "\n";   // what was merged or padded, and why
//
// The model makes clips of at most max_frames (180) rows at 20 fps. DoubleTake (DESIGN notes §6)
// chains them with handshakes: clip i > 0 shares its first h rows with the last h rows of clip i − 1, so
// the unfolded length is Σ length − (K − 1)·h and equals round(duration · 20). The second take needs
// 2h + 2b + 10 rows (70 = 3.5 s) per clip, so short segments are padded with context and tiny gaps are
// merged; docs/TIMELINE.md walks through the rules. Audio is taken per frame from the timeline
// (frame_segment), so it stays aligned with the motion whatever the clip layout.
#pragma once

#include <string>
#include <vector>

#include "freetalker/base/constants.h"
#include "freetalker/timeline/timeline.h"

namespace ft {

struct PlanConfig {
  int model_fps = kModelFps;
  int max_frames = 180;  // the model's max_frames
  int handshake = 20;    // h
  int blend = 10;        // b
  int min_frames() const { return 2 * handshake + 2 * blend + 10; }
  // "new" frames a clip adds to the unfolded timeline: all its rows for the first clip, length − h after.
  int min_new_frames(bool first) const { return first ? min_frames() : min_frames() - handshake; }
  // Throws ft::Error unless handshake >= 1, blend >= 0, 1 <= model_fps <= 1000 and
  // max_frames >= 2·min_frames() − handshake (so any stretch of at least one minimum clip can be split
  // into clips that all keep the minimum; this implies max_frames >= min_frames() + handshake).
  void validate() const;
};

struct PlannedClip {
  int start = 0;         // output frame (model fps, unfolded timeline) of this clip's row 0
  int length = 0;        // rows: min_frames() <= length <= max_frames, except when the WHOLE timeline is
                         // shorter than min_frames (then one clip of the whole length)
  int segment = -1;      // index into Timeline::segments whose text/gamma/seed condition this clip; −1 = gap
  bool padded = false;   // the clip extends beyond its segment because the segment is shorter than the minimum
  int end() const { return start + length; }
};

struct TimelinePlan {
  PlanConfig config;
  int total_frames = 0;            // round(duration · model_fps): the unfolded length
  std::vector<PlannedClip> clips;  // clips[0].start == 0; clips[i].start == clips[i−1].end() − h;
                                   // clips.back().end() == total_frames; in timeline order
  // Human-readable, naming segments by their JSON position: "segment 2 (1.0 s) is shorter than the 3.5 s
  // minimum clip: generated with 1.25 s of context on each side", "gap 8.0-8.5 s merged into segment 1".
  std::vector<std::string> notes;
  // For each output frame (model fps), the segment (index into Timeline::segments) ACTIVE there by the
  // timeline, −1 in gaps. Region boundaries are round(t · model_fps).
  std::vector<int> frame_segment;
};

// Throws ft::Error (naming timeline.source) for an invalid config, a timeline without segments, unsorted
// or overlapping segments, or one shorter than a single model frame. Otherwise never fails: a layout that
// cannot give every segment its own clip merges neighbours and says so in notes.
TimelinePlan plan_timeline(const Timeline& timeline, const PlanConfig& config = {});

}  // namespace ft
