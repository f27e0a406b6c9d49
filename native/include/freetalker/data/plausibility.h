// The plausibility gate (DESIGN §10): what must hold of any clip a converter writes for it to be a
// human on SMPL-X's body, measured on the joints decoded from its 659-d features, with the numbers.
// DatasetWriter::add runs it on every clip of every converter (dataset_writer.h): a failing clip is
// kept and listed with its numbers in the summary, or refused (skipped with the reason) under
// ConvertOptions::strict (CLI --strict).
//
//   ft::PlausibilityReport r = ft::check_feature_plausibility(skeleton, clip.motion);   // (T−1)×659 rows
//   if (!r.passed()) std::puts(r.text().c_str());
//   // "standing 0.84 m < 1.20 m (0.80 × SMPL-X's 1.49 m) — 1647 frames; standing 0.84 m (SMPL-X 1.49); ..."
//
// The checks and why (PlausibilityLimits holds the numbers):
//   standing   the tallest frame's head-above-lowest-ankle height ≥ 0.8 × SMPL-X's rest 1.49 m. Anyone
//              who stands at all in a clip reaches nearly full height (a walk's head bobs 5 cm, a stoop
//              or bent knees cost ~10 %); a folded retarget (100STYLE through a pelvis flipped about
//              the hip axis: 0.84 m), a body lying on its back (a wrong up axis) or a squashed trunk do
//              not. A clip that never stands (seated, crawling) is reported too: check it by eye.
//   bones      every decoded bone within 2 cm of SMPL-X's length: the features are joint positions
//              of SMPL-X's own skeleton, so anything else means rows written for another skeleton
//              or corrupted (float32 rounding is ~1e-6 m).
//   feet       the median frame's lowest foot joint (ankles, balls) ≤ 15 cm above the clip's floor
//              (its lowest joint): standing, SMPL-X's lowest foot joint is the ball of the foot, a few
//              cm up (0.5–4 cm on every real clip here; the ankle is 6 cm above the ball); the median
//              lets jumps and kicks lift the feet for less than half the clip. Fails when a hand or
//              the head is what reaches the floor (limbs mapped to each other, a body upside down).
//   speed      no body joint faster than 25 m/s and the pelvis no faster than 12.5 m/s between two
//              20 fps frames. Punches and kicks reach roughly 10–15 m/s at the fist or foot, and a
//              20 fps difference averages a throw's brief peak down; walking and gesturing stay under
//              ~10 m/s (9.2 m/s is the fastest here, a kick in CMU 131_01). The pelvis carries the
//              body, and the fastest sprinters reach 12.4 m/s. A pelvis or heading flip between
//              frames, a joint snapping to the origin or a unit mix-up goes far past both.
//   knees      at most 2 % of frames with a knee bent more than 30° the wrong way (the shin swung
//              forward of the thigh's line, about the body's left axis, with 45° of slack for a thigh
//              turned in or out): a knee flexes only backwards, and hyperextension stops at ~10°. A
//              leg driven by an arm's elbow (a wrong bone map) bends forward whenever the elbow does.
//              Knees folded nearly flat (squats, kneeling) do not count either way: their bones are
//              almost opposite, so which side the bend is on is not measurable.
//   finite     every feature and decoded position finite (no NaN or infinity).
#pragma once

#include <string>
#include <vector>

#include "freetalker/base/constants.h"
#include "freetalker/base/types.h"
#include "freetalker/motion/skeleton.h"

namespace ft {

struct PlausibilityLimits {
  double min_standing_ratio = 0.8;         // tallest head-above-ankles / SMPL-X's rest value
  double max_bone_error_m = 0.02;
  double max_foot_height_m = 0.15;         // median frame's lowest foot joint above the floor
  double max_joint_speed_mps = 25.0;       // body joints (the first 22)
  double max_pelvis_speed_mps = 12.5;
  double knee_bend_deg = 30.0;             // a knee bent further than this the wrong way counts...
  double max_backward_knee_fraction = 0.02;  // ...and more such frames than this fail
  void validate() const;                   // throws ft::Error naming the bad field
};

struct PlausibilityReport {
  std::string clip;                        // set by the caller (DatasetWriter: the clip id)
  int frames = 0;
  bool finite = true;
  double standing_m = 0;                   // tallest head-above-lowest-ankle height
  double smplx_standing_m = 0;             // SMPL-X's rest value, the reference
  double bone_error_m = 0;                 // worst bone length difference from SMPL-X's
  double foot_height_m = 0;                // median frame's lowest foot joint above the floor
  double joint_speed_mps = 0;              // fastest body joint...
  std::string fastest_joint;               // ...which one
  double pelvis_speed_mps = 0;
  double backward_knee_fraction = 0;       // frames with a knee bent the wrong way
  std::vector<std::string> failures;       // each check that failed, with its number and limit
  bool passed() const { return failures.empty(); }
  std::string numbers() const;             // every measured number on one line
  std::string text() const;                // failures (or "plausible") and then numbers()
};

// positions: frames × 165 world joint positions (SMPL-X's 55 joints, metres, Y up), at `fps`.
PlausibilityReport check_plausibility(const Skeleton& skeleton, const Matrix& positions, double fps = kModelFps,
                                      const PlausibilityLimits& limits = {});
// features: rows of the 659-d representation (motion_features.h), decoded to joints first; rows that
// do not decode (degenerate rotations) fail with the decoder's message.
PlausibilityReport check_feature_plausibility(const Skeleton& skeleton, const MatrixF& features, double fps = kModelFps,
                                              const PlausibilityLimits& limits = {});

}  // namespace ft
