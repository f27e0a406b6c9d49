#include "freetalker/motion/foot_planting.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "freetalker/base/error.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/motion/rotations.h"

namespace ft {
namespace {

using L = FeatureLayout;
constexpr double kMaxSmoothingFrames = 10.0;  // beyond half a second a correction lands on another step

// Offsets 0 … ⌈3σ⌉ of a Gaussian whose weights at ±k sum to 1; σ = 0: just {1}.
std::vector<double> half_gaussian(double sigma) {
  if (sigma <= 0) return {1.0};
  std::vector<double> w(size_t(std::ceil(3 * sigma)) + 1);
  double sum = 0;
  for (size_t k = 0; k < w.size(); ++k) sum += (k == 0 ? 1 : 2) * (w[k] = std::exp(-0.5 * double(k * k) / (sigma * sigma)));
  for (double& v : w) v /= sum;
  return w;
}

}  // namespace

void FootPlantingConfig::validate() const {
  if (!(contact_height > 0 && std::isfinite(contact_height)))
    throw Error("foot planting: 'contact_height' must be a positive number of metres, got " + std::to_string(contact_height));
  if (!(max_slip_speed > 0 && std::isfinite(max_slip_speed)))
    throw Error("foot planting: 'max_slip_speed' must be a positive speed in m/s, got " + std::to_string(max_slip_speed));
  if (!(smoothing_frames >= 0 && smoothing_frames <= kMaxSmoothingFrames))
    throw Error("foot planting: 'smoothing_frames' must lie in [0, " + std::to_string(kMaxSmoothingFrames) + "], got " +
                std::to_string(smoothing_frames));
}

FootPlanting::FootPlanting(const Skeleton& skeleton, double fps, FootPlantingConfig config) {
  config.validate();
  weights_ = half_gaussian(config.smoothing_frames);
  if (!(fps > 0 && std::isfinite(fps))) throw Error("foot planting: 'fps' must be positive, got " + std::to_string(fps));
  if (skeleton.num_joints() != L::kJoints)
    throw Error("foot planting: needs the 55-joint SMPL-X skeleton, got " + std::to_string(skeleton.num_joints()) + " joints");
  double floor = std::numeric_limits<double>::infinity();  // the rest pose stands on its lowest foot joint
  for (int j : kFootJoints) floor = std::min(floor, skeleton.rest_position(j).y());
  for (size_t k = 0; k < kFootJoints.size(); ++k)
    contact_ceiling_[k] = skeleton.rest_position(kFootJoints[k]).y() - floor + config.contact_height;
  max_slip_per_frame_ = config.max_slip_speed / fps;
  corrections_.assign(size_t(radius()), Vec3::Zero());  // rows before the first: nothing to correct
}

FootPlanting::Row FootPlanting::read(const Eigen::Ref<const Matrix>& rows, int t) const {
  Row r;
  r.yaw_velocity = rows(t, L::kRootYawVelocity);
  r.velocity = Vec3(rows(t, L::kRootVelocity), 0.0, rows(t, L::kRootVelocity + 1));
  for (size_t k = 0; k < kFootJoints.size(); ++k) r.feet[k] = rows.block<1, 3>(t, L::kRic + 3 * (kFootJoints[k] - 1)).transpose();
  return r;
}

Vec3 FootPlanting::slip(const Row& before, const Row& after) {
  ++stats_.steps;
  // Frame t − 1's heading frame seen from frame t's: the yaw row t − 1 turns by, undone.
  const Quat back = quat_about_y(-before.yaw_velocity);
  double least = std::numeric_limits<double>::infinity();
  Vec3 slip = Vec3::Zero();
  for (size_t k = 0; k < kFootJoints.size(); ++k) {
    if (before.feet[k].y() >= contact_ceiling_[k] || after.feet[k].y() >= contact_ceiling_[k]) continue;
    Vec3 step = before.velocity + after.feet[k] - back * before.feet[k];
    step.y() = 0;
    const double length = step.norm();
    if (length < max_slip_per_frame_ && length < least) least = length, slip = step;
  }
  if (std::isfinite(least)) {
    stats_.mean_slip_mm += (1000.0 * least - stats_.mean_slip_mm) / ++stats_.planted_steps;
  }
  return slip;
}

FootPlanting::Ready FootPlanting::push(const Eigen::Ref<const Matrix>& rows) {
  if (finished_) throw Error("foot planting: rows pushed after finish()");
  if (rows.cols() != L::kDim) throw Error("foot planting: rows must have 659 columns, got " + std::to_string(rows.cols()));
  for (int t = 0; t < rows.rows(); ++t) {
    const Row row = read(rows, t);
    if (!rows_.empty()) corrections_.push_back(slip(rows_.back(), row));
    rows_.push_back(row);
    ++pushed_;
  }
  // Row r is final once the corrections of rows up to r + radius are known: those have a successor.
  return release(std::max(final_, pushed_ - 1 - radius()));
}

FootPlanting::Ready FootPlanting::finish() {
  if (finished_) throw Error("foot planting: finish() called twice");
  finished_ = true;
  // The last row has no step to plant, nor do rows past the end.
  while (int(corrections_.size()) < pushed_ - final_ + 2 * radius()) corrections_.push_back(Vec3::Zero());
  return release(pushed_);
}

FootPlanting::Ready FootPlanting::release(int end) {
  Ready ready;
  ready.first = final_;
  ready.velocity.resize(end - final_, 2);
  const int R = radius();
  // Steps that exist: rows 0 … pushed_ − 2 (after finish; before it, all released rows' neighbours do).
  // At the motion's ends the weights of the steps that exist are made to sum to 1, so a stance the
  // motion starts or ends in is held from its first frame to its last.
  const int last_step = finished_ ? pushed_ - 2 : std::numeric_limits<int>::max();
  for (int r = final_; r < end; ++r) {
    Vec3 shift = Vec3::Zero();
    double weight = 0;
    for (int k = -R; k <= R; ++k) {
      if (r + k < 0 || r + k > last_step) continue;
      const double w = weights_[size_t(std::abs(k))];
      shift += w * corrections_[size_t(r - final_ + R + k)];  // corrections_[i] is row final_ − R + i's
      weight += w;
    }
    const Vec3 v = rows_[size_t(r - final_)].velocity - (weight > 0 ? Vec3(shift / weight) : Vec3::Zero());
    ready.velocity.row(r - final_) << v.x(), v.z();
  }
  for (int r = final_; r < end; ++r) rows_.pop_front(), corrections_.pop_front();
  final_ = end;
  return ready;
}

FootPlantingStats plant_feet(FootPlanting& planting, Eigen::Ref<Matrix> rows) {
  for (const FootPlanting::Ready& ready : {planting.push(rows), planting.finish()})
    rows.block(ready.first, L::kRootVelocity, ready.velocity.rows(), 2) = ready.velocity;
  return planting.stats();
}

}  // namespace ft
