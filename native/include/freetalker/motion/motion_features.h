// The 659-d motion representation (DESIGN §5): HumanML3D's algorithm on all 55 SMPL-X joints, Y up,
// facing +Z, with TRUE parent-relative rotations in the rotation channels.
//
//   ft::Skeleton skel = ft::Skeleton::smplx_neutral();
//   ft::MotionClip clip = ft::resample(ft::read_smplx_npz("talk.npz").clip, 20.0);   // Y-up input
//   ft::Canonicalization canon;
//   ft::Matrix feats = ft::encode_features(skel, clip, &canon);   // (T−1) × 659
//   ft::DecodedMotion back = ft::decode_features(skel, feats, 20.0);
//   // back.clip == ft::canonicalize(skel, clip, canon) on frames 0..T−2 (≤ 1 mm, ≤ 0.5°)
//
// Layout, 0-based half-open (see FeatureLayout):
//   [0] root yaw velocity: the body's heading change about +Y, rad per frame (full angle)
//   [1:3] root velocity (x, z) in the next frame's heading frame   [3] pelvis height above the floor
//   [4:166] ric: joints 1..54 in the heading frame, x/z relative to the pelvis
//   [166:490] 6D local rotations of joints 1..54   [490:655] joint velocities 0..54, heading frame
//   [655:659] foot contacts: left ankle, left foot, right ankle, right foot
#pragma once

#include <vector>

#include "freetalker/motion/motion_clip.h"
#include "freetalker/motion/skeleton.h"

namespace ft {

struct FeatureLayout {
  static constexpr int kDim = 659;
  static constexpr int kRootYawVelocity = 0;
  static constexpr int kRootVelocity = 1;      // 2 values: x, z
  static constexpr int kRootHeight = 3;
  static constexpr int kRic = 4;               // 54 × 3
  static constexpr int kRotations = 166;       // 54 × 6
  static constexpr int kVelocities = 490;      // 55 × 3
  static constexpr int kContacts = 655;        // 4
  static constexpr int kJoints = 55;
};

// The columns that describe joint j (0 … kJoints − 1): its ric position and 6D rotation (j ≥ 1) and its
// velocity; the pelvis (0) also owns the root channels [0, kRic). The foot contacts belong to no joint.
std::vector<int> joint_feature_columns(int joint);

struct FeatureConfig {
  double heading_smoothing_sigma = 20.0;   // frames; HumanML3D's Gaussian on the forward vector
  double contact_threshold = 0.002;        // m² per frame; HumanML3D's threshold
  void validate() const;
};

// World → canonical: p_canonical = facing · (p_world − shift). shift = (pelvis₀.x, floor, pelvis₀.z).
struct Canonicalization {
  Vec3 shift = Vec3::Zero();
  Quat facing = Quat::Identity();   // a pure rotation about +Y
  Vec3 apply(const Vec3& p) const { return facing * (p - shift); }
};

// Clip (55 joints, Y up, any fps; the model uses 20) → (T−1) × 659. Throws ft::Error for clips of
// fewer than 2 frames or the wrong joint count.
Matrix encode_features(const Skeleton& skeleton, const MotionClip& clip, Canonicalization* canonicalization = nullptr,
                       const FeatureConfig& config = {});

struct DecodedMotion {
  MotionClip clip;    // local rotations + SMPL-X translation, canonical frame; one frame per row
  Matrix positions;   // rows × 165 joint positions recovered from the ric channels
};

// 659-d rows → motion. The pelvis orientation is a Kabsch fit of its children's ric positions to
// their rest offsets, so it is exact for encoded motion and the best rigid fit for generated rows.
DecodedMotion decode_features(const Skeleton& skeleton, const Matrix& features, double fps = 20.0);

// Where the root trajectory stands between two chunks of rows, so a long motion can be decoded in
// pieces: decoding rows [0, n) and then [n, m) with the same state equals decoding [0, m) at once.
struct DecodeState {
  double heading = 0.0;            // integrated yaw, radians
  Vec3 root_ground = Vec3::Zero(); // integrated ground position (y unused)
  bool has_previous = false;       // whether a previous chunk ended before these rows
  double previous_yaw_velocity = 0.0, previous_velocity_x = 0.0, previous_velocity_z = 0.0;  // its last row's
};
DecodedMotion decode_features(const Skeleton& skeleton, const Matrix& features, double fps, DecodeState& state);

// The input clip moved into the canonical frame that encode_features reported.
MotionClip canonicalize(const Skeleton& skeleton, const MotionClip& clip, const Canonicalization& canonicalization);

}  // namespace ft
