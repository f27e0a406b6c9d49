#include "freetalker/motion/humanml3d.h"

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "base/gaussian_filter.h"
#include "freetalker/base/error.h"

namespace ft {
namespace {

// HumanML3D's t2m skeleton: kinematic chains and raw unit offsets (DESIGN notes §1.4).
const std::vector<std::vector<int>> kChains = {
    {0, 2, 5, 8, 11}, {0, 1, 4, 7, 10}, {0, 3, 6, 9, 12, 15}, {9, 14, 17, 19, 21}, {9, 13, 16, 18, 20}};
const std::array<Vec3, kHumanML3DJoints> kRawOffsets = {
    Vec3(0, 0, 0),  Vec3(1, 0, 0),  Vec3(-1, 0, 0), Vec3(0, 1, 0),  Vec3(0, -1, 0), Vec3(0, -1, 0),
    Vec3(0, 1, 0),  Vec3(0, -1, 0), Vec3(0, -1, 0), Vec3(0, 1, 0),  Vec3(0, 0, 1),  Vec3(0, 0, 1),
    Vec3(0, 1, 0),  Vec3(1, 0, 0),  Vec3(-1, 0, 0), Vec3(0, 0, 1),  Vec3(0, -1, 0), Vec3(0, -1, 0),
    Vec3(0, -1, 0), Vec3(0, -1, 0), Vec3(0, -1, 0), Vec3(0, -1, 0)};
constexpr int kRightHip = 2, kLeftHip = 1, kRightShoulder = 17, kLeftShoulder = 16;
constexpr int kFeetLeft[2] = {7, 10}, kFeetRight[2] = {8, 11};

// qbetween(a, b) = normalize(|a||b| + a·b, a × b), as HumanML3D computes it.
Quat qbetween(const Vec3& a, const Vec3& b) {
  const Vec3 v = a.cross(b);
  const double w = std::sqrt(a.squaredNorm() * b.squaredNorm()) + a.dot(b);
  Quat q(w, v.x(), v.y(), v.z());
  const double n = q.norm();
  if (!(n > 1e-12)) return Quat(0, 0, 1, 0);  // exactly opposite vectors: half turn about +Y
  q.coeffs() /= n;
  return q;
}

Vec3 joint(const Matrix& P, int t, int j) { return P.block<1, 3>(t, 3 * j).transpose(); }
void set_joint(Matrix& P, int t, int j, const Vec3& v) { P.block<1, 3>(t, 3 * j) = v.transpose(); }

Vec3 forward_from_across(const Vec3& across_unnormalised) {
  const Vec3 across = across_unnormalised.normalized();
  return Vec3(0, 1, 0).cross(across);
}

}  // namespace

Matrix encode_humanml3d(const Matrix& positions, double feet_threshold) {
  if (positions.cols() != 3 * kHumanML3DJoints)
    throw Error("encode_humanml3d: expected T × 66 positions (22 joints), got " + std::to_string(positions.cols()) +
                " columns");
  const int frames = static_cast<int>(positions.rows());
  if (frames < 2) throw Error("encode_humanml3d: need at least 2 frames");
  if (!positions.allFinite()) throw Error("encode_humanml3d: positions contain NaN or Inf");
  const int J = kHumanML3DJoints;

  // 1–3: floor, XZ origin, frame-0 facing (correct hip order here; the swap comes in the IK).
  Matrix P = positions;
  double floor = P(0, 1);
  for (int t = 0; t < frames; ++t)
    for (int j = 0; j < J; ++j) floor = std::min(floor, P(t, 3 * j + 1));
  const Vec3 origin(P(0, 0), floor, P(0, 2));
  for (int t = 0; t < frames; ++t)
    for (int j = 0; j < J; ++j) set_joint(P, t, j, joint(P, t, j) - origin);
  const Vec3 forward0 = forward_from_across((joint(P, 0, kRightHip) - joint(P, 0, kLeftHip)) +
                                            (joint(P, 0, kRightShoulder) - joint(P, 0, kLeftShoulder)))
                            .normalized();
  const Quat facing = qbetween(forward0, Vec3(0, 0, 1));
  for (int t = 0; t < frames; ++t)
    for (int j = 0; j < J; ++j) set_joint(P, t, j, facing * joint(P, t, j));
  const Matrix& G = P;  // global positions from here on

  // 5: IK with the dataset's swapped hip labels, smoothed forward, root_0 forced to identity.
  std::vector<Vec3> forward(frames);
  for (int t = 0; t < frames; ++t)
    forward[t] = forward_from_across((joint(G, t, kLeftHip) - joint(G, t, kRightHip)) +
                                     (joint(G, t, kRightShoulder) - joint(G, t, kLeftShoulder)));
  forward = detail::gaussian_smooth(forward, 20.0);
  std::vector<Quat> root(frames);
  for (int t = 0; t < frames; ++t) root[t] = qbetween(forward[t].normalized(), Vec3(0, 0, 1));
  root[0] = Quat::Identity();

  Matrix rot6d = Matrix::Zero(frames, 6 * J);
  for (int t = 0; t < frames; ++t) {
    for (const auto& chain : kChains) {
      Quat R = root[t];  // every chain starts from the root rotation, even those starting at joint 9
      for (std::size_t k = 0; k + 1 < chain.size(); ++k) {
        const int parent = chain[k], child = chain[k + 1];
        const Vec3 v = (joint(G, t, child) - joint(G, t, parent)).normalized();
        const Quat swing = qbetween(kRawOffsets[child], v);
        const Quat local = R.conjugate() * swing;
        const Mat3 m = local.toRotationMatrix();
        rot6d.block<1, 6>(t, 6 * child) << m(0, 0), m(1, 0), m(2, 0), m(0, 1), m(1, 1), m(2, 1);
        R = R * local;
      }
    }
  }

  Matrix F(frames - 1, kHumanML3DDim);
  int col = 0;
  for (int t = 0; t + 1 < frames; ++t) {
    col = 0;
    const Quat delta = root[t + 1] * root[t].conjugate();
    F(t, col++) = std::asin(std::clamp(delta.y(), -1.0, 1.0));
    const Vec3 v = root[t + 1] * (joint(G, t + 1, 0) - joint(G, t, 0));
    F(t, col++) = v.x();
    F(t, col++) = v.z();
    const Vec3 ground_root(G(t, 0), 0.0, G(t, 2));
    F(t, col++) = (root[t] * (joint(G, t, 0) - ground_root)).y();
    for (int j = 1; j < J; ++j) {
      F.block<1, 3>(t, col) = (root[t] * (joint(G, t, j) - ground_root)).transpose();
      col += 3;
    }
    F.block(t, col, 1, 6 * (J - 1)) = rot6d.block(t, 6, 1, 6 * (J - 1));
    col += 6 * (J - 1);
    for (int j = 0; j < J; ++j) {
      F.block<1, 3>(t, col) = (root[t] * (joint(G, t + 1, j) - joint(G, t, j))).transpose();
      col += 3;
    }
    for (const int* feet : {kFeetLeft, kFeetRight})
      for (int k = 0; k < 2; ++k)
        F(t, col++) = (joint(G, t + 1, feet[k]) - joint(G, t, feet[k])).squaredNorm() < feet_threshold ? 1.0 : 0.0;
  }
  return F;
}

Matrix recover_from_ric(const Matrix& features, int joints) {
  if (joints < 2) throw Error("recover_from_ric: need at least 2 joints");
  if (features.cols() < 4 + 3 * (joints - 1))
    throw Error("recover_from_ric: " + std::to_string(features.cols()) + " columns is too few for " +
                std::to_string(joints) + " joints");
  const int rows = static_cast<int>(features.rows());
  Matrix out(rows, 3 * joints);
  double half_angle = 0.0;
  Vec3 root = Vec3::Zero();
  for (int t = 0; t < rows; ++t) {
    if (t > 0) half_angle += features(t - 1, 0);
    const Quat r(std::cos(half_angle), 0.0, std::sin(half_angle), 0.0);
    if (t > 0) root += r.conjugate() * Vec3(features(t - 1, 1), 0.0, features(t - 1, 2));
    const Vec3 pelvis(root.x(), features(t, 3), root.z());
    out.block<1, 3>(t, 0) = pelvis.transpose();
    for (int j = 1; j < joints; ++j) {
      const Vec3 ric = features.block<1, 3>(t, 4 + 3 * (j - 1)).transpose();
      out.block<1, 3>(t, 3 * j) = (r.conjugate() * ric + Vec3(root.x(), 0.0, root.z())).transpose();
    }
  }
  return out;
}

Matrix restore_final_frame(const Matrix& joints, const Matrix& features) {
  constexpr int J = kHumanML3DJoints;
  if (joints.cols() != 3 * J || features.cols() != kHumanML3DDim || joints.rows() != features.rows() || joints.rows() < 1)
    throw Error("restore_final_frame: expected T × 66 joints and T × 263 vectors of the same clip");
  const int rows = static_cast<int>(features.rows());
  double half_angle = 0.0;
  for (int t = 0; t + 1 < rows; ++t) half_angle += features(t, 0);
  const Quat r(std::cos(half_angle), 0.0, std::sin(half_angle), 0.0);
  constexpr int kVelocityColumn = 4 + 3 * (J - 1) + 6 * (J - 1);
  Matrix out(rows + 1, 3 * J);
  out.topRows(rows) = joints;
  for (int j = 0; j < J; ++j) {
    const Vec3 velocity = features.block<1, 3>(rows - 1, kVelocityColumn + 3 * j).transpose();
    out.block<1, 3>(rows, 3 * j) = (joint(joints, rows - 1, j) + r.conjugate() * velocity).transpose();
  }
  return out;
}

}  // namespace ft
