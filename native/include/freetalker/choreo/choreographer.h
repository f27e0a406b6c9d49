// The procedural choreographer (DESIGN §12): natural-looking, text-labelled SMPL-X motions of a speaker on
// stage, generated without any data, for training the default model.
//
//   ft::Skeleton skel = ft::Skeleton::smplx_neutral();
//   ft::ChoreoClip c = ft::choreograph(ft::stage_action_from_name("wave_right"), /*seed=*/7, skel);
//   c.clip;       // 20 fps MotionClip: local rotations + SMPL-X translation, Y up, floor at y = 0,
//                 // frame 0 faces +Z near x = z = 0
//   c.action;     // "wave_right" (the label; the subject's right hand, i.e. the −X side)
//   c.captions;   // {"a person waves with the right hand", "the speaker greets the audience ..."}
//   c.params;     // the variation drawn for this clip: speed, amplitude, hand, mirrored, ...
//
//   // Speech-driven: beat gestures whose strokes fall on the onsets, amplitude following the energy.
//   ft::SpeechCue cue{seconds, onset_times, energy_per_frame};
//   ft::ChoreoClip g = ft::choreograph_speech(cue, /*seed=*/7, skel);
//
// How a clip is made: an action draws its variation from the seed and writes a Performance (feet
// placements over time, pelvis path, spine/head key poses, arm reach targets, finger curls); random
// mirroring reflects that plan (left ↔ right, labels swapped); the plan is then realised on the skeleton
// with two-bone IK for legs and arms, so planted feet stay exactly where they were put (no sliding) and
// never go below the floor. Key poses are eased (smootherstep), the spine and head follow through with a
// lag, breathing and finger-curl noise keep the body alive. The same seed always gives the same clip.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "freetalker/motion/motion_clip.h"
#include "freetalker/motion/skeleton.h"

namespace ft {

// The vocabulary. Left/right always mean the SUBJECT's left (+X) / right (−X).
enum class StageAction {
  walk_forward, walk_backward, walk_left, walk_right, walk_circle,
  turn_left, turn_right, turn_around, step_aside_left, step_aside_right,
  idle, wave_left, wave_right, wave_both, bow,
  point_left, point_right, point_forward, point_audience, clap,
  nod, shake_head, shrug, raise_left_hand, raise_right_hand,
  raise_both_hands, hands_on_hips, cross_arms, look_around,
};
constexpr int kStageActionCount = 29;

const std::vector<std::string>& stage_action_names();          // in enum order
std::string stage_action_name(StageAction action);
StageAction stage_action_from_name(const std::string& name);  // throws ft::Error listing the valid names
// The label of the same action seen in a mirror (wave_left ↔ wave_right; bow stays bow).
StageAction mirrored_action(StageAction action);

struct ChoreoOptions {
  double fps = 20.0;          // the model rate
  double min_seconds = 2.0;   // clip duration range; actions pick a duration inside it
  double max_seconds = 9.0;
  double mirror_probability = 0.5;
  int captions_per_clip = 3;  // distinct phrasings per clip
  void validate() const;      // throws ft::Error naming the field
};

struct ChoreoClip {
  std::string action;                 // label: a stage action name, or "speech"
  std::vector<std::string> actions;   // every label that applies (speech + walk_left, ...)
  std::vector<std::string> captions;  // empty for plain speech clips (trained with the null text)
  nlohmann::json params;              // the variation drawn (for the labels sidecar and debugging)
  MotionClip clip;
};

ChoreoClip choreograph(StageAction action, std::uint64_t seed, const Skeleton& skeleton, const ChoreoOptions& options = {});

// What the gestures are timed on: onset times (seconds) and a per-frame (options.fps) loudness in [0, 1].
struct SpeechCue {
  double seconds = 0.0;
  std::vector<double> onsets;
  std::vector<double> energy;
  int frames = 0;  // motion frames wanted; 0 = round(seconds · fps) + 1
};

struct SpeechGestureOptions {
  double locomotion_probability = 0.3;  // talk while walking / turning (then the clip gets captions)
  double stroke_spacing = 0.3;          // seconds; at most one stroke per this interval (the loudest onset)
  double phrase_pause = 0.25;           // seconds of low energy that end a phrase (hands rest after long ones)
  void validate() const;
};

// Motion for a speech of cue.seconds (cue.frames frames when set: the dataset writer asks for one more
// than the audio feature rows, so the (T−1)-row motion features line up with the audio rows).
ChoreoClip choreograph_speech(const SpeechCue& cue, std::uint64_t seed, const Skeleton& skeleton,
                              const ChoreoOptions& options = {}, const SpeechGestureOptions& speech = {});

// Per-clip seed: clip i of a run with master seed s is the same whatever the thread count or N.
std::uint64_t choreo_clip_seed(std::uint64_t master_seed, std::uint64_t clip_index);

}  // namespace ft
