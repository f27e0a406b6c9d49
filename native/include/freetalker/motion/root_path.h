// The root's path as the 659-d features carry it (motion_features.h: yaw velocity and ground velocity
// per row, integrated by decode_features), and steering it to an arrival target (issue 19 §4).
//
//   ft::RootChannels path = ft::root_channels(features.middleRows(begin, n));  // n × 3: yaw, vx, vz
//   ft::RootPose end = ft::integrate_root(path);          // where row n − 1 stands, from row 0 at the origin
//   ft::ArrivalGoal goal{3.0, 0.5, M_PI / 2};             // x, z (metres), heading (radians) at row n − 1
//   ft::SteeringCorrection c = ft::steer_root(path, 0, {}, goal);   // now integrate_root(path) == goal
//
// decode_features moves the root from row t − 1 to row t by heading += yaw[t − 1], ground +=
// R_y(heading)·(vx[t − 1], 0, vz[t − 1]); so the pose at row n − 1 depends on rows 0 … n − 2. Steering
// first turns the walk towards the goal over its first free second (the body then walks where it
// faces instead of being pushed sideways), then adds to the free rows' yaw the end heading still
// missing, then to their ground velocity (in each row's own heading frame) the distance still missing,
// shared in proportion to how fast each row already moves (plus a floor), so the correction lands
// where the legs are walking, not where they stand.
#pragma once

#include <optional>

#include "freetalker/base/types.h"

namespace ft {

using RootChannels = Eigen::Matrix<double, Eigen::Dynamic, 3>;  // per row: yaw velocity, vx, vz

struct RootPose {
  double heading = 0;  // radians about +Y, 0 = facing +Z
  double x = 0, z = 0; // metres on the ground
};

struct ArrivalGoal {
  double x = 0, z = 0;                 // where row n − 1 should stand, in the frame `start` is given in
  std::optional<double> heading;       // radians; absent = wherever the motion turns
};

struct SteeringCorrection {
  double metres = 0;   // how far the end moved
  double radians = 0;  // how far the end's heading turned
};

// Columns 0–2 of feature rows (de-normalised).
RootChannels root_channels(const Eigen::Ref<const MatrixF>& features);

// The pose at the path's last row, starting from `start` at row 0.
RootPose integrate_root(const RootChannels& path, const RootPose& start = {});

// Changes rows [fixed, n − 1) of `path` so the last row arrives at `goal` from `start` (rows before
// `fixed` stay as they are: already decoded). The heading difference is wrapped to (−π, π]. Throws
// ft::Error when no row is free. Returns the size of the change at the last row.
SteeringCorrection steer_root(RootChannels& path, int fixed, const RootPose& start, const ArrivalGoal& goal);

// A pose given in `frame` (whose origin and heading are `frame` in the outer frame) in the outer frame,
// and back.
RootPose compose(const RootPose& frame, const RootPose& local);
RootPose relative_to(const RootPose& frame, const RootPose& outer);

}  // namespace ft
