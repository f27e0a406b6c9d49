// Foot planting (motion/foot_planting.h) on the rows DoubleTake emits, in order, before ArrivalSteering
// makes its targets exact (internal to the engine).
//
//   PlantedRows planted(model.bundle.mean, model.bundle.std, config.foot_planting);
//   io.emit = [&](int from, const torch::Tensor& r) { auto [f, rows] = planted.push(from, r); ... };
//   auto [f, rest] = planted.flush();      // the rows held back until now
//   report["foot_planting"] = planted.report();
//
// A row is final once the few rows after it are in (FootPlanting::radius), so each push holds its last
// rows back. Planting runs before the arrival targets are made exact: their correction then spreads over
// the walk instead of being undone by the planted feet.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <torch/torch.h>
#include <utility>

#include "freetalker/motion/foot_planting.h"

namespace ft {

class PlantedRows {
 public:
  // mean/std: the model's de-normalisation (659 values). enabled = false passes rows through unchanged.
  PlantedRows(const torch::Tensor& mean, const torch::Tensor& std, bool enabled);
  // Normalised rows [from, from + n), in order from row 0, in; rows ready to use out (their first row,
  // the rows; possibly none).
  std::pair<int, torch::Tensor> push(int from, const torch::Tensor& rows);
  std::pair<int, torch::Tensor> flush();
  void restart();  // a new pass over the talk from row 0 (forgets the held rows and the figures)
  nlohmann::json report() const;

 private:
  std::pair<int, torch::Tensor> release(const FootPlanting::Ready& ready);

  std::unique_ptr<FootPlanting> planting_;  // none: planting is off and rows pass through
  torch::Tensor mean_, std_;   // CPU double
  torch::Tensor held_;         // rows pushed, normalised, not yet released (from FootPlanting's first unready row)
  int next_ = 0;               // the row after the last one pushed
};

}  // namespace ft
