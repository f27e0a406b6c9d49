#include "freetalker/motion/world_frame.h"

#include <cmath>
#include <string>

#include "freetalker/base/error.h"
#include "freetalker/motion/kinematics.h"

namespace ft {

MotionClip transform_world(const Skeleton& skeleton, const MotionClip& clip, const Quat& rotation, const Vec3& shift) {
  MotionClip out = clip;
  const Vec3 rest_pelvis = skeleton.rest_position(0);
  for (int t = 0; t < clip.frames(); ++t) {
    const Vec3 pelvis = rest_pelvis + clip.translation.row(t).transpose();
    out.translation.row(t) = (rotation * (pelvis - shift) - rest_pelvis).transpose();
    out.set_rotation(t, 0, (rotation * clip.rotation(t, 0)).normalized());
  }
  return out;
}

UpAxis detect_up_axis(const Skeleton& skeleton, const MotionClip& clip) {
  const int head = skeleton.index_of("head");
  const Matrix p = forward_kinematics(skeleton, clip);
  Vec3 up = Vec3::Zero();
  for (int t = 0; t < clip.frames(); ++t) up += joint_at(p, t, head) - joint_at(p, t, 0);
  if (up.norm() < 1e-9) throw Error("cannot tell the up axis: the clip is empty or the head sits on the pelvis");
  up.normalize();
  if (up.y() > 0.7) return UpAxis::Y;
  if (up.z() > 0.7) return UpAxis::Z;
  throw Error("cannot tell the up axis: on average the head points along (" + std::to_string(up.x()) + ", " +
              std::to_string(up.y()) + ", " + std::to_string(up.z()) + ") from the pelvis, neither +Y nor +Z");
}

MotionClip to_y_up(const Skeleton& skeleton, const MotionClip& clip, UpAxis up) {
  if (up == UpAxis::Y) return clip;
  // −90° about +X takes +Z (up) to +Y and +Y to −Z.
  const Quat z_to_y(Eigen::AngleAxisd(-M_PI / 2, Vec3::UnitX()));
  return transform_world(skeleton, clip, z_to_y, Vec3::Zero());
}

const char* up_axis_name(UpAxis up) { return up == UpAxis::Y ? "Y" : "Z"; }

}  // namespace ft
