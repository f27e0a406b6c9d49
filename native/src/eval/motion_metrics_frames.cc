// Frame-level metrics: beat consistency, foot skating and feature SSIM (motion_metrics.h states the
// definitions). Smoothness, kinetic features, Fréchet distance and diversity are in motion_metrics.cc.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "base/gaussian_filter.h"
#include "freetalker/base/error.h"
#include "freetalker/eval/motion_metrics.h"

namespace ft {
namespace detail {
// Defined in motion_metrics.cc: throws ft::Error naming `argument` unless positions are frames × 3J,
// finite, with at least min_frames rows.
void check_metric_positions(const Matrix& positions, double fps, Eigen::Index min_frames, const std::string& where,
                            const std::string& argument);
}  // namespace detail

namespace {

using detail::check_metric_positions;

// Mean joint speed per frame (m/s): central differences inside, one-sided at the two ends.
std::vector<double> mean_joint_speed(const Matrix& p, double fps) {
  const Eigen::Index frames = p.rows(), joints = p.cols() / 3;
  std::vector<double> speed(size_t(frames), 0.0);
  for (Eigen::Index t = 0; t < frames; ++t) {
    const Eigen::Index after = std::min(t + 1, frames - 1), before = std::max<Eigen::Index>(t - 1, 0);
    const double span = double(after - before) / fps;
    double sum = 0;
    for (Eigen::Index j = 0; j < joints; ++j) sum += (p.block<1, 3>(after, 3 * j) - p.block<1, 3>(before, 3 * j)).norm();
    speed[size_t(t)] = sum / double(joints) / span;
  }
  return speed;
}

// Linear interpolation between order statistics (numpy's default percentile).
double percentile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  const double position = q / 100.0 * double(values.size() - 1);
  const size_t low = size_t(std::floor(position)), high = std::min(low + 1, values.size() - 1);
  return values[low] + (position - double(low)) * (values[high] - values[low]);
}

}  // namespace

void BeatConfig::validate() const {
  if (!(speed_smoothing_sigma >= 0) || !std::isfinite(speed_smoothing_sigma))
    throw Error("BeatConfig: 'speed_smoothing_sigma' must be ≥ 0");
  if (!(sigma > 0) || !std::isfinite(sigma)) throw Error("BeatConfig: 'sigma' must be > 0");
}

namespace {

// Onset seconds → sorted frames; throws naming the bad entry.
std::vector<double> onset_frames(const std::vector<double>& onset_seconds, double fps, const std::string& where) {
  std::vector<double> onsets;
  onsets.reserve(onset_seconds.size());
  for (size_t i = 0; i < onset_seconds.size(); ++i) {
    if (!std::isfinite(onset_seconds[i]))
      throw Error(where + ": 'onset_seconds[" + std::to_string(i) + "]' is not finite");
    onsets.push_back(onset_seconds[i] * fps);
  }
  std::sort(onsets.begin(), onsets.end());
  return onsets;
}

// The strict local minima of the smoothed mean joint speed.
std::vector<int> motion_beats(const Matrix& positions, double fps, const BeatConfig& config) {
  // The shared Gaussian filter works on Vec3; the speed rides in x.
  const std::vector<double> raw = mean_joint_speed(positions, fps);
  std::vector<Vec3> packed(raw.size(), Vec3::Zero());
  for (size_t t = 0; t < raw.size(); ++t) packed[t].x() = raw[t];
  packed = detail::gaussian_smooth(packed, config.speed_smoothing_sigma);
  std::vector<int> beats;
  for (size_t t = 1; t + 1 < packed.size(); ++t)
    if (packed[t].x() < packed[t - 1].x() && packed[t].x() <= packed[t + 1].x()) beats.push_back(int(t));
  return beats;
}

// Mean over beats of exp(−d² / 2σ²), d = frames to the nearest onset (sorted); 0 without beats or onsets.
double score_beats(const std::vector<int>& beats, const std::vector<double>& onsets, double sigma) {
  if (onsets.empty() || beats.empty()) return 0.0;
  double total = 0;
  for (int beat : beats) {
    const auto next = std::lower_bound(onsets.begin(), onsets.end(), double(beat));
    double d = std::numeric_limits<double>::infinity();
    if (next != onsets.end()) d = *next - beat;
    if (next != onsets.begin()) d = std::min(d, beat - *std::prev(next));
    total += std::exp(-d * d / (2.0 * sigma * sigma));
  }
  return total / double(beats.size());
}

}  // namespace

BeatReport beat_consistency(const Matrix& positions, double fps, const std::vector<double>& onset_seconds,
                            const BeatConfig& config) {
  config.validate();
  check_metric_positions(positions, fps, 3, "beat_consistency", "positions");
  const std::vector<double> onsets = onset_frames(onset_seconds, fps, "beat_consistency");
  BeatReport report;
  report.onsets = int(onsets.size());
  report.beat_frames = motion_beats(positions, fps, config);
  report.motion_beats = int(report.beat_frames.size());
  report.score = score_beats(report.beat_frames, onsets, config.sigma);
  return report;
}

BeatAlignment beat_alignment(const Matrix& positions, double fps, const std::vector<double>& onset_seconds,
                             double min_shift_seconds, const BeatConfig& config) {
  config.validate();
  check_metric_positions(positions, fps, 3, "beat_alignment", "positions");
  if (!(min_shift_seconds > 0) || !std::isfinite(min_shift_seconds))
    throw Error("beat_alignment: 'min_shift_seconds' must be > 0");
  const std::vector<double> onsets = onset_frames(onset_seconds, fps, "beat_alignment");
  const std::vector<int> beats = motion_beats(positions, fps, config);
  BeatAlignment out;
  out.score = score_beats(beats, onsets, config.sigma);
  if (beats.empty() || onsets.empty()) return out;
  const double frames = double(positions.rows());
  const int first = int(std::ceil(min_shift_seconds * fps)), last = int(std::floor(frames - min_shift_seconds * fps));
  double sum = 0;
  std::vector<double> moved(onsets.size());
  for (int shift = first; shift <= last; ++shift) {
    for (size_t i = 0; i < onsets.size(); ++i) moved[i] = std::fmod(onsets[i] + shift, frames);
    std::sort(moved.begin(), moved.end());
    sum += score_beats(beats, moved, config.sigma);
    ++out.shifts;
  }
  if (out.shifts == 0) return out;
  out.shifted = sum / double(out.shifts);
  out.alignment = out.score - out.shifted;
  return out;
}

void FootSkatingConfig::validate() const {
  if (foot_joints.empty()) throw Error("FootSkatingConfig: 'foot_joints' is empty");
  for (int j : foot_joints)
    if (j < 0) throw Error("FootSkatingConfig: 'foot_joints' holds a negative index " + std::to_string(j));
  if (!(floor_percentile >= 0 && floor_percentile <= 100))
    throw Error("FootSkatingConfig: 'floor_percentile' must be in [0, 100]");
  if (!(contact_height > 0) || !std::isfinite(contact_height)) throw Error("FootSkatingConfig: 'contact_height' must be > 0");
  if (!(slide_speed >= 0) || !std::isfinite(slide_speed)) throw Error("FootSkatingConfig: 'slide_speed' must be ≥ 0");
}

FootSkatingReport measure_foot_skating(const Matrix& positions, double fps, const FootSkatingConfig& config) {
  config.validate();
  check_metric_positions(positions, fps, 2, "measure_foot_skating", "positions");
  const Eigen::Index frames = positions.rows(), joints = positions.cols() / 3;
  for (int j : config.foot_joints)
    if (j >= joints)
      throw Error("measure_foot_skating: foot joint " + std::to_string(j) + " is outside 'positions' (" +
                  std::to_string(joints) + " joints)");
  const double slide_per_frame = config.slide_speed / fps;
  std::vector<double> ceiling;  // per foot joint: floor + contact_height
  for (int j : config.foot_joints) {
    std::vector<double> heights(static_cast<size_t>(frames));
    for (Eigen::Index t = 0; t < frames; ++t) heights[size_t(t)] = positions(t, 3 * j + 1);
    ceiling.push_back(percentile(std::move(heights), config.floor_percentile) + config.contact_height);
  }
  FootSkatingReport report;
  report.steps = int(frames - 1);
  double skating_sum = 0, contact_sum = 0;
  long skating_samples = 0, contact_samples = 0;
  for (Eigen::Index t = 0; t + 1 < frames; ++t) {
    bool skating = false;
    for (size_t k = 0; k < config.foot_joints.size(); ++k) {
      const int j = config.foot_joints[k];
      if (positions(t, 3 * j + 1) >= ceiling[k] || positions(t + 1, 3 * j + 1) >= ceiling[k]) continue;
      const double dx = positions(t + 1, 3 * j) - positions(t, 3 * j), dz = positions(t + 1, 3 * j + 2) - positions(t, 3 * j + 2);
      const double step = std::hypot(dx, dz);
      contact_sum += step;
      ++contact_samples;
      if (step > slide_per_frame) {
        skating = true;
        skating_sum += step;
        ++skating_samples;
      }
    }
    report.skating_steps += skating ? 1 : 0;
  }
  report.skating_fraction = double(report.skating_steps) / double(report.steps);
  if (skating_samples) report.mean_skating_speed_mm = 1000.0 * skating_sum / double(skating_samples);
  if (contact_samples) report.mean_contact_speed_mm = 1000.0 * contact_sum / double(contact_samples);
  return report;
}

void SsimConfig::validate() const {
  if (window < 3 || window % 2 == 0) throw Error("SsimConfig: 'window' must be odd and ≥ 3");
  if (!(window_sigma > 0) || !std::isfinite(window_sigma)) throw Error("SsimConfig: 'window_sigma' must be > 0");
  if (!(dynamic_range > 0) || !std::isfinite(dynamic_range)) throw Error("SsimConfig: 'dynamic_range' must be > 0");
  if (!(k1 > 0) || !std::isfinite(k1)) throw Error("SsimConfig: 'k1' must be > 0");
  if (!(k2 > 0) || !std::isfinite(k2)) throw Error("SsimConfig: 'k2' must be > 0");
}

namespace {

// "Valid" separable filtering with a normalised 1-D kernel along rows, then along columns.
Eigen::MatrixXd filter_valid(const Eigen::MatrixXd& image, const Eigen::VectorXd& kernel) {
  const Eigen::Index w = kernel.size(), rows = image.rows() - w + 1, cols = image.cols() - w + 1;
  Eigen::MatrixXd down = Eigen::MatrixXd::Zero(rows, image.cols());
  for (Eigen::Index k = 0; k < w; ++k) down += kernel[k] * image.middleRows(k, rows);
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(rows, cols);
  for (Eigen::Index k = 0; k < w; ++k) out += kernel[k] * down.middleCols(k, cols);
  return out;
}

}  // namespace

double feature_ssim(const Matrix& generated, const Matrix& reference, const Eigen::VectorXd& mean,
                    const Eigen::VectorXd& std, const SsimConfig& config) {
  config.validate();
  const Eigen::Index cols = reference.cols();
  if (generated.cols() != cols)
    throw Error("feature_ssim: 'generated' has " + std::to_string(generated.cols()) + " columns, 'reference' " +
                std::to_string(cols));
  if (mean.size() != cols) throw Error("feature_ssim: 'mean' has " + std::to_string(mean.size()) + " values, not " + std::to_string(cols));
  if (std.size() != cols) throw Error("feature_ssim: 'std' has " + std::to_string(std.size()) + " values, not " + std::to_string(cols));
  if (!mean.allFinite()) throw Error("feature_ssim: 'mean' holds NaN or infinity");
  if (!std.allFinite() || !(std.minCoeff() > 0)) throw Error("feature_ssim: 'std' must be finite and > 0");
  if (!generated.allFinite()) throw Error("feature_ssim: 'generated' holds NaN or infinity");
  if (!reference.allFinite()) throw Error("feature_ssim: 'reference' holds NaN or infinity");
  const Eigen::Index rows = std::min(generated.rows(), reference.rows());
  if (rows < config.window || cols < config.window)
    throw Error("feature_ssim: 'generated'/'reference' give a " + std::to_string(rows) + " × " + std::to_string(cols) +
                " overlap, smaller than the " + std::to_string(config.window) + "-wide window");

  const auto standardise = [&](const Matrix& m) -> Eigen::MatrixXd {
    return ((m.topRows(rows).rowwise() - mean.transpose()).array().rowwise() / std.transpose().array()).matrix();
  };
  const Eigen::MatrixXd x = standardise(generated), y = standardise(reference);
  Eigen::VectorXd kernel(config.window);
  const int radius = config.window / 2;
  for (int k = -radius; k <= radius; ++k) kernel[k + radius] = std::exp(-0.5 * k * k / (config.window_sigma * config.window_sigma));
  kernel /= kernel.sum();

  const double c1 = std::pow(config.k1 * config.dynamic_range, 2), c2 = std::pow(config.k2 * config.dynamic_range, 2);
  const Eigen::ArrayXXd mu_x = filter_valid(x, kernel).array(), mu_y = filter_valid(y, kernel).array();
  const Eigen::ArrayXXd var_x = filter_valid(x.cwiseProduct(x), kernel).array() - mu_x.square();
  const Eigen::ArrayXXd var_y = filter_valid(y.cwiseProduct(y), kernel).array() - mu_y.square();
  const Eigen::ArrayXXd cov_xy = filter_valid(x.cwiseProduct(y), kernel).array() - mu_x * mu_y;
  const Eigen::ArrayXXd map = ((2.0 * mu_x * mu_y + c1) * (2.0 * cov_xy + c2)) /
                              ((mu_x.square() + mu_y.square() + c1) * (var_x + var_y + c2));
  return map.mean();
}

}  // namespace ft
