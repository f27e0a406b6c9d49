// key_constraint(): the timeline's pose keys as a per-channel keep constraint and root waypoints.
#include "pose_keys.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "freetalker/base/error.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/motion/rotations.h"
#include "freetalker/motion/skeleton.h"
#include "freetalker/timeline/segment_label.h"

namespace ft {
namespace {

using L = FeatureLayout;

// How strongly the keyed rotations hold the x̂0 while sampling, relative to the falloff (the emitted
// rows get the whole falloff by slerp). At 0, 0.5 and 1 the elbow of a 1.7-rad key eased over 0.5 s
// peaked at 0.202, 0.217 and 0.267 rad a frame (a cosine ease: 0.180): a half share lets the model
// lean towards the pose without snapping to it.
constexpr double kRotationSamplingShare = 0.5;
// The pelvis's children (left hip, right hip, spine1): their ric gives the pelvis its tilt.
bool pelvis_child_ric(int column) { return column >= FeatureLayout::kRic && column < FeatureLayout::kRic + 9; }

std::string key_name(const PoseKey& key) { return "key " + std::to_string(key.index + 1); }

// The key's values of the channels it fixes, as (column, value) pairs in the model's (de-normalised) units.
struct KeyedChannels {
  std::vector<std::pair<int, double>> values;
  std::optional<double> heading;  // radians, when the pelvis is keyed
  void put(int column, double value) { values.emplace_back(column, value); }
  void put3(int column, const Vec3& v) { put(column, v.x()), put(column + 1, v.y()), put(column + 2, v.z()); }
};

// Heading of an orientation: where it turns +Z, about +Y.
double yaw_of(const Quat& q) {
  const Vec3 forward = q * Vec3(0, 0, 1);
  return std::atan2(forward.x(), forward.z());
}

KeyedChannels keyed_channels(const PoseKey& key, const Skeleton& skeleton) {
  KeyedChannels out;
  std::vector<std::optional<Quat>> local(size_t(L::kJoints));
  for (size_t i = 0; i < key.joints.size(); ++i) local[size_t(key.joints[i])] = key.rotations[i];
  for (int j = 1; j < L::kJoints; ++j)
    if (local[size_t(j)]) {
      const Vec6 six = rot6d_from_matrix(local[size_t(j)]->toRotationMatrix());
      for (int c = 0; c < 6; ++c) out.put(L::kRotations + 6 * (j - 1) + c, six(c));
    }
  if (!key.translation) return out;
  const Vec3 root = *key.translation + skeleton.rest_position(0);
  out.put(L::kRootHeight, root.y());
  if (!local[0]) return out;
  // Forward kinematics of every joint whose chain up to the pelvis is keyed: its ric (position from the
  // pelvis's ground point, in the heading frame).
  const double heading = yaw_of(*local[0]);
  out.heading = heading;
  const Quat to_heading = quat_about_y(-heading);
  std::vector<std::optional<Quat>> global(size_t(L::kJoints));
  std::vector<Vec3> position(size_t(L::kJoints));
  global[0] = local[0];
  position[0] = root;
  for (int j = 1; j < L::kJoints; ++j) {
    const int p = skeleton.parents[size_t(j)];
    if (!global[size_t(p)]) continue;
    position[size_t(j)] = position[size_t(p)] + *global[size_t(p)] * skeleton.offset(j);
    out.put3(L::kRic + 3 * (j - 1), to_heading * (position[size_t(j)] - Vec3(root.x(), 0, root.z())));
    if (local[size_t(j)]) global[size_t(j)] = *global[size_t(p)] * *local[size_t(j)];
  }
  return out;
}

// Weight of row r for a key kept fully on rows [r0, r1] and eased over `ease` rows on either side: a
// raised cosine, so the pull towards the pose (and its speed) starts and ends smoothly.
double weight(int r, int r0, int r1, int ease) {
  const int d = r < r0 ? r0 - r : r > r1 ? r - r1 : 0;
  return d > ease ? 0.0 : 0.5 * (1 + std::cos(M_PI * d / (ease + 1)));
}

// The clip the waypoint is steered in: the one that emits `row` (clip c > 0 emits from its row h on, the
// rows before are the previous clip's handshake).
int clip_holding(const std::vector<TakeClip>& clips, int row, int h) {
  int found = 0;
  for (int c = 0; c < int(clips.size()); ++c)
    if (clips[size_t(c)].start + (c > 0 ? h : 0) <= row && row < clips[size_t(c)].start + clips[size_t(c)].length) found = c;
  return found;
}

// A keyed root on a row a marked segment steers (its rows up to its arrival) would move that arrival.
void refuse_root_inside_marks(const Timeline& timeline, const PoseKey& key, int r0, const std::function<int(double)>& model_row) {
  if (!key.translation) return;
  for (const TimelineSegment& seg : timeline.segments)
    if (seg.arrive && model_row(seg.start) <= r0 && r0 <= model_row(seg.end) - 1)
      throw Error(timeline.source + ": " + key_name(key) + ": keys the root at " + seconds_label(key.seconds) + " s, inside " +
                  segment_label(seg.index) + ", which has a mark ('arrive'): the root cannot follow both; drop the key's "
                  "translation or the mark");
}

}  // namespace

void ease_key_rotations(const KeyConstraint& keys, int from, torch::Tensor rows, const torch::Tensor& mean,
                        const torch::Tensor& std) {
  const int n = int(rows.size(0));
  for (const EasedKey& key : keys.eased) {
    const int lo = std::max(from, key.r0 - key.ease), hi = std::min(from + n - 1, key.r1 + key.ease);
    if (lo > hi) continue;
    // Columns kRic … kVelocities: the ric positions and the 6D rotations, de-normalised.
    const int count = hi - lo + 1, first = L::kRic, width = L::kVelocities - L::kRic;
    torch::Tensor span = rows.narrow(0, lo - from, count).narrow(1, first, width);
    const torch::Tensor mu = mean.narrow(0, first, width).to(torch::kCPU, torch::kDouble);
    const torch::Tensor sigma = std.narrow(0, first, width).to(torch::kCPU, torch::kDouble);
    torch::Tensor values = (span.to(torch::kCPU, torch::kDouble) * sigma + mu).contiguous();
    double* v = values.data_ptr<double>();
    for (int r = lo; r <= hi; ++r) {
      const double w = weight(r, key.r0, key.r1, key.ease);
      for (const auto& [column, value] : key.positions) {
        double& x = v[(r - lo) * width + column - first];
        x = (1 - w) * x + w * value;
      }
      for (size_t i = 0; i < key.joints.size(); ++i) {
        double* six = v + (r - lo) * width + L::kRotations - first + 6 * (key.joints[i] - 1);
        const Vec6 predicted = Eigen::Map<const Vec6>(six);
        Quat q;
        try {
          q = Quat(matrix_from_rot6d(predicted));
        } catch (const Error&) {  // a degenerate early x̂0: take the key
          q = key.rotations[i];
        }
        const Vec6 eased = rot6d_from_matrix(q.slerp(w, key.rotations[i]).toRotationMatrix());
        Eigen::Map<Vec6> written(six);
        written = eased;
      }
    }
    span.copy_(((values - mu) / sigma).to(span.options()));
  }
}

KeyConstraint key_constraint(const Timeline& timeline, const TimelinePlan& plan, const std::vector<TakeClip>& clips,
                             const torch::Tensor& mean, const torch::Tensor& std) {
  KeyConstraint out;
  if (timeline.keys.empty()) return out;
  const Skeleton skeleton = Skeleton::smplx_neutral();
  const int total = plan.total_frames, h = plan.config.handshake;
  Matrix target = Matrix::Zero(total, L::kDim), mask = Matrix::Zero(total, L::kDim);
  const torch::Tensor mu = mean.to(torch::kCPU, torch::kDouble).contiguous(), sigma = std.to(torch::kCPU, torch::kDouble).contiguous();
  const double *m = mu.data_ptr<double>(), *sd = sigma.data_ptr<double>();
  const auto model_row = [&](double seconds) { return std::clamp(int(std::lround(seconds * plan.config.model_fps)), 0, total); };
  int previous_waypoint = 0;
  for (const PoseKey& key : timeline.keys) {
    const double u = key.seconds * plan.config.model_fps;
    const int r0 = std::clamp(int(std::floor(u + 1e-9)), 0, total - 1), r1 = std::clamp(int(std::ceil(u - 1e-9)), 0, total - 1);
    refuse_root_inside_marks(timeline, key, r0, model_row);
    const KeyedChannels channels = keyed_channels(key, skeleton);
    const int ease = std::max(1, int(std::lround(key.ease * plan.config.model_fps)));
    EasedKey eased{r0, r1, ease, {}, {}, {}};
    for (size_t i = 0; i < key.joints.size(); ++i)
      if (key.joints[i] > 0) eased.joints.push_back(key.joints[i]), eased.rotations.push_back(key.rotations[i]);
    for (const auto& [column, value] : channels.values)
      if (column >= L::kRic && column < L::kRotations && !pelvis_child_ric(column)) eased.positions.emplace_back(column, value);
    if (!eased.joints.empty() || !eased.positions.empty()) out.eased.push_back(eased);
    for (int r = std::max(0, r0 - ease); r <= std::min(total - 1, r1 + ease); ++r) {
      const double falloff = weight(r, r0, r1, ease);
      for (const auto& [column, value] : channels.values) {
        const bool rotation = column >= L::kRotations && column < L::kVelocities;
        const bool position = column >= L::kRic && column < L::kRotations && !pelvis_child_ric(column);
        if (position) continue;  // blended on the emitted rows (ease_key_rotations)
        const double w = rotation ? kRotationSamplingShare * falloff : falloff;
        if (w <= 0) continue;
        if (w > mask(r, column)) {  // the nearer key wins where two keys' falloffs meet
          mask(r, column) = w;
          target(r, column) = (value - m[column]) / sd[column];
        }
      }
    }
    // The ground position and heading at row 0 are the talk frame's origin by definition: a key there
    // keeps only its height, rotations and ric.
    const bool waypoint = key.translation && r0 >= 2;
    if (waypoint) {
      const Vec3 root = *key.translation + skeleton.rest_position(0);
      const int c = clip_holding(clips, r0, h);
      int from = std::max(previous_waypoint, clips[size_t(c)].start);
      for (const TimelineSegment& seg : timeline.segments)  // never into a marked segment's own steered rows
        if (seg.arrive && model_row(seg.end) - 1 <= r0) from = std::max(from, model_row(seg.end) - 1);
      out.waypoints.push_back({key.index, std::min(from, r0 - 1), r0, root.x(), root.z(), channels.heading});
      previous_waypoint = r0;
    }
    out.report.push_back({{"key", key.index}, {"seconds", key.seconds}, {"model_frames", {r0, r1 + 1}},
                          {"joints", key.joints.size()}, {"channels", channels.values.size()},
                          {"root_waypoint", waypoint}});
  }
  out.target = torch::from_blob(target.data(), {total, L::kDim}, torch::kDouble).to(torch::kFloat);
  out.mask = torch::from_blob(mask.data(), {total, L::kDim}, torch::kDouble).to(torch::kFloat);
  return out;
}

}  // namespace ft
