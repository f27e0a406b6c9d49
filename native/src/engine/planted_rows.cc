#include "planted_rows.h"

#include <string>

#include "freetalker/base/constants.h"
#include "freetalker/base/error.h"
#include "freetalker/base/types.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/motion/skeleton.h"

namespace ft {
namespace {

using L = FeatureLayout;
using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

std::unique_ptr<FootPlanting> fresh_planting() {
  return std::make_unique<FootPlanting>(Skeleton::smplx_neutral(), kModelFps);
}

}  // namespace

PlantedRows::PlantedRows(const torch::Tensor& mean, const torch::Tensor& std, bool enabled)
    : planting_(enabled ? fresh_planting() : nullptr),
      mean_(mean.to(torch::kCPU, torch::kDouble)),
      std_(std.to(torch::kCPU, torch::kDouble)) {}

std::pair<int, torch::Tensor> PlantedRows::push(int from, const torch::Tensor& rows) {
  if (!planting_ || !rows.defined() || rows.size(0) == 0) return {from, rows};
  if (from != next_)
    throw Error("foot planting: rows emitted out of order (got row " + std::to_string(from) + ", expected " +
                std::to_string(next_) + ")");
  next_ = from + int(rows.size(0));
  held_ = held_.defined() ? torch::cat({held_, rows.to(held_.options())}) : rows.clone();
  const torch::Tensor values = (rows.to(torch::kCPU, torch::kDouble) * std_ + mean_).contiguous();
  const Matrix denormalised = Eigen::Map<const RowMajor>(values.data_ptr<double>(), values.size(0), values.size(1));
  return release(planting_->push(denormalised));
}

std::pair<int, torch::Tensor> PlantedRows::flush() {
  if (!planting_) return {next_, torch::Tensor()};
  return release(planting_->finish());
}

// The first ready.velocity.rows() held rows with their planted velocities, normalised as the model's.
std::pair<int, torch::Tensor> PlantedRows::release(const FootPlanting::Ready& ready) {
  const int64_t n = ready.velocity.rows();
  if (n == 0) return {ready.first, torch::Tensor()};
  const torch::Tensor out = held_.narrow(0, 0, n).clone();
  held_ = held_.narrow(0, n, held_.size(0) - n);
  const RowMajor velocity = ready.velocity;
  const torch::Tensor planted = torch::from_blob(const_cast<double*>(velocity.data()), {n, 2}, torch::kDouble);
  out.narrow(1, L::kRootVelocity, 2)
      .copy_(((planted - mean_.narrow(0, L::kRootVelocity, 2)) / std_.narrow(0, L::kRootVelocity, 2)).to(out.options()));
  return {ready.first, out};
}

void PlantedRows::restart() {
  if (!planting_) return;
  held_ = torch::Tensor();
  next_ = 0;
  planting_ = fresh_planting();
}

nlohmann::json PlantedRows::report() const {
  if (!planting_) return {{"enabled", false}};
  const FootPlantingStats& s = planting_->stats();
  return {{"enabled", true}, {"model_steps", s.steps}, {"planted_steps", s.planted_steps}, {"mean_slip_mm", s.mean_slip_mm}};
}

}  // namespace ft
