// Walking to a mark (issue 19 §4): steers the root of every segment with an "arrive" target (timeline.h)
// while DoubleTake samples it, and makes the arrival exact as its rows are emitted (internal to the engine).
//
//   ArrivalSteering steering(timeline, plan, clips, mean, std);
//   if (steering.needs_first_pass()) { ...double_take with steering.hook() and steering.finish_rows()...;
//                                      steering.learn_start_poses(); }
//   io.steer = steering.hook();   io.emit = [&](int from, const torch::Tensor& r) { use(steering.finish_rows(from, r)); };
//   report["arrivals"] = steering.report();
//
// While sampling: after every first-take step the segment's x̂0 root channels are steered
// (motion/root_path.h) to the goal in the body's frame at the segment's start, so the model samples
// legs for the path it will take. Only the clip that holds the segment's last row is steered, from the
// segment's first row in it. As rows are emitted, in order: the path so far is known, so the last
// correction is exact (to float rounding) and the report says how large it was ("correction_m": small
// = the model walked there itself). Targets in the talk's frame need the pose at the segment's start:
// a first pass samples the talk once to find it (twice the sampling time).
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <torch/torch.h>
#include <vector>

#include "freetalker/engine/double_take.h"
#include "freetalker/motion/root_path.h"
#include "pose_keys.h"
#include "freetalker/timeline/timeline.h"
#include "freetalker/timeline/timeline_plan.h"

namespace ft {

class ArrivalSteering {
 public:
  // mean/std: the model's de-normalisation (all 659 columns). Throws ft::Error naming the segment when
  // a target's segment is shorter than 2 model frames.
  // `waypoints`: keyed root poses (pose_keys.h), steered like talk-frame marks.
  ArrivalSteering(const Timeline& timeline, const TimelinePlan& plan, const std::vector<TakeClip>& clips,
                  const torch::Tensor& mean, const torch::Tensor& std, const std::vector<RootWaypoint>& waypoints = {});

  bool active() const { return !targets_.empty(); }
  bool needs_first_pass() const;
  // For DoubleTakeIo::steer (empty when inactive).
  std::function<void(int, torch::Tensor)> hook() const;
  // Emitted normalised rows [from, from + n), in order from row 0, in; rows ready to decode, with exact
  // arrivals, out: (their first row, the rows; possibly none). The last kHeldRows are held back, so a
  // target that ends just after a clip hands over still has a second of rows to be corrected over
  // (without it a key 1 row into a clip moved the root in one frame). flush() releases the rest.
  std::pair<int, torch::Tensor> finish_rows(int from, const torch::Tensor& rows);
  std::pair<int, torch::Tensor> flush();
  // After a first pass: each talk-frame target's start pose from it; forgets the pass's rows.
  void learn_start_poses();
  nlohmann::json report() const;

 private:
  struct Target {
    int segment = -1;       // JSON position of the marked segment, or −1 for a key's waypoint
    int key = -1;           // JSON position of the key in "keys", for waypoints
    int begin = 0, end = 0; // model rows; the arrival is the pose at row end − 1
    ArrivalTarget asked;
    int clip = -1;          // steered while sampling: the clip holding row end − 1
    bool start_known = true;  // talk-frame targets: after a first pass
    RootPose start;         // the body's pose at row begin in the talk's frame (talk-frame targets)
    RootPose reached;       // in the target's frame, once emitted
    SteeringCorrection correction;
    double missed_metres = 0;  // what the end could not be moved (no free row left)
    int sampling_rows = 0, free_rows = 0;
    bool done = false;
  };
  static constexpr int kHeldRows = 20;  // 1 s at 20 fps
  std::pair<int, torch::Tensor> release_to(int end);
  ArrivalGoal goal_in_body_frame(const Target& t) const;
  void steer_clip(int from, torch::Tensor rows) const;

  std::vector<Target> targets_;
  const std::vector<TakeClip>& clips_;
  torch::Tensor mean_, std_;   // columns 0–2, CPU double
  RootChannels history_;       // emitted rows' root channels, de-normalised
  torch::Tensor held_;         // rows [released_, history_.rows()) as emitted (normalised), not yet released
  int released_ = 0;
  int passes_ = 1;
};

}  // namespace ft
