// SMPL-X fit to 3D joint positions: per-frame Levenberg–Marquardt with a pose prior (joints_fit.h).
#include "freetalker/data/joints_fit.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Cholesky>

#include "freetalker/base/error.h"
#include "freetalker/motion/rotations.h"

namespace ft {
namespace {

constexpr int J = kBodyJointCount;
// Joints whose rotation moves another body joint, each with the child that shows its direction.
constexpr std::array<int, 17> kFitted = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 12, 13, 14, 16, 17, 18, 19};
constexpr std::array<int, 17> kChild = {-1, 4, 5, 6, 7, 8, 9, 10, 11, 12, 15, 16, 17, 18, 19, 20, 21};
// Soft limits (radians from rest): generous ranges of motion; they stop the fit folding a limb
// through itself when a frame's targets are noisy, not meant as anatomy.
constexpr std::array<double, 17> kLimit = {10, 2.4, 2.4, 1.2, 2.6, 2.6, 1.2, 1.3, 1.3, 1.2, 1.2, 0.8, 0.8, 3.0, 3.0, 2.7, 2.7};
constexpr int kParams = 3 + 3 * static_cast<int>(kFitted.size());

struct Pose {
  Vec3 translation = Vec3::Zero();
  std::array<Quat, J> local;
  Pose() { local.fill(Quat::Identity()); }
};

void body_fk(const Skeleton& s, const Pose& pose, std::array<Vec3, J>& p, std::array<Quat, J>& g) {
  for (int j = 0; j < J; ++j) {
    const int parent = s.parents[j];
    if (parent < 0) {
      g[j] = pose.local[j];
      p[j] = s.rest_position(0) + pose.translation;
    } else {
      g[j] = g[parent] * pose.local[j];
      p[j] = p[parent] + g[parent] * s.offset(j);
    }
  }
}

Quat exp_map(const Vec3& v) { return quat_from_axis_angle(v); }
Vec3 log_map(const Quat& q) { return axis_angle_from_quat(q); }

// Frame-0 start: the pelvis from its children's directions, then each bone swung onto its target
// direction down the tree (no twist) — close enough for LM to converge.
Pose aligned_pose(const Skeleton& s, const std::array<Vec3, J>& target) {
  Pose pose;
  pose.translation = target[0] - s.rest_position(0);
  std::vector<Vec3> from, to;
  for (int c : {1, 2, 3}) from.push_back(s.offset(c)), to.push_back(target[c] - target[0]);
  pose.local[0] = align_directions(from, to);
  std::array<Quat, J> g;
  g[0] = pose.local[0];
  for (int j = 1; j < J; ++j) {
    const int parent = s.parents[j];
    g[j] = g[parent];
    const auto k = std::find(kFitted.begin(), kFitted.end(), j) - kFitted.begin();
    if (k < static_cast<long>(kFitted.size())) {
      const int c = kChild[k];
      const Vec3 want = target[c] - target[j];
      if (want.norm() > 1e-9) g[j] = (Quat::FromTwoVectors(g[parent] * s.offset(c), want) * g[parent]).normalized();
    }
    pose.local[j] = (g[parent].conjugate() * g[j]).normalized();
  }
  return pose;
}

struct FrameProblem {
  const Skeleton& skeleton;
  const JointsFitConfig& config;
  std::array<Vec3, J> target;
  const Pose* previous = nullptr;

  static constexpr int kResiduals = 3 * J + 3 * 17 + 3 * 17 + 17;

  Pose apply(const Pose& base, const Eigen::VectorXd& delta) const {
    Pose pose = base;
    pose.translation += delta.head<3>();
    for (std::size_t k = 0; k < kFitted.size(); ++k)
      pose.local[kFitted[k]] = (base.local[kFitted[k]] * exp_map(delta.segment<3>(3 + 3 * k))).normalized();
    return pose;
  }

  Eigen::VectorXd residuals(const Pose& pose) const {
    Eigen::VectorXd r = Eigen::VectorXd::Zero(kResiduals);
    std::array<Vec3, J> p;
    std::array<Quat, J> g;
    body_fk(skeleton, pose, p, g);
    for (int j = 0; j < J; ++j) r.segment<3>(3 * j) = p[j] - target[j];
    int at = 3 * J;
    for (std::size_t k = 0; k < kFitted.size(); ++k, at += 3) {
      const Quat& q = pose.local[kFitted[k]];
      if (previous) r.segment<3>(at) = config.temporal_weight * log_map(previous->local[kFitted[k]].conjugate() * q);
    }
    for (std::size_t k = 0; k < kFitted.size(); ++k, at += 3) {
      if (kFitted[k] == 0) continue;  // the pelvis may face anywhere
      const Vec3 v = log_map(pose.local[kFitted[k]]);
      r.segment<3>(at) = config.rest_weight * v;
      r[3 * J + 6 * 17 + static_cast<int>(k)] = config.limit_weight * std::max(0.0, v.norm() - kLimit[k]);
    }
    return r;
  }

  Pose solve(Pose pose, int iterations) const {
    Eigen::VectorXd r = residuals(pose);
    double cost = r.squaredNorm(), lambda = 1e-3;
    Eigen::MatrixXd jac(kResiduals, kParams);
    for (int it = 0; it < iterations; ++it) {
      constexpr double h = 1e-6;
      for (int i = 0; i < kParams; ++i) {
        Eigen::VectorXd delta = Eigen::VectorXd::Zero(kParams);
        delta[i] = h;
        jac.col(i) = (residuals(apply(pose, delta)) - r) / h;
      }
      const Eigen::MatrixXd jtj = jac.transpose() * jac;
      const Eigen::VectorXd jtr = jac.transpose() * r;
      bool improved = false;
      for (int attempt = 0; attempt < 8 && !improved; ++attempt) {
        Eigen::MatrixXd a = jtj;
        a.diagonal() += lambda * (jtj.diagonal().array() + 1e-9).matrix();
        const Eigen::VectorXd step = a.ldlt().solve(-jtr);
        const Pose trial = apply(pose, step);
        const Eigen::VectorXd trial_r = residuals(trial);
        const double trial_cost = trial_r.squaredNorm();
        if (trial_cost < cost) {
          const double gain = cost - trial_cost;
          pose = trial, r = trial_r, cost = trial_cost, lambda = std::max(lambda / 3, 1e-9);
          improved = true;
          if (gain < config.tolerance) return pose;
        } else {
          lambda *= 4;
        }
      }
      if (!improved) break;
    }
    return pose;
  }
};

}  // namespace

void JointsFitConfig::validate() const {
  if (iterations < 1 || iterations > 1000) throw Error("joints fit: 'iterations' must lie in [1, 1000]");
  for (const auto& [name, value] : {std::pair<const char*, double>{"temporal_weight", temporal_weight},
                                    {"rest_weight", rest_weight}, {"limit_weight", limit_weight}, {"tolerance", tolerance}})
    if (!(value >= 0) || !std::isfinite(value)) throw Error(std::string("joints fit: '") + name + "' must be finite and ≥ 0");
}

JointsFit fit_smplx_to_joints(const Skeleton& skeleton, const Matrix& positions, double fps, const JointsFitConfig& config,
                              const JointsFitProgress& progress, const std::atomic<bool>* cancel) {
  config.validate();
  if (skeleton.num_joints() < J) throw Error("joints fit: the skeleton has fewer than 22 joints");
  if (positions.cols() != 3 * J) throw Error("joints fit: positions need 66 columns (22 joints × xyz), got " + std::to_string(positions.cols()));
  if (positions.rows() < 1) throw Error("joints fit: no frames");
  if (!positions.allFinite()) throw Error("joints fit: positions contain NaN or infinity");
  if (!(fps > 0)) throw Error("joints fit: fps must be > 0");
  const int T = static_cast<int>(positions.rows());
  JointsFit fit;
  fit.clip = MotionClip(T, skeleton.num_joints(), fps);
  fit.frame_error_m.assign(T, 0.0);
  FrameProblem problem{skeleton, config, {}, nullptr};
  Pose previous;
  double bone_mismatch = 0;
  for (int t = 0; t < T; ++t) {
    if (cancel && cancel->load()) throw Cancelled();
    for (int j = 0; j < J; ++j) problem.target[j] = positions.block<1, 3>(t, 3 * j).transpose();
    for (int j = 1; j < J; ++j)
      bone_mismatch += std::abs((problem.target[j] - problem.target[skeleton.parents[j]]).norm() - skeleton.offset(j).norm());
    Pose start = t == 0 ? aligned_pose(skeleton, problem.target) : previous;
    if (t > 0) start.translation = problem.target[0] - skeleton.rest_position(0);  // the root moves most between frames
    problem.previous = t == 0 ? nullptr : &previous;
    const Pose pose = problem.solve(start, t == 0 ? 4 * config.iterations : config.iterations);
    std::array<Vec3, J> p;
    std::array<Quat, J> g;
    body_fk(skeleton, pose, p, g);
    double error = 0;
    for (int j = 0; j < J; ++j) error += (p[j] - problem.target[j]).norm() / J;
    fit.frame_error_m[t] = error;
    fit.max_error_m = std::max(fit.max_error_m, error);
    fit.mean_error_m += error / T;
    for (int j = 0; j < J; ++j) fit.clip.set_rotation(t, j, pose.local[j]);
    fit.clip.translation.row(t) = pose.translation.transpose();
    previous = pose;
    if (progress && (t % 200 == 199 || t == T - 1)) progress(t + 1, T);
  }
  fit.bone_length_mismatch_m = bone_mismatch / (static_cast<double>(T) * (J - 1));
  return fit;
}

}  // namespace ft
