// The timeline (DESIGN §9): what the speaker does when, as the CLI, Python and the Blender add-on write it.
//
//   talk.json  {"fps": 30, "seed": 7,
//               "segments": [{"start": 0.0, "end": 4.0, "text": "walks to the podium and waves"},
//                            {"start": 4.0, "end": 12.5, "audio": "speech.wav", "audio_offset": 0.0, "gamma": 0.0},
//                            {"start": 12.5, "end": 15.0, "text": "bows", "gamma": 1.0, "seed": 3}]}
//
//   ft::Timeline t = ft::load_timeline("talk.json");   // validates; "speech.wav" resolves next to talk.json
//   t.duration();        // 15.0 s (the timeline starts at 0; a gap before the first segment counts)
//   t.output_frames();   // 450 frames at the scene's 30 fps
//   ft::plan_timeline(t) (timeline_plan.h) turns it into model clips.
//
// Times are half-open [start, end) in seconds, or in scene frames ("start_frame"/"end_frame", divided
// by fps) — one or the other within a segment. Gaps are allowed (generated as unconditioned motion) and
// so are segments with neither text nor audio (explicit idle); overlaps are an error. docs/TIMELINE.md
// lists every key. Unknown keys are an error, so a typo never passes silently.
//
// A segment may name where the root should arrive by its end (issue 19 §4, docs/TIMELINE.md):
//   {"start": 0, "end": 5, "text": "walks forward", "arrive": [0.5, 3.0], "arrive_facing": 90}
// [x, z] in metres, Y up, in the body's frame at the segment's start (it faces +Z, its left is +X, the
// origin is where it stands); "arrive_in": "talk" reads them in the talk's frame instead (where and as
// the talk starts: the origin, facing +Z). "arrive_facing": degrees turned by the end, 90 = to its left
// (counter-clockwise seen from above), measured in the same frame. The engine steers the root there
// (engine/arrival_steering.h).
//
// "keys" (issue 19 §3): poses the motion must hit, e.g. an animator's keyed frames —
//   "keys": [{"time": 2.0, "rotations": {"right_shoulder": [w, x, y, z], ...}, "translation": [x, y, z],
//             "ease": 0.5}]
// "time" in seconds or "frame" in scene frames at fps; "rotations" are SMPL-X local rotations as the
// outputs' `rotations` hold them ("pelvis" = the pelvis's orientation in the talk's frame; it needs the
// translation too); "translation" the outputs' `translation` (pelvis = rest pelvis + translation);
// "ease" the seconds on either side over which the motion is drawn into and out of the pose.
// The engine inpaints the motion around them (engine/pose_keys.h).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "freetalker/base/constants.h"
#include "freetalker/base/types.h"

namespace ft {

// Where a segment's root should be at its end (see the walkthrough above).
struct ArrivalTarget {
  double x = 0, z = 0;                    // metres
  bool in_talk_frame = false;             // false: the body's frame at the segment's start; true: the talk's
  std::optional<double> facing_degrees;   // heading at the end, in the same frame; absent = free
};

struct TimelineSegment {
  int index = 0;              // position in the JSON "segments" array (error messages and notes: "segment 2")
  double start = 0, end = 0;  // seconds, 0 <= start < end
  std::string text;           // "" = no text
  std::string audio;          // "" = no audio; else an absolute path (relative ones resolved against the JSON's folder)
  double audio_offset = 0;    // seconds into the audio file where this segment's speech starts (>= 0)
  double gamma = kDefaultGamma;  // text guidance weight (paper eq. 2): 0 = speech only, 1 = text fully, > 1 extrapolates; in [0, 10]
  std::optional<std::uint64_t> seed;  // per-segment seed (optional)
  std::optional<ArrivalTarget> arrive;  // "arrive", "arrive_in", "arrive_facing" (optional)

  bool has_text() const { return !text.empty(); }
  bool has_audio() const { return !audio.empty(); }
  double duration() const { return end - start; }
};

// A pose the motion must hit at `seconds` (see the walkthrough above).
struct PoseKey {
  int index = 0;                  // position in the JSON "keys" array, for messages ("key 2")
  double seconds = 0;
  std::vector<int> joints;        // SMPL-X joint indices, each once, ascending
  std::vector<Quat> rotations;    // unit quaternions, one per joint
  std::optional<Vec3> translation;
  double ease = 0.5;              // seconds on either side over which the motion eases into and out of the pose
};

struct Timeline {
  double fps = 30;          // output (scene) frame rate, in [1, 1000]
  std::uint64_t seed = 0;   // 0 when absent
  std::vector<TimelineSegment> segments;  // sorted by start; `index` keeps each one's JSON position
  std::vector<PoseKey> keys;              // sorted by time; `index` keeps each one's JSON position
  std::string source;       // the JSON file path (or a name) for messages

  double duration() const;   // end of the last segment (seconds); 0 without segments
  int output_frames() const;  // round(duration * fps)
  // The segment (position in `segments`) active at `seconds`, or -1 in a gap / past the end.
  int segment_at(double seconds) const;
};

// Longest timeline accepted (seconds): far beyond any talk, small enough that per-frame tables stay cheap.
constexpr double kMaxTimelineSeconds = 86400.0;

// Parses and validates. `base_dir` resolves relative audio paths ("" = the working directory); `source`
// names the file in errors: "talk.json: segment 2: 'gamma' must be a number in [0, 10], got 12".
// Segments may come in any order; they are sorted by start and keep their JSON position in `index`.
Timeline parse_timeline(const nlohmann::json& j, const std::string& base_dir, const std::string& source);
// The same from JSON text, the one path from bytes to a Timeline (load_timeline reads its file into this):
// a syntax error or a key given twice in one object is an ft::Error naming `source`.
Timeline parse_timeline_text(const std::string& text, const std::string& base_dir, const std::string& source);
// Reads the file (clear error when missing or not JSON); base_dir = its folder, source = path.
Timeline load_timeline(const std::string& path);
// Seconds only, segments in `index` order, audio as absolute paths: parse_timeline gives it back unchanged.
nlohmann::json timeline_to_json(const Timeline& t);

}  // namespace ft
