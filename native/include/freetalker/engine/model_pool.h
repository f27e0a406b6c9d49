// Loaded models kept between generations (issue 20: a second Generate press in the add-on, a batch of
// CLI-style calls from Python, should not read the .ftm and build the text encoder again).
//
//   {
//     ft::ModelLease lease = ft::lease_model("assets/models/default.ftm", "auto");
//     ft::InferenceModel& model = *lease;    // loaded now, or an idle instance of the same file
//     ...sample...
//   }                                        // back in the pool, for the next generation
//
// An instance is never shared: two generations at once get two instances (the second is loaded). The
// pool keys instances by the file as it is on disk now — its canonical path, size and modification
// time — and the device, so a model file rewritten by training or copied over is loaded afresh. At most
// kIdleModels instances wait idle (least recently returned first out); clear_model_pool() drops them.
#pragma once

#include <memory>
#include <string>

#include "freetalker/engine/inference_model.h"

namespace ft {

constexpr int kIdleModels = 2;

class ModelLease {
 public:
  ModelLease(std::unique_ptr<InferenceModel> model, std::string key, bool reused);
  ModelLease(ModelLease&&) noexcept = default;
  ModelLease& operator=(ModelLease&&) = delete;
  ModelLease(const ModelLease&) = delete;
  ~ModelLease();  // returns the instance to the pool

  InferenceModel& operator*() { return *model_; }
  InferenceModel* operator->() { return model_.get(); }
  bool reused() const { return reused_; }  // true: no file was read for this lease

 private:
  std::unique_ptr<InferenceModel> model_;
  std::string key_;
  bool reused_ = false;
};

// Throws what InferenceModel::load throws (the file, the device).
ModelLease lease_model(const std::string& path, const std::string& device);
void clear_model_pool();
int idle_models();  // instances waiting in the pool now

}  // namespace ft
