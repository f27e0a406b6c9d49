#include "freetalker/motion/motion_features.h"

#include <Eigen/SVD>
#include <cmath>
#include <string>

#include "base/gaussian_filter.h"
#include "freetalker/base/error.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/rotations.h"
#include "freetalker/motion/world_frame.h"

namespace ft {
namespace {

using L = FeatureLayout;

constexpr int kLeftHip = 1, kRightHip = 2, kSpine1 = 3, kLeftShoulder = 16, kRightShoulder = 17;
constexpr int kFootJoints[4] = {7, 10, 8, 11};  // left ankle, left foot, right ankle, right foot

double wrap_angle(double a) { return std::remainder(a, 2.0 * M_PI); }

// Forward = up × across, where across points from the subject's left to right (the CORRECT hip order;
// HumanML3D's IK swaps the hips — DESIGN §13).
Vec3 raw_forward(const Matrix& P, int t) {
  const Vec3 across = (joint_at(P, t, kRightHip) - joint_at(P, t, kLeftHip)) +
                      (joint_at(P, t, kRightShoulder) - joint_at(P, t, kLeftShoulder));
  return Vec3(across.z(), 0.0, -across.x());  // (0, 1, 0) × across
}

// Heading angle per frame: the forward vector smoothed over time, as atan2(x, z) (0 = facing +Z).
std::vector<double> smoothed_headings(const Matrix& P, double sigma) {
  const int frames = static_cast<int>(P.rows());
  std::vector<Vec3> forward(frames);
  for (int t = 0; t < frames; ++t) {
    const Vec3 f = raw_forward(P, t);
    // A body lying flat has no horizontal forward; keep the last usable one rather than a NaN.
    forward[t] = f.norm() > 1e-8 ? Vec3(f.normalized()) : (t > 0 ? forward[t - 1] : Vec3(0, 0, 1));
  }
  forward = detail::gaussian_smooth(forward, sigma);
  std::vector<double> heading(frames);
  for (int t = 0; t < frames; ++t) {
    const Vec3 f = forward[t];
    heading[t] = (std::hypot(f.x(), f.z()) > 1e-12) ? std::atan2(f.x(), f.z()) : (t > 0 ? heading[t - 1] : 0.0);
  }
  return heading;
}

void put(Matrix& m, int row, int col, const Vec3& v) { m.block<1, 3>(row, col) = v.transpose(); }
Vec3 get(const Matrix& m, int row, int col) { return m.block<1, 3>(row, col).transpose(); }

void check_skeleton(const Skeleton& skeleton, const char* what) {
  if (skeleton.num_joints() != L::kJoints)
    throw Error(std::string(what) + ": the 659-d representation needs the 55-joint SMPL-X skeleton, got " +
                std::to_string(skeleton.num_joints()) + " joints");
}

}  // namespace

void FeatureConfig::validate() const {
  if (!(heading_smoothing_sigma >= 0.0)) throw Error("feature config: heading_smoothing_sigma must be ≥ 0");
  if (!(contact_threshold > 0.0)) throw Error("feature config: contact_threshold must be > 0");
}

Matrix encode_features(const Skeleton& skeleton, const MotionClip& clip, Canonicalization* canonicalization,
                       const FeatureConfig& config) {
  check_skeleton(skeleton, "encode_features");
  config.validate();
  clip.validate();
  if (clip.joints() != L::kJoints)
    throw Error("encode_features: clip has " + std::to_string(clip.joints()) + " joints, need 55");
  const int frames = clip.frames();
  if (frames < 2) throw Error("encode_features: need at least 2 frames, got " + std::to_string(frames));

  Matrix P = forward_kinematics(skeleton, clip);
  double floor = P(0, 1);
  for (int t = 0; t < frames; ++t)
    for (int j = 0; j < L::kJoints; ++j) floor = std::min(floor, P(t, 3 * j + 1));

  Canonicalization canon;
  canon.shift = Vec3(P(0, 0), floor, P(0, 2));
  // Turning the SMOOTHED frame-0 heading (not the raw one) to +Z makes the canonical heading start at
  // exactly 0, which the decoder assumes; the raw facing differs from it by the smoothing only.
  std::vector<double> heading = smoothed_headings(P, config.heading_smoothing_sigma);
  const double heading0 = heading[0];
  canon.facing = quat_about_y(-heading0);
  for (double& h : heading) h = wrap_angle(h - heading0);
  if (canonicalization) *canonicalization = canon;

  // In place: first-touching fresh pages costs more than the arithmetic for long clips.
  const Mat3 facing = canon.facing.toRotationMatrix();
  Matrix& G = P;
  for (int t = 0; t < frames; ++t)
    for (int j = 0; j < L::kJoints; ++j) put(G, t, 3 * j, facing * (get(P, t, 3 * j) - canon.shift));

  std::vector<Mat3> to_heading(frames);  // world → heading frame, i.e. rotation by −heading
  for (int t = 0; t < frames; ++t) to_heading[t] = quat_about_y(-heading[t]).toRotationMatrix();

  Matrix F(frames - 1, L::kDim);
  for (int t = 0; t + 1 < frames; ++t) {
    const Vec3 root = get(G, t, 0), root_next = get(G, t + 1, 0);
    F(t, L::kRootYawVelocity) = wrap_angle(heading[t + 1] - heading[t]);
    const Vec3 v = to_heading[t + 1] * (root_next - root);
    F(t, L::kRootVelocity) = v.x();
    F(t, L::kRootVelocity + 1) = v.z();
    F(t, L::kRootHeight) = root.y();
    const Vec3 ground_root(root.x(), 0.0, root.z());
    for (int j = 1; j < L::kJoints; ++j) put(F, t, L::kRic + 3 * (j - 1), to_heading[t] * (get(G, t, 3 * j) - ground_root));
    for (int j = 1; j < L::kJoints; ++j)
      F.block<1, 6>(t, L::kRotations + 6 * (j - 1)) =
          rot6d_from_matrix(clip.rotation(t, j).normalized().toRotationMatrix()).transpose();
    for (int j = 0; j < L::kJoints; ++j)
      put(F, t, L::kVelocities + 3 * j, to_heading[t] * (get(G, t + 1, 3 * j) - get(G, t, 3 * j)));
    for (int k = 0; k < 4; ++k) {
      const int j = kFootJoints[k];
      F(t, L::kContacts + k) = (get(G, t + 1, 3 * j) - get(G, t, 3 * j)).squaredNorm() < config.contact_threshold;
    }
  }
  return F;
}

DecodedMotion decode_features(const Skeleton& skeleton, const Matrix& features, double fps) {
  DecodeState state;
  return decode_features(skeleton, features, fps, state);
}

DecodedMotion decode_features(const Skeleton& skeleton, const Matrix& features, double fps, DecodeState& state) {
  check_skeleton(skeleton, "decode_features");
  if (!(fps > 0) || !std::isfinite(fps))  // a MotionClip at 0 or NaN fps fails far later, in resampling or export
    throw Error("decode_features: 'fps' must be a positive finite number, got " + std::to_string(fps));
  if (features.cols() != L::kDim)
    throw Error("decode_features: expected 659 columns, got " + std::to_string(features.cols()));
  if (!features.allFinite()) throw Error("decode_features: features contain NaN or Inf");
  const int rows = static_cast<int>(features.rows());

  DecodedMotion out{MotionClip(rows, L::kJoints, fps), Matrix(rows, 3 * L::kJoints)};
  const std::vector<Vec3> pelvis_children_rest = {skeleton.offset(kLeftHip), skeleton.offset(kRightHip),
                                                  skeleton.offset(kSpine1)};
  const Vec3 rest_pelvis = skeleton.rest_position(0);
  double& heading = state.heading;
  Vec3& root_ground = state.root_ground;
  for (int t = 0; t < rows; ++t) {
    // Row t − 1's velocities carry the root from frame t − 1 to frame t.
    if (t > 0 || state.has_previous) {
      const bool carried = t == 0;
      heading += carried ? state.previous_yaw_velocity : features(t - 1, L::kRootYawVelocity);
      const Vec3 local_velocity(carried ? state.previous_velocity_x : features(t - 1, L::kRootVelocity), 0.0,
                                carried ? state.previous_velocity_z : features(t - 1, L::kRootVelocity + 1));
      root_ground += quat_about_y(heading) * local_velocity;
    }
    const Mat3 from_heading = quat_about_y(heading).toRotationMatrix();
    const Vec3 root(root_ground.x(), features(t, L::kRootHeight), root_ground.z());
    put(out.positions, t, 0, root);
    for (int j = 1; j < L::kJoints; ++j)
      put(out.positions, t, 3 * j, from_heading * get(features, t, L::kRic + 3 * (j - 1)) + root_ground);

    for (int j = 1; j < L::kJoints; ++j) {
      const Vec6 six = features.block<1, 6>(t, L::kRotations + 6 * (j - 1)).transpose();
      out.clip.set_rotation(t, j, quat_from_matrix(matrix_from_rot6d(six)));
    }
    std::vector<Vec3> observed;
    for (int j : {kLeftHip, kRightHip, kSpine1}) observed.push_back(get(out.positions, t, 3 * j) - root);
    out.clip.set_rotation(t, 0, quat_from_matrix(kabsch_rotation(pelvis_children_rest, observed)));
    out.clip.translation.row(t) = (root - rest_pelvis).transpose();
  }
  if (rows > 0) {
    state.has_previous = true;
    state.previous_yaw_velocity = features(rows - 1, L::kRootYawVelocity);
    state.previous_velocity_x = features(rows - 1, L::kRootVelocity);
    state.previous_velocity_z = features(rows - 1, L::kRootVelocity + 1);
  }
  return out;
}

MotionClip canonicalize(const Skeleton& skeleton, const MotionClip& clip, const Canonicalization& c) {
  return transform_world(skeleton, clip, c.facing, c.shift);
}

std::vector<int> joint_feature_columns(int joint) {
  using L = FeatureLayout;
  if (joint < 0 || joint >= L::kJoints)
    throw Error("joint_feature_columns: joint " + std::to_string(joint) + " is not in [0, " + std::to_string(L::kJoints) + ")");
  std::vector<int> columns;
  const auto span = [&columns](int first, int count) {
    for (int c = first; c < first + count; ++c) columns.push_back(c);
  };
  if (joint == 0) span(0, L::kRic);
  else span(L::kRic + 3 * (joint - 1), 3), span(L::kRotations + 6 * (joint - 1), 6);
  span(L::kVelocities + 3 * joint, 3);
  return columns;
}

}  // namespace ft
