// generate()'s pipeline with its sampling stage replaceable, so regenerate.cc runs the same load → plan →
// conditions → report path and changes only how the planned talk is sampled (internal to the engine).
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <vector>

#include "freetalker/engine/conditions.h"
#include "freetalker/engine/double_take.h"
#include "freetalker/engine/generate.h"
#include "freetalker/engine/inference_model.h"
#include "freetalker/timeline/timeline_plan.h"

namespace ft {
class ArrivalSteering;
class PlantedRows;
struct KeyConstraint;
}

namespace ft::generate_stages {

using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct StageSeconds {
  double conditions = 0, sampling = 0, decoding = 0;
};

// What the sampling stage gets: the planned talk, its conditions and clips, DoubleTake's settings.
struct SampleInputs {
  const Timeline& timeline;
  const TimelinePlan& plan;
  InferenceModel& model;
  const TalkConditions& conditions;
  const std::vector<TakeClip>& clips;
  const DoubleTakeConfig& take;
  const DoubleTakeHooks& hooks;
  StageSeconds& seconds;
  const MotionSink* sink = nullptr;  // set: stream the motion there (generate.h)
  ArrivalSteering* steering = nullptr;  // the segments' "arrive" targets and keyed roots (generate's own sampling only)
  const KeyConstraint* keys = nullptr;  // the timeline's pose keys (generate's own sampling only)
  PlantedRows* planted = nullptr;       // foot planting on the emitted rows (generate's own sampling only)
};

struct Stages {
  std::function<void(const TimelinePlan&)> planned;            // before any work (checks); may be empty
  std::function<GeneratedMotion(const SampleInputs&)> sample;   // empty = the whole talk, streamed
};

// The model's de-normalisation (row · std + mean) as Eigen rows.
Eigen::RowVectorXd model_mean(const InferenceModel& model);
Eigen::RowVectorXd model_std(const InferenceModel& model);

GeneratedMotion generate_with(const Timeline& timeline, const GenerateConfig& config, const Stages& stages,
                              const std::function<void(const GenerateProgress&)>& progress,
                              const std::atomic<bool>* cancel, const MotionSink* sink = nullptr);

}  // namespace ft::generate_stages
