// Building an ft::BvhFile from per-frame local rotations and translations (not part of the public API).
// The SmartBody (smartbody.cc) and ASF/AMC (asf_amc.cc) readers compute every joint's local rotation
// as a quaternion; BVH stores rotations as Euler channels, so each one is written as ZXY degrees that
// BvhFile::local_rotation composes back to the same rotation (to rounding), gimbal lock included.
//
//   ft::BakedBvh out;
//   const int root = out.add_joint("root", -1, Vec3::Zero(), /*position=*/true, /*rotation=*/true);
//   out.allocate(frames, 1.0 / 120);
//   out.set_rotation(t, root, q);  out.set_position(t, root, p);
//   ft::BvhFile bvh = out.finish();            // validated
#pragma once

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "freetalker/base/error.h"
#include "freetalker/base/file_checks.h"
#include "freetalker/io/bvh.h"

namespace ft {

// The whole text of a motion or skeleton file; `what` names it in the error ("ASF skeleton", ...).
inline std::string read_motion_text(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open " + what + " (" + os_error_text(errno) + ")");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// R = Rz(a) · Rx(b) · Ry(c) (BvhFile's intrinsic channel order Z, X, Y); returns (a, b, c) in degrees
// with b in [−90°, 90°]. Near gimbal lock (|b| → 90°) a is ill-conditioned, so c is solved from what
// remains of R after a and b: the product stays exact where a and c trade off.
inline Vec3 zxy_degrees(const Quat& q) {
  const Mat3 r = q.normalized().toRotationMatrix();
  const double b = std::atan2(r(2, 1), std::hypot(r(2, 0), r(2, 2)));
  const double a = std::atan2(-r(0, 1), r(1, 1));
  const Mat3 rest =
      (Eigen::AngleAxisd(a, Vec3::UnitZ()) * Eigen::AngleAxisd(b, Vec3::UnitX())).toRotationMatrix().transpose() * r;
  const double c = std::atan2(rest(0, 2), rest(0, 0));
  return Vec3(a, b, c) * (180.0 / 3.14159265358979323846);
}

class BakedBvh {
 public:
  // Joints in order, parents first. `position` gives the joint X/Y/Zposition channels (its local
  // translation replaces the offset, as BvhFile reads it); `rotation` gives Z/X/Yrotation channels.
  int add_joint(const std::string& name, int parent, const Vec3& offset, bool position, bool rotation) {
    BvhJoint joint;
    joint.name = name;
    joint.parent = parent;
    joint.offset = offset;
    joint.channel_offset = columns_;
    position_column_.push_back(position ? columns_ : -1);
    if (position) joint.channels = {BvhChannel::Xposition, BvhChannel::Yposition, BvhChannel::Zposition};
    rotation_column_.push_back(rotation ? columns_ + static_cast<int>(joint.channels.size()) : -1);
    if (rotation)
      for (BvhChannel c : {BvhChannel::Zrotation, BvhChannel::Xrotation, BvhChannel::Yrotation}) joint.channels.push_back(c);
    columns_ += static_cast<int>(joint.channels.size());
    bvh_.joints.push_back(std::move(joint));
    return static_cast<int>(bvh_.joints.size()) - 1;
  }
  void set_end_site(int joint, const Vec3& offset) {
    bvh_.joints[joint].has_end_site = true;
    bvh_.joints[joint].end_site = offset;
  }
  bool has_position(int joint) const { return position_column_[joint] >= 0; }
  bool has_rotation(int joint) const { return rotation_column_[joint] >= 0; }
  // Every channel starts at zero (identity rotations, translations at the origin).
  void allocate(int frames, double frame_time) {
    bvh_.frame_time = frame_time;
    bvh_.motion = Matrix::Zero(frames, columns_);
  }
  void set_position(int frame, int joint, const Vec3& p) {
    for (int axis = 0; axis < 3; ++axis) bvh_.motion(frame, position_column_[joint] + axis) = p[axis];
  }
  void set_rotation(int frame, int joint, const Quat& q) {
    const Vec3 zxy = zxy_degrees(q);
    for (int k = 0; k < 3; ++k) bvh_.motion(frame, rotation_column_[joint] + k) = zxy[k];
  }
  BvhFile finish() {
    bvh_.validate();
    return std::move(bvh_);
  }

 private:
  BvhFile bvh_;
  std::vector<int> position_column_, rotation_column_;
  int columns_ = 0;
};

}  // namespace ft
