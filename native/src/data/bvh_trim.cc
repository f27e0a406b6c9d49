// Held T-pose / rest-pose frames at a take's ends, found on the source skeleton (bvh_trim.h).
#include "freetalker/data/bvh_trim.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "freetalker/base/error.h"
#include "freetalker/motion/kinematics.h"

namespace ft {

namespace {

constexpr double kRestMeanDegrees = 3.0;
constexpr double kTPoseArmDegrees = 30.0;
constexpr double kTPoseElbowDegrees = 45.0;
constexpr double kHeldLegsPerSecond = 0.5;
constexpr double kRadToDeg = 180.0 / M_PI;

double angle_deg(const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)) * kRadToDeg; }

// What the frame tests need of the source: world positions, the mapped joints and the body's scale.
struct Source {
  const BvhFile& bvh;
  std::vector<int> src;  // SMPL-X joint → BVH joint
  Matrix world;          // frames × 3S, file units
  Vec3 up;               // rest pelvis → highest mapped spine joint: calibration poses are upright
  double leg = 1;        // rest hip → knee → ankle, file units
  double fps = 1;

  Vec3 at(int t, int smplx) const { return joint_at(world, t, src[smplx]); }
};

Source describe(const BvhFile& bvh, const Skeleton& skeleton, const BoneMap& map) {
  Source s{bvh, map.resolve(bvh, skeleton), bvh_world_positions(bvh), Vec3::UnitY(), 1, 1.0 / bvh.frame_time};
  if (s.src[0] < 0 || s.src[1] < 0 || s.src[2] < 0)
    throw Error("trim: bone map '" + map.name + "' finds no pelvis and hips in this BVH");
  const std::vector<Vec3> r = bvh_rest_pose(bvh);
  for (const char* name : {"spine1", "spine2", "spine3", "neck", "head"}) {
    const int j = skeleton.index_of(name);
    if (s.src[j] >= 0) s.up = (r[s.src[j]] - r[s.src[0]]).normalized();
  }
  const int knee = skeleton.index_of("left_knee"), ankle = skeleton.index_of("left_ankle");
  if (s.src[knee] >= 0 && s.src[ankle] >= 0) s.leg = (r[s.src[knee]] - r[s.src[1]]).norm() + (r[s.src[ankle]] - r[s.src[knee]]).norm();
  return s;
}

// The mean local rotation angle of the joints below the pelvis (the pelvis's own is the body's heading).
bool is_rest_pose(const Source& s, int t) {
  double sum = 0;
  int count = 0;
  for (int j = 0; j < static_cast<int>(s.bvh.joints.size()); ++j) {
    if (j == 0 || j == s.src[0] || !is_bvh_ancestor(s.bvh, s.src[0], j)) continue;
    sum += Eigen::AngleAxisd(s.bvh.local_rotation(t, j)).angle() * kRadToDeg;
    ++count;
  }
  return count > 0 && sum / count < kRestMeanDegrees;
}

bool is_t_pose(const Source& s, const Skeleton& skeleton, int t) {
  Vec3 left = s.at(t, 1) - s.at(t, 2);
  left = (left - left.dot(s.up) * s.up).normalized();
  for (const char* side : {"left", "right"}) {
    const std::string p(side);
    const int shoulder = skeleton.index_of(p + "_shoulder"), elbow = skeleton.index_of(p + "_elbow"), wrist = skeleton.index_of(p + "_wrist");
    if (s.src[shoulder] < 0 || s.src[elbow] < 0 || s.src[wrist] < 0) return false;
    const Vec3 upper = s.at(t, elbow) - s.at(t, shoulder), fore = s.at(t, wrist) - s.at(t, elbow);
    if (angle_deg(upper, p == "left" ? left : Vec3(-left)) > kTPoseArmDegrees || angle_deg(upper, fore) > kTPoseElbowDegrees) return false;
  }
  return true;
}

// Whether every mapped joint moves slowly, relative to the pelvis, between frames a and b.
bool held(const Source& s, int a, int b) {
  const double limit = kHeldLegsPerSecond * s.leg / s.fps;
  for (int j = 1; j < static_cast<int>(s.src.size()); ++j) {
    if (s.src[j] < 0) continue;
    if (((s.at(b, j) - s.at(b, 0)) - (s.at(a, j) - s.at(a, 0))).norm() > limit) return false;
  }
  return true;
}

}  // namespace

CalibrationTrim find_calibration_frames(const BvhFile& bvh, const Skeleton& skeleton, const BoneMap& map) {
  const int T = bvh.num_frames();
  CalibrationTrim trim;
  if (T == 0) return trim;
  const Source s = describe(bvh, skeleton, map);
  const auto calibration = [&](int t) { return is_rest_pose(s, t) || is_t_pose(s, skeleton, t); };
  // The held run, then the frames still in the pose while the body starts to leave it.
  while (trim.start < T && calibration(trim.start) && (trim.start == 0 || held(s, trim.start - 1, trim.start))) ++trim.start;
  while (trim.start > 0 && trim.start < T && calibration(trim.start)) ++trim.start;
  if (trim.start == T)
    throw Error("trim: all " + std::to_string(T) + " frames are a held T-pose or rest pose; nothing is left (--trim none keeps them)");
  const int last = T - trim.start - 1;  // frame `start` is not a calibration pose: it stays
  while (trim.end < last && calibration(T - 1 - trim.end) && (trim.end == 0 || held(s, T - 1 - trim.end, T - trim.end))) ++trim.end;
  while (trim.end > 0 && trim.end < last && calibration(T - 1 - trim.end)) ++trim.end;
  trim.start_s = trim.start * bvh.frame_time;
  trim.end_s = trim.end * bvh.frame_time;
  return trim;
}

BvhFile trim_bvh(const BvhFile& bvh, const CalibrationTrim& trim) {
  const int T = bvh.num_frames();
  if (trim.start < 0 || trim.end < 0 || trim.start + trim.end >= T)
    throw Error("trim: cannot drop " + std::to_string(trim.start) + " + " + std::to_string(trim.end) + " of " + std::to_string(T) + " frames");
  BvhFile out = bvh;
  out.motion = bvh.motion.middleRows(trim.start, T - trim.start - trim.end);
  return out;
}

}  // namespace ft
