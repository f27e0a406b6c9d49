// Smoothness, kinetic features, Fréchet distance and diversity (motion_metrics.h states the definitions).
// Beat consistency, foot skating and SSIM are in motion_metrics_frames.cc.
#include "freetalker/eval/motion_metrics.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "freetalker/base/error.h"

namespace ft {
namespace detail {

// Shared with motion_metrics_frames.cc: positions must be frames × 3J, finite, with enough frames.
void check_metric_positions(const Matrix& positions, double fps, Eigen::Index min_frames, const std::string& where,
                            const std::string& argument) {
  if (!(fps > 0) || !std::isfinite(fps)) throw Error(where + ": 'fps' must be > 0, got " + std::to_string(fps));
  if (positions.cols() == 0 || positions.cols() % 3 != 0)
    throw Error(where + ": '" + argument + "' needs 3 columns per joint, got " + std::to_string(positions.cols()));
  if (positions.rows() < min_frames)
    throw Error(where + ": '" + argument + "' has " + std::to_string(positions.rows()) + " frames; at least " +
                std::to_string(min_frames) + " are needed");
  if (!positions.allFinite()) throw Error(where + ": '" + argument + "' holds NaN or infinity");
}

}  // namespace detail

namespace {

using detail::check_metric_positions;

// Pooled mean/std of magnitudes from running sums; the sums stay exact enough in double for the few
// million samples an evaluation set gives.
struct MagnitudeAccumulator {
  double sum = 0, sum_squares = 0;
  long count = 0;
  void add(double x) {
    sum += x;
    sum_squares += x * x;
    ++count;
  }
  MagnitudeStats stats() const {
    MagnitudeStats s;
    s.samples = count;
    if (count == 0) return s;
    s.mean = sum / double(count);
    s.std = std::sqrt(std::max(0.0, sum_squares / double(count) - s.mean * s.mean));
    return s;
  }
};

void accumulate_derivatives(const Matrix& p, double fps, MagnitudeAccumulator& acceleration, MagnitudeAccumulator& jerk) {
  const Eigen::Index frames = p.rows(), joints = p.cols() / 3;
  const double fps2 = fps * fps, fps3 = fps2 * fps;
  for (Eigen::Index t = 1; t + 1 < frames; ++t)
    for (Eigen::Index j = 0; j < joints; ++j) {
      const auto at = [&](Eigen::Index f) { return p.block<1, 3>(f, 3 * j); };
      acceleration.add((at(t + 1) - 2.0 * at(t) + at(t - 1)).norm() * fps2);
      if (t + 2 < frames) jerk.add((at(t + 2) - 3.0 * at(t + 1) + 3.0 * at(t) - at(t - 1)).norm() * fps3);
    }
}

}  // namespace

SmoothnessReport measure_smoothness(const Matrix& positions, double fps) {
  return measure_smoothness(std::vector<Matrix>{positions}, fps);
}

SmoothnessReport measure_smoothness(const std::vector<Matrix>& clips, double fps) {
  if (clips.empty()) throw Error("measure_smoothness: 'clips' is empty");
  MagnitudeAccumulator acceleration, jerk;
  for (size_t i = 0; i < clips.size(); ++i) {
    check_metric_positions(clips[i], fps, 4, "measure_smoothness",
                           clips.size() == 1 ? "positions" : "clips[" + std::to_string(i) + "]");
    accumulate_derivatives(clips[i], fps, acceleration, jerk);
  }
  return {acceleration.stats(), jerk.stats()};
}

SmoothnessRatio smoothness_ratio(const SmoothnessReport& generated, const SmoothnessReport& reference) {
  if (!(reference.acceleration.mean > 0) || !(reference.jerk.mean > 0))
    throw Error("smoothness_ratio: 'reference' is motionless (zero mean acceleration or jerk)");
  return {generated.acceleration.mean / reference.acceleration.mean, generated.jerk.mean / reference.jerk.mean};
}

Eigen::RowVectorXd kinetic_features(const Matrix& positions, double fps) {
  check_metric_positions(positions, fps, 3, "kinetic_features", "positions");
  const Eigen::Index frames = positions.rows(), joints = positions.cols() / 3;
  const double samples = double(frames - 2);
  Eigen::RowVectorXd features = Eigen::RowVectorXd::Zero(3 * joints);
  for (Eigen::Index t = 1; t + 1 < frames; ++t)
    for (Eigen::Index j = 0; j < joints; ++j) {
      const auto at = [&](Eigen::Index f) { return positions.block<1, 3>(f, 3 * j); };
      const Eigen::RowVector3d v = (at(t + 1) - at(t - 1)) * (0.5 * fps);
      const Eigen::RowVector3d a = (at(t + 1) - 2.0 * at(t) + at(t - 1)) * (fps * fps);
      features[3 * j] += 0.5 * (v.x() * v.x() + v.z() * v.z()) / samples;
      features[3 * j + 1] += 0.5 * v.y() * v.y() / samples;
      features[3 * j + 2] += v.norm() * a.norm() / samples;
    }
  return features;
}

Matrix kinetic_features(const std::vector<Matrix>& clips, double fps) {
  if (clips.empty()) throw Error("kinetic_features: 'clips' is empty");
  Matrix out(Eigen::Index(clips.size()), clips[0].cols());
  for (size_t i = 0; i < clips.size(); ++i) {
    if (clips[i].cols() != clips[0].cols())
      throw Error("kinetic_features: 'clips[" + std::to_string(i) + "]' has " + std::to_string(clips[i].cols()) +
                  " columns, clips[0] has " + std::to_string(clips[0].cols()));
    try {
      out.row(Eigen::Index(i)) = kinetic_features(clips[i], fps);
    } catch (const Error& e) {
      throw Error("clips[" + std::to_string(i) + "]: " + e.what());
    }
  }
  return out;
}

FeatureScale fit_feature_scale(const Matrix& reference, double relative_std_floor) {
  if (!(relative_std_floor >= 0)) throw Error("fit_feature_scale: 'relative_std_floor' must be ≥ 0");
  if (reference.rows() < 2 || reference.cols() == 0)
    throw Error("fit_feature_scale: 'reference' needs ≥ 2 rows and ≥ 1 column, got " +
                std::to_string(reference.rows()) + " × " + std::to_string(reference.cols()));
  if (!reference.allFinite()) throw Error("fit_feature_scale: 'reference' holds NaN or infinity");
  FeatureScale scale;
  scale.mean = reference.colwise().mean();
  const Matrix centred = reference.rowwise() - scale.mean;
  scale.std = (centred.colwise().squaredNorm() / double(reference.rows() - 1)).cwiseSqrt();
  std::vector<double> sorted(scale.std.data(), scale.std.data() + scale.std.size());
  std::nth_element(sorted.begin(), sorted.begin() + long(sorted.size() / 2), sorted.end());
  const double floor = std::max(1e-12, relative_std_floor * sorted[sorted.size() / 2]);
  scale.std = scale.std.cwiseMax(floor);
  return scale;
}

Matrix apply_feature_scale(const Matrix& features, const FeatureScale& scale) {
  if (features.cols() != scale.mean.size() || scale.std.size() != scale.mean.size())
    throw Error("apply_feature_scale: 'features' has " + std::to_string(features.cols()) + " columns, the scale " +
                std::to_string(scale.mean.size()));
  return ((features.rowwise() - scale.mean).array().rowwise() / scale.std.array()).matrix();
}

void FrechetConfig::validate() const {
  if (!(relative_std_floor >= 0)) throw Error("FrechetConfig: 'relative_std_floor' must be ≥ 0");
  if (!(ridge >= 0) || !std::isfinite(ridge)) throw Error("FrechetConfig: 'ridge' must be ≥ 0");
}

namespace {

// Square root of a symmetric PSD matrix by eigen-decomposition; round-off negatives become 0.
Matrix symmetric_sqrt(const Matrix& m) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(m);
  const Eigen::VectorXd roots = solver.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return solver.eigenvectors() * roots.asDiagonal() * solver.eigenvectors().transpose();
}

Matrix covariance(const Matrix& x, const Eigen::RowVectorXd& mean) {
  const Matrix centred = x.rowwise() - mean;
  return centred.transpose() * centred / double(x.rows() - 1);
}

}  // namespace

double frechet_distance(const Matrix& reference, const Matrix& generated, const FrechetConfig& config) {
  config.validate();
  if (generated.rows() < 2) throw Error("frechet_distance: 'generated' needs ≥ 2 rows, got " + std::to_string(generated.rows()));
  if (generated.cols() != reference.cols())
    throw Error("frechet_distance: 'generated' has " + std::to_string(generated.cols()) + " columns, 'reference' " +
                std::to_string(reference.cols()));
  if (!generated.allFinite()) throw Error("frechet_distance: 'generated' holds NaN or infinity");
  FeatureScale scale;
  try {
    scale = fit_feature_scale(reference, config.relative_std_floor);
  } catch (const Error& e) {
    throw Error(std::string("frechet_distance: ") + e.what());
  }
  const Matrix r = apply_feature_scale(reference, scale), g = apply_feature_scale(generated, scale);
  const Eigen::RowVectorXd mean_r = r.colwise().mean(), mean_g = g.colwise().mean();
  const Eigen::Index d = r.cols();
  const Matrix ridge = config.ridge * Matrix::Identity(d, d);
  const Matrix sigma_r = covariance(r, mean_r) + ridge, sigma_g = covariance(g, mean_g) + ridge;
  const Matrix root_r = symmetric_sqrt(sigma_r);
  Matrix inner = root_r * sigma_g * root_r;
  inner = 0.5 * (inner + inner.transpose());  // symmetric in exact arithmetic; make it so for the solver
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(inner, Eigen::EigenvaluesOnly);
  const double trace_sqrt = solver.eigenvalues().cwiseMax(0.0).cwiseSqrt().sum();
  const double distance = (mean_r - mean_g).squaredNorm() + sigma_r.trace() + sigma_g.trace() - 2.0 * trace_sqrt;
  return std::max(0.0, distance);  // the identical-set case can land at −1e-12
}

void DiversityConfig::validate() const {
  if (pairs < 1) throw Error("DiversityConfig: 'pairs' must be ≥ 1");
}

double diversity(const Matrix& features, const DiversityConfig& config) {
  config.validate();
  const Eigen::Index n = features.rows();
  if (n < 2) throw Error("diversity: 'features' needs ≥ 2 rows, got " + std::to_string(n));
  if (!features.allFinite()) throw Error("diversity: 'features' holds NaN or infinity");
  const auto distance = [&](Eigen::Index i, Eigen::Index j) { return (features.row(i) - features.row(j)).norm(); };
  double total = 0;
  const double all_pairs = 0.5 * double(n) * double(n - 1);
  if (all_pairs <= double(config.pairs)) {
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = i + 1; j < n; ++j) total += distance(i, j);
    return total / all_pairs;
  }
  // Draw mod n rather than std::uniform_int_distribution, whose output differs between standard libraries.
  std::mt19937_64 rng(config.seed);
  const auto draw = [&] { return Eigen::Index(rng() % std::uint64_t(n)); };
  for (int k = 0; k < config.pairs; ++k) {
    const Eigen::Index i = draw();
    Eigen::Index j = draw();
    while (j == i) j = draw();
    total += distance(i, j);
  }
  return total / double(config.pairs);
}

}  // namespace ft
