#include "freetalker/eval/seam_metrics.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "base/gaussian_filter.h"
#include "freetalker/base/error.h"

namespace ft {

void SeamConfig::validate() const {
  if (window_frames < 0) throw Error("SeamConfig: 'window_frames' must be ≥ 0");
  if (!(exclusion_seconds >= 0)) throw Error("SeamConfig: 'exclusion_seconds' must be ≥ 0");
  if (!(smoothing_seconds >= 0)) throw Error("SeamConfig: 'smoothing_seconds' must be ≥ 0");
}

std::vector<double> joint_velocity_jumps(const Matrix& positions) {
  const Eigen::Index frames = positions.rows(), joints = positions.cols() / 3;
  std::vector<double> jump(size_t(std::max<Eigen::Index>(frames, 0)), 0.0);
  for (Eigen::Index f = 1; f + 1 < frames; ++f) {
    double sum = 0;
    for (Eigen::Index j = 0; j < joints; ++j)
      sum += (positions.block(f + 1, 3 * j, 1, 3) - 2 * positions.block(f, 3 * j, 1, 3) + positions.block(f - 1, 3 * j, 1, 3))
                 .norm();
    jump[size_t(f)] = joints ? sum / double(joints) : 0.0;
  }
  return jump;
}

SeamReport measure_seams(const Matrix& positions, double fps, const std::vector<double>& transitions, const SeamConfig& config) {
  config.validate();
  if (!(fps > 0)) throw Error("measure_seams: fps must be > 0");
  if (positions.cols() % 3 != 0 || positions.cols() == 0)
    throw Error("measure_seams: positions need 3 columns per joint, got " + std::to_string(positions.cols()));
  Matrix smoothed;
  if (config.smoothing_seconds > 0) {
    smoothed = positions;
    std::vector<Vec3> track(size_t(positions.rows()));
    for (Eigen::Index j = 0; j < positions.cols() / 3; ++j) {
      for (Eigen::Index f = 0; f < positions.rows(); ++f) track[size_t(f)] = positions.block<1, 3>(f, 3 * j).transpose();
      track = detail::gaussian_smooth(track, config.smoothing_seconds * fps);
      for (Eigen::Index f = 0; f < positions.rows(); ++f) smoothed.block<1, 3>(f, 3 * j) = track[size_t(f)].transpose();
    }
  }
  const std::vector<double> jump = joint_velocity_jumps(config.smoothing_seconds > 0 ? smoothed : positions);
  const auto near_seam = [&](Eigen::Index f) {
    for (double t : transitions)
      if (std::abs(double(f) / fps - t) <= config.exclusion_seconds) return true;
    return false;
  };
  std::vector<double> elsewhere;
  for (Eigen::Index f = 1; f + 1 < positions.rows(); ++f)
    if (!near_seam(f)) elsewhere.push_back(jump[size_t(f)]);
  if (elsewhere.size() < 10)
    throw Error("measure_seams: only " + std::to_string(elsewhere.size()) +
                " frames lie away from the transitions; the reference needs at least 10");
  std::nth_element(elsewhere.begin(), elsewhere.begin() + long(elsewhere.size() / 2), elsewhere.end());
  SeamReport report;
  report.median_jump = elsewhere[elsewhere.size() / 2];
  const double reference = std::max(report.median_jump, 1e-12);
  for (double t : transitions) {
    const long centre = std::lround(t * fps);
    double worst = 0;
    for (long f = centre - config.window_frames; f <= centre + config.window_frames; ++f)
      if (f >= 1 && f + 1 < long(positions.rows())) worst = std::max(worst, jump[size_t(f)]);
    report.ratios.push_back(worst / reference);
  }
  for (double r : report.ratios) {
    report.mean_ratio += r / double(report.ratios.size());
    report.worst_ratio = std::max(report.worst_ratio, r);
  }
  return report;
}

}  // namespace ft
