// Root path integration and arrival steering on the features' root channels (root_path.h).
#include "freetalker/motion/root_path.h"

#include <cmath>

#include "freetalker/base/error.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/motion/rotations.h"

namespace ft {
namespace {

using L = FeatureLayout;

// Share of the mean speed every free row gets on top of its own, so a path that stands still can still
// be moved, and a walking one is moved mostly where it walks.
constexpr double kSpeedFloor = 0.25;

double wrap(double angle) {
  angle = std::remainder(angle, 2 * M_PI);  // [−π, π]
  return angle <= -M_PI ? angle + 2 * M_PI : angle;
}

Vec3 turned(double heading, double x, double z) { return quat_about_y(heading) * Vec3(x, 0, z); }

// Below this, a path or a goal has no direction worth turning towards (metres).
constexpr double kAimDistance = 0.3;
// Rows over which the body turns to face its new way (1 s at 20 fps): a turn, not a snap.
constexpr int kAimRows = 20;

// atan2 in the heading convention: R_y(θ)·(0, 0, 1) = (sin θ, 0, cos θ).
double direction(double x, double z) { return std::atan2(x, z); }

// Turns the rest of the walk, from row `fixed` on, towards the goal: the walk keeps its own shape and
// its legs their own direction, instead of being pushed sideways.
void aim(RootChannels& path, int fixed, int last, const RootPose& start, const ArrivalGoal& goal) {
  const RootPose from = integrate_root(path.topRows(fixed + 1), start), end = integrate_root(path, start);
  const double walked = std::hypot(end.x - from.x, end.z - from.z), wanted = std::hypot(goal.x - from.x, goal.z - from.z);
  if (walked < kAimDistance || wanted < kAimDistance) return;
  const double turn = wrap(direction(goal.x - from.x, goal.z - from.z) - direction(end.x - from.x, end.z - from.z));
  const int rows = std::max(1, std::min(kAimRows, (last - fixed) / 3));
  for (int r = fixed; r < fixed + rows; ++r) path(r, 0) += turn / rows;
}

// Per free row r ∈ [fixed, n − 1): its share of a correction, Σ = 1.
Eigen::VectorXd shares(const RootChannels& path, int fixed, int last) {
  Eigen::VectorXd speed(last - fixed);
  for (int r = fixed; r < last; ++r) speed(r - fixed) = std::hypot(path(r, 1), path(r, 2));
  const double mean = speed.mean();
  Eigen::VectorXd w = speed.array() + (mean > 0 ? kSpeedFloor * mean : 1.0);
  return w / w.sum();
}

}  // namespace

RootChannels root_channels(const Eigen::Ref<const MatrixF>& features) {
  if (features.cols() < L::kRootHeight) throw Error("root_channels: feature rows need at least 3 columns");
  RootChannels path(features.rows(), 3);
  path.col(0) = features.col(L::kRootYawVelocity).cast<double>();
  path.col(1) = features.col(L::kRootVelocity).cast<double>();
  path.col(2) = features.col(L::kRootVelocity + 1).cast<double>();
  return path;
}

RootPose integrate_root(const RootChannels& path, const RootPose& start) {
  RootPose pose = start;
  for (Eigen::Index t = 1; t < path.rows(); ++t) {
    pose.heading += path(t - 1, 0);
    const Vec3 step = turned(pose.heading, path(t - 1, 1), path(t - 1, 2));
    pose.x += step.x();
    pose.z += step.z();
  }
  return pose;
}

SteeringCorrection steer_root(RootChannels& path, int fixed, const RootPose& start, const ArrivalGoal& goal) {
  const int last = int(path.rows()) - 1;
  if (fixed < 0 || fixed >= last)
    throw Error("steer_root: no free row to steer (rows " + std::to_string(fixed) + "–" + std::to_string(last - 1) +
                " of a " + std::to_string(path.rows()) + "-row path)");
  const Eigen::VectorXd share = shares(path, fixed, last);
  const RootPose original = integrate_root(path, start);
  aim(path, fixed, last, start, goal);
  SteeringCorrection change;
  if (goal.heading) {
    const double missing = wrap(*goal.heading - integrate_root(path, start).heading);
    for (int r = fixed; r < last; ++r) path(r, 0) += missing * share(r - fixed);
  }
  change.radians = std::abs(wrap(integrate_root(path, start).heading - original.heading));
  // Adding R(heading_{r+1})⁻¹·m·share to row r's velocity moves the end by m·share: the headings do not
  // depend on the velocities, so one pass is exact.
  const RootPose reached = integrate_root(path, start);
  const Vec3 missing(goal.x - reached.x, 0, goal.z - reached.z);
  double heading = start.heading;
  for (int r = 0; r < last; ++r) {
    heading += path(r, 0);
    if (r < fixed) continue;
    const Vec3 local = quat_about_y(heading).inverse() * (missing * share(r - fixed));
    path(r, 1) += local.x();
    path(r, 2) += local.z();
  }
  change.metres = std::hypot(goal.x - original.x, goal.z - original.z);
  return change;
}

RootPose compose(const RootPose& frame, const RootPose& local) {
  const Vec3 offset = turned(frame.heading, local.x, local.z);
  return {frame.heading + local.heading, frame.x + offset.x(), frame.z + offset.z()};
}

RootPose relative_to(const RootPose& frame, const RootPose& outer) {
  const Vec3 offset = turned(-frame.heading, outer.x - frame.x, outer.z - frame.z);
  return {outer.heading - frame.heading, offset.x(), offset.z()};
}

}  // namespace ft
