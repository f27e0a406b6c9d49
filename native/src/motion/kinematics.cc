#include "freetalker/motion/kinematics.h"

#include <string>

#include "freetalker/base/error.h"

namespace ft {

Matrix forward_kinematics(const Skeleton& skeleton, const MotionClip& clip, Matrix* global_rotations) {
  const int joints = skeleton.num_joints();
  if (clip.joints() != joints)
    throw Error("forward kinematics: clip has " + std::to_string(clip.joints()) + " joints, skeleton has " +
                std::to_string(joints));
  const int frames = clip.frames();
  std::vector<Vec3> offsets(joints);
  for (int j = 0; j < joints; ++j) offsets[j] = skeleton.offset(j);

  Matrix positions(frames, 3 * joints);
  if (global_rotations) global_rotations->resize(frames, 4 * joints);
  std::vector<Mat3> world(joints);
  for (int t = 0; t < frames; ++t) {
    for (int j = 0; j < joints; ++j) {
      const Mat3 local = clip.rotation(t, j).normalized().toRotationMatrix();
      const int p = skeleton.parents[j];
      Vec3 pos;
      if (p < 0) {
        world[j] = local;
        pos = offsets[j] + clip.translation.row(t).transpose();
      } else {
        world[j] = world[p] * local;
        pos = positions.block<1, 3>(t, 3 * p).transpose() + world[p] * offsets[j];
      }
      positions.block<1, 3>(t, 3 * j) = pos.transpose();
      if (global_rotations) {
        const Quat g(world[j]);
        (*global_rotations)(t, 4 * j) = g.w();
        (*global_rotations)(t, 4 * j + 1) = g.x();
        (*global_rotations)(t, 4 * j + 2) = g.y();
        (*global_rotations)(t, 4 * j + 3) = g.z();
      }
    }
  }
  return positions;
}

}  // namespace ft
