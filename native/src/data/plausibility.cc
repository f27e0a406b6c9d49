// The plausibility gate: standing height, bone lengths, feet on the floor, joint speeds, knee
// direction, finiteness (plausibility.h).
#include "freetalker/data/plausibility.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "freetalker/base/error.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/motion_features.h"

namespace ft {

namespace {

constexpr int kBodyJoints = 22;  // pelvis … wrists: fingers and face ride on the wrists and head
constexpr int kPelvis = 0, kLeftHip = 1, kRightHip = 2, kLeftKnee = 4, kRightKnee = 5, kLeftAnkle = 7, kRightAnkle = 8,
              kLeftFoot = 10, kRightFoot = 11, kHead = 15;
constexpr double kRadToDeg = 180.0 / M_PI;

std::string fixed(double value, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, value);
  return buffer;
}

double height(const Matrix& p, int t, int j) { return p(t, 3 * j + 1); }

// Tallest frame's head height above the lower ankle.
double standing_height(const Matrix& p) {
  double tallest = 0;
  for (int t = 0; t < p.rows(); ++t)
    tallest = std::max(tallest, height(p, t, kHead) - std::min(height(p, t, kLeftAnkle), height(p, t, kRightAnkle)));
  return tallest;
}

double worst_bone_error(const Skeleton& skeleton, const Matrix& p) {
  double worst = 0;
  for (int j = 1; j < skeleton.num_joints(); ++j) {
    const double rest = skeleton.offset(j).norm();
    for (int t = 0; t < p.rows(); ++t)
      worst = std::max(worst, std::abs((joint_at(p, t, j) - joint_at(p, t, skeleton.parents[j])).norm() - rest));
  }
  return worst;
}

// The median frame's lowest foot joint above the clip's lowest joint.
double median_foot_height(const Matrix& p) {
  double floor = p(0, 1);
  for (int t = 0; t < p.rows(); ++t)
    for (int j = 0; j < p.cols() / 3; ++j) floor = std::min(floor, height(p, t, j));
  std::vector<double> lowest(p.rows());
  for (int t = 0; t < p.rows(); ++t)
    lowest[t] = std::min({height(p, t, kLeftAnkle), height(p, t, kRightAnkle), height(p, t, kLeftFoot), height(p, t, kRightFoot)}) - floor;
  std::nth_element(lowest.begin(), lowest.begin() + lowest.size() / 2, lowest.end());
  return lowest[lowest.size() / 2];
}

void fastest_joints(const Skeleton& skeleton, const Matrix& p, double fps, PlausibilityReport& report) {
  for (int t = 0; t + 1 < p.rows(); ++t)
    for (int j = 0; j < kBodyJoints; ++j) {
      const double speed = (joint_at(p, t + 1, j) - joint_at(p, t, j)).norm() * fps;
      if (speed > report.joint_speed_mps) report.joint_speed_mps = speed, report.fastest_joint = skeleton.names[j];
      if (j == kPelvis) report.pelvis_speed_mps = std::max(report.pelvis_speed_mps, speed);
    }
}

// Frames where a knee bends more than `bend_deg` the wrong way. A knee flexes about the body's left
// axis (hip → hip): thigh × shin points left for a shin swung back, right for one swung forward. The
// test is on the bend's wrong-way component about that axis, sin(bend) · cos(axis, −left), against
// sin(bend_deg) · cos 45°: a thigh turned in or out by up to 45° still bends its knee to the same
// side, and a knee folded nearly flat (squat, kneeling: bones almost opposite, their cross product
// small and its direction unsteady) has too small a component to count either way.
double backward_knee_fraction(const Matrix& p, double bend_deg) {
  const double limit = std::sin(bend_deg / kRadToDeg) * std::sqrt(0.5);
  int backward = 0;
  for (int t = 0; t < p.rows(); ++t) {
    const Vec3 left = (joint_at(p, t, kLeftHip) - joint_at(p, t, kRightHip)).normalized();
    bool wrong = false;
    for (const auto& leg : {std::array<int, 3>{kLeftHip, kLeftKnee, kLeftAnkle}, std::array<int, 3>{kRightHip, kRightKnee, kRightAnkle}}) {
      const Vec3 thigh = (joint_at(p, t, leg[1]) - joint_at(p, t, leg[0])).normalized();
      const Vec3 shin = (joint_at(p, t, leg[2]) - joint_at(p, t, leg[1])).normalized();
      if (thigh.cross(shin).dot(left) < -limit) wrong = true;
    }
    backward += wrong;
  }
  return p.rows() > 0 ? static_cast<double>(backward) / static_cast<double>(p.rows()) : 0.0;
}

void judge(const PlausibilityLimits& limits, PlausibilityReport& r) {
  const auto fail = [&](const std::string& text) { r.failures.push_back(text); };
  const double min_standing = limits.min_standing_ratio * r.smplx_standing_m;
  if (r.standing_m < min_standing)
    fail("standing " + fixed(r.standing_m, 2) + " m < " + fixed(min_standing, 2) + " m (" + fixed(limits.min_standing_ratio, 2) +
         " × SMPL-X's " + fixed(r.smplx_standing_m, 2) + " m)");
  if (r.bone_error_m > limits.max_bone_error_m)
    fail("a bone is " + fixed(100 * r.bone_error_m, 1) + " cm off SMPL-X's length (limit " + fixed(100 * limits.max_bone_error_m, 1) + " cm)");
  if (r.foot_height_m > limits.max_foot_height_m)
    fail("feet " + fixed(100 * r.foot_height_m, 1) + " cm above the floor in the median frame (limit " +
         fixed(100 * limits.max_foot_height_m, 0) + " cm)");
  if (r.joint_speed_mps > limits.max_joint_speed_mps)
    fail(r.fastest_joint + " moves at " + fixed(r.joint_speed_mps, 1) + " m/s (limit " + fixed(limits.max_joint_speed_mps, 1) + ")");
  if (r.pelvis_speed_mps > limits.max_pelvis_speed_mps)
    fail("pelvis moves at " + fixed(r.pelvis_speed_mps, 1) + " m/s (limit " + fixed(limits.max_pelvis_speed_mps, 1) + ")");
  if (r.backward_knee_fraction > limits.max_backward_knee_fraction)
    fail("a knee bends > " + fixed(limits.knee_bend_deg, 0) + "° the wrong way in " + fixed(100 * r.backward_knee_fraction, 1) +
         " % of frames (limit " + fixed(100 * limits.max_backward_knee_fraction, 0) + " %)");
}

}  // namespace

void PlausibilityLimits::validate() const {
  const auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) throw Error(std::string("plausibility: '") + name + "' must be a positive number");
  };
  positive(min_standing_ratio, "min_standing_ratio");
  positive(max_bone_error_m, "max_bone_error_m");
  positive(max_foot_height_m, "max_foot_height_m");
  positive(max_joint_speed_mps, "max_joint_speed_mps");
  positive(max_pelvis_speed_mps, "max_pelvis_speed_mps");
  positive(knee_bend_deg, "knee_bend_deg");
  if (!(max_backward_knee_fraction >= 0 && max_backward_knee_fraction <= 1))
    throw Error("plausibility: 'max_backward_knee_fraction' must lie in [0, 1]");
}

std::string PlausibilityReport::numbers() const {
  if (!finite) return std::to_string(frames) + " frames, not finite";
  return std::to_string(frames) + " frames; standing " + fixed(standing_m, 2) + " m (SMPL-X " + fixed(smplx_standing_m, 2) +
         "); bones ±" + fixed(1000 * bone_error_m, 2) + " mm; feet " + fixed(100 * foot_height_m, 1) + " cm up; fastest " +
         fastest_joint + " " + fixed(joint_speed_mps, 1) + " m/s, pelvis " + fixed(pelvis_speed_mps, 1) + " m/s; knees backwards " +
         fixed(100 * backward_knee_fraction, 1) + " %";
}

std::string PlausibilityReport::text() const {
  std::string out;
  for (const auto& failure : failures) out += (out.empty() ? "" : "; ") + failure;
  return (out.empty() ? std::string("plausible") : out) + " — " + numbers();
}

PlausibilityReport check_plausibility(const Skeleton& skeleton, const Matrix& positions, double fps, const PlausibilityLimits& limits) {
  limits.validate();
  if (positions.cols() != 3 * skeleton.num_joints())
    throw Error("plausibility: positions have " + std::to_string(positions.cols()) + " columns, not " +
                std::to_string(3 * skeleton.num_joints()) + " (3 per SMPL-X joint)");
  if (!(fps > 0)) throw Error("plausibility: fps must be positive");
  PlausibilityReport r;
  r.frames = static_cast<int>(positions.rows());
  r.smplx_standing_m = skeleton.rest_position(kHead).y() - skeleton.rest_position(kLeftAnkle).y();
  r.finite = positions.allFinite();
  if (!r.finite || r.frames == 0) {
    r.failures.push_back(r.frames == 0 ? "no frames" : "joint positions are not finite (NaN or infinity)");
    return r;
  }
  r.standing_m = standing_height(positions);
  r.bone_error_m = worst_bone_error(skeleton, positions);
  r.foot_height_m = median_foot_height(positions);
  fastest_joints(skeleton, positions, fps, r);
  r.backward_knee_fraction = backward_knee_fraction(positions, limits.knee_bend_deg);
  judge(limits, r);
  return r;
}

PlausibilityReport check_feature_plausibility(const Skeleton& skeleton, const MatrixF& features, double fps,
                                              const PlausibilityLimits& limits) {
  if (!features.allFinite()) {
    PlausibilityReport r;
    r.frames = static_cast<int>(features.rows());
    r.finite = false;
    r.failures.push_back("features are not finite (NaN or infinity)");
    return r;
  }
  Matrix positions;
  try {
    positions = decode_features(skeleton, features.cast<double>(), fps).positions;
  } catch (const Error& e) {
    PlausibilityReport r;
    r.frames = static_cast<int>(features.rows());
    r.failures.push_back(std::string("features do not decode: ") + e.what());
    return r;
  }
  return check_plausibility(skeleton, positions, fps, limits);
}

}  // namespace ft
