// Forward kinematics over many frames (DESIGN §4).
//
//   ft::Skeleton skel = ft::Skeleton::smplx_neutral();
//   ft::Matrix positions = ft::forward_kinematics(skel, clip);   // T × 3J world positions (m)
//   ft::Matrix globals;                                          // optional T × 4J world rotations
//   ft::forward_kinematics(skel, clip, &globals);
#pragma once

#include "freetalker/motion/motion_clip.h"
#include "freetalker/motion/skeleton.h"

namespace ft {

// World joint positions: p_j = p_parent + R_parent · offset_j, p_0 = rest_0 + translation.
Matrix forward_kinematics(const Skeleton& skeleton, const MotionClip& clip, Matrix* global_rotations = nullptr);

inline Vec3 joint_at(const Matrix& positions, int t, int j) {
  return positions.block<1, 3>(t, 3 * j).transpose();
}

}  // namespace ft
