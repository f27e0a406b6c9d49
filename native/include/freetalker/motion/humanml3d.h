// HumanML3D-263 compatibility (DESIGN §5): the dataset's own feature algorithm on its 22 joints,
// quirks included, for validating against real HumanML3D files and reading that data.
//
//   ft::NpyArray joints = ft::read_npy("new_joints/012314.npy");          // T × 22 × 3, Y up
//   ft::Matrix vecs = ft::encode_humanml3d(ft::Matrix::Map(...T, 66));    // (T−1) × 263
//   ft::Matrix again = ft::recover_from_ric(vecs, 22);                     // (T−1) × 66 positions
//
// Quirks kept on purpose (DESIGN notes §1.4): the IK's swapped hip labels, root rotation of
// frame 0 forced to identity, swing-only rotations from raw unit offsets, the root yaw velocity as a
// HALF angle of the inverse heading, velocities rotated by frame t+1 (root) and frame t (joints).
#pragma once

#include "freetalker/base/types.h"

namespace ft {

constexpr int kHumanML3DJoints = 22;
constexpr int kHumanML3DDim = 263;

// positions: T × 66 (22 joints × xyz, Y up, metres). No uniform-skeleton step: HumanML3D's stored
// joints are already on its uniform skeleton.
Matrix encode_humanml3d(const Matrix& positions, double feet_threshold = 0.002);

// HumanML3D's recover_from_ric for `joints` joints: rows × (4 + (J−1)·3 + ...) → rows × 3J.
Matrix recover_from_ric(const Matrix& features, int joints = kHumanML3DJoints);

// HumanML3D's new_joints files hold recover_from_ric of their vectors, one frame per row, so the clip's
// final frame is missing — and the heading smoothing (σ = 20, radius 80) of the last rows depends on
// it. The last row's joint velocities restore it: returns (T+1) × 66 from T × 66 joints + T × 263.
Matrix restore_final_frame(const Matrix& joints, const Matrix& features);

}  // namespace ft
