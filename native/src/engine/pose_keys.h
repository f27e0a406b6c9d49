// Keys as constraints (issue 19 §3; internal to the engine): the timeline's "keys" (timeline.h) as
// DoubleTake's per-channel keep constraint and as root waypoints for ArrivalSteering.
//
//   KeyConstraint keys = key_constraint(timeline, plan, clips, mean, std);
//   io.keep_target = keys.target;  io.keep_mask = keys.mask;          // [total, 659] each
//   ArrivalSteering steering(timeline, plan, clips, mean, std, keys.waypoints);
//
// A key at time s lands on model row u = s · 20; its channels are kept at rows ⌊u⌋ and ⌈u⌉ (so the
// output frame between them is the key exactly) with weight 1, and over the key's "ease" (0.5 s by
// default) on either side with a raised-cosine falloff towards the same values, so the motion eases
// into and out of the pose instead of jumping to it (a key 1.3 rad from the model's own pose at 4 rows
// of falloff moved the elbow 0.38 rad a frame at 30 fps; the model itself does not carry the
// constraint to the rows beside it). Per key: the keyed joints' 6D rotations; with "translation" the root height and a
// waypoint for the ground position; with "pelvis" (which needs the translation) the heading as well
// (the waypoint's) and the ric positions of every joint whose whole chain up to the pelvis is keyed
// (the pelvis's tilt comes from its children's ric, motion_features.h).
#pragma once

#include <nlohmann/json.hpp>
#include <torch/torch.h>
#include <vector>

#include "freetalker/engine/double_take.h"
#include "freetalker/timeline/timeline.h"
#include "freetalker/timeline/timeline_plan.h"

namespace ft {

// The root at a key, for ArrivalSteering: talk frame, reached at row `row`, steered from row `from`.
struct RootWaypoint {
  int key = 0;            // JSON position in "keys"
  int from = 0, row = 0;  // model rows
  double x = 0, z = 0;
  std::optional<double> heading;  // radians
};

// A key's joint rotations, eased in rotation space while sampling (see ease_key_rotations).
struct EasedKey {
  int r0 = 0, r1 = 0, ease = 0;          // rows kept exactly, and the falloff rows on either side
  std::vector<int> joints;               // 1 … 54 (the pelvis's orientation goes through heading and ric)
  std::vector<Quat> rotations;
  std::vector<std::pair<int, double>> positions;  // ric columns beyond the pelvis's children, blended linearly
};

struct KeyConstraint {
  torch::Tensor target, mask;  // undefined when the timeline has no keys
  std::vector<RootWaypoint> waypoints;
  std::vector<EasedKey> eased;
  nlohmann::json report = nlohmann::json::array();  // per key: time, model rows, joints, channels kept
};

// For DoubleTakeIo::steer: after every first-take step, the keyed joints' rotations of the clip's rows
// [from, from + rows.size(0)) (normalised x̂0, edited in place) are slerped towards each key by the
// falloff weight. Blending 6D vectors linearly instead (the keep mask's way) sweeps through the middle
// of a large turn: a 2-rad elbow key eased over 0.25 s peaked at 0.66 rad a frame at 30 fps, 1.6× a
// cosine ease. Applied to the emitted rows (the final motion), with the ric positions of the keyed
// chains beyond the pelvis's children blended linearly alongside: constraining those while sampling
// made the model turn the arm in jerks to match them (0.27 rad a frame against a 0.20 bell without).
void ease_key_rotations(const KeyConstraint& keys, int from, torch::Tensor rows, const torch::Tensor& mean,
                        const torch::Tensor& std);

// Throws ft::Error naming the key when its root is keyed inside a segment that has an "arrive" mark.
KeyConstraint key_constraint(const Timeline& timeline, const TimelinePlan& plan, const std::vector<TakeClip>& clips,
                             const torch::Tensor& mean, const torch::Tensor& std);

}  // namespace ft
