// Fitting SMPL-X rotations + root translation to 3D joint positions (DESIGN §10), for datasets that have
// only positions (HumanML3D new_joints: 22 joints in SMPL body order, Y up, 20 fps).
//
//   ft::NpyArray a = ft::read_npy("new_joints/012314.npy");                 // T × 22 × 3
//   ft::Matrix positions = ...;                                              // T × 66
//   ft::JointsFit fit = ft::fit_smplx_to_joints(ft::Skeleton::smplx_neutral(), positions, 20.0);
//   // fit.clip: 55-joint SMPL-X clip; fit.mean_error_m: mean joint distance after the fit
//
// Method (torch-free): per frame, Levenberg–Marquardt on the 17 rotations that move the 22 body joints
// (pelvis, hips, knees, ankles, spine, neck, collars, shoulders, elbows) and the root translation,
// with finite-difference Jacobians of the forward kinematics, warm-started from the previous frame
// (frame 0 from an analytic per-bone direction alignment). The pose prior: a temporal term pulling
// each rotation towards the previous frame's, a weak pull towards rest (it fixes rotations the
// positions cannot see, e.g. a bone's twist when nothing below it branches), and soft joint limits (a
// quadratic penalty once a joint turns further than its limit from rest). Leaf joints (head, wrists,
// feet, fingers, jaw, eyes) stay at rest — positions say nothing about their rotation.
//
// Bone lengths: the target positions may come from a different skeleton (HumanML3D's differs from the
// SMPL-X neutral by a few cm); the fit then matches bone directions as well as the lengths allow and
// the residual says by how much.
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "freetalker/motion/motion_clip.h"
#include "freetalker/motion/skeleton.h"

namespace ft {

constexpr int kBodyJointCount = 22;  // SMPL / HumanML3D body joints = SMPL-X joints 0..21

struct JointsFitConfig {
  int iterations = 8;                // LM iterations per frame (frame 0 gets 4× as many)
  double temporal_weight = 0.02;     // metres-equivalent per radian of change from the previous frame
  double rest_weight = 0.002;        // metres-equivalent per radian away from rest
  double limit_weight = 1.0;         // per radian beyond a joint's limit
  double tolerance = 1e-7;           // stop a frame when the step changes the cost by less (m²)
  void validate() const;             // throws ft::Error naming the bad field
};

struct JointsFit {
  MotionClip clip;                   // 55 joints at the input fps; joints 22..54 at rest
  std::vector<double> frame_error_m; // mean joint distance per frame
  double mean_error_m = 0;           // over all frames and joints
  double max_error_m = 0;            // the worst frame's mean joint distance
  double bone_length_mismatch_m = 0; // mean |target bone length − SMPL-X bone length| over the 21 bones
};

using JointsFitProgress = std::function<void(int frames_done, int frames)>;

// positions: T × 66 (22 joints × xyz, metres, Y up). Throws ft::Error for a wrong shape or NaN.
JointsFit fit_smplx_to_joints(const Skeleton& skeleton, const Matrix& positions, double fps, const JointsFitConfig& config = {},
                              const JointsFitProgress& progress = {}, const std::atomic<bool>* cancel = nullptr);

}  // namespace ft
