// ArrivalSteering: root targets steered while sampling and made exact as rows are emitted.
#include "arrival_steering.h"

#include <algorithm>
#include <cmath>

#include "freetalker/base/error.h"
#include "freetalker/timeline/segment_label.h"

namespace ft {
namespace {

constexpr double kDegrees = 180.0 / M_PI;

// The clip with the most rows of [begin, end) among those holding row end − 1.
int steered_clip(const std::vector<TakeClip>& clips, int begin, int end) {
  int best = -1, best_overlap = 0;
  for (int c = 0; c < int(clips.size()); ++c) {
    const int lo = std::max(begin, clips[size_t(c)].start), hi = std::min(end, clips[size_t(c)].start + clips[size_t(c)].length);
    if (clips[size_t(c)].start <= end - 1 && end - 1 < clips[size_t(c)].start + clips[size_t(c)].length && hi - lo > best_overlap)
      best = c, best_overlap = hi - lo;
  }
  return best;
}

RootChannels to_root(const torch::Tensor& normalised_rows, const torch::Tensor& mean, const torch::Tensor& std) {
  const torch::Tensor rows = (normalised_rows.narrow(1, 0, 3).to(torch::kCPU, torch::kDouble) * std + mean).contiguous();
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(rows.data_ptr<double>(), rows.size(0), 3);
}

// Writes `path` (de-normalised) into the root columns of the normalised `rows` view, in place.
void put_root(torch::Tensor rows, const RootChannels& path, const torch::Tensor& mean, const torch::Tensor& std) {
  const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> row_major = path;
  const torch::Tensor values = torch::from_blob(const_cast<double*>(row_major.data()), {row_major.rows(), 3}, torch::kDouble);
  rows.narrow(1, 0, 3).copy_(((values - mean) / std).to(rows.options()));
}

nlohmann::json pair(double x, double z) { return nlohmann::json::array({x, z}); }

// Rows of the target the first take steers: those in its clip, from the first of them.
template <typename T>
int sampling_rows(const std::vector<TakeClip>& clips, const T& t) {
  if (t.clip < 0) return 0;
  const TakeClip& c = clips[size_t(t.clip)];
  return std::max(0, std::min(t.end, c.start + c.length) - std::max(t.begin, c.start));
}

}  // namespace

ArrivalSteering::ArrivalSteering(const Timeline& timeline, const TimelinePlan& plan, const std::vector<TakeClip>& clips,
                                 const torch::Tensor& mean, const torch::Tensor& std, const std::vector<RootWaypoint>& waypoints)
    : clips_(clips),
      mean_(mean.narrow(0, 0, 3).to(torch::kCPU, torch::kDouble)),
      std_(std.narrow(0, 0, 3).to(torch::kCPU, torch::kDouble)),
      history_(0, 3) {
  const auto row = [&](double seconds) {
    return std::clamp(int(std::lround(seconds * plan.config.model_fps)), 0, plan.total_frames);
  };
  for (const TimelineSegment& s : timeline.segments) {
    if (!s.arrive) continue;
    Target t;
    t.segment = s.index;
    t.begin = row(s.start);
    t.end = row(s.end);
    t.asked = *s.arrive;
    if (t.end - t.begin < 2)
      throw Error(timeline.source + ": " + segment_label(s.index) + ": 'arrive' needs a segment of at least 0.1 s (2 model frames), got " +
                  seconds_label(s.duration()) + " s");
    t.clip = steered_clip(clips, t.begin, t.end);
    t.sampling_rows = sampling_rows(clips, t);
    t.start_known = !t.asked.in_talk_frame;
    targets_.push_back(t);
  }
  for (const RootWaypoint& w : waypoints) {
    Target t;
    t.key = w.key;
    t.begin = w.from;
    t.end = w.row + 1;
    t.asked.x = w.x;
    t.asked.z = w.z;
    t.asked.in_talk_frame = true;
    if (w.heading) t.asked.facing_degrees = *w.heading * kDegrees;
    t.clip = steered_clip(clips, t.begin, t.end);
    t.sampling_rows = sampling_rows(clips, t);
    t.start_known = t.begin == 0;  // the talk frame's origin
    targets_.push_back(t);
  }
  // Emitted rows settle targets in the order they end (a later one never moves an earlier one's rows).
  std::stable_sort(targets_.begin(), targets_.end(), [](const Target& a, const Target& b) { return a.end < b.end; });
}

bool ArrivalSteering::needs_first_pass() const {
  return std::any_of(targets_.begin(), targets_.end(), [](const Target& t) { return !t.start_known; });
}

ArrivalGoal ArrivalSteering::goal_in_body_frame(const Target& t) const {
  const std::optional<double> heading =
      t.asked.facing_degrees ? std::optional<double>(*t.asked.facing_degrees / kDegrees) : std::nullopt;
  if (!t.asked.in_talk_frame) return {t.asked.x, t.asked.z, heading};
  const RootPose local = relative_to(t.start, {heading.value_or(0.0), t.asked.x, t.asked.z});
  return {local.x, local.z, heading ? std::optional<double>(local.heading) : std::nullopt};
}

std::function<void(int, torch::Tensor)> ArrivalSteering::hook() const {
  if (!active()) return {};
  return [this](int from, torch::Tensor rows) { steer_clip(from, rows); };
}

// The segment's rows in this clip, steered from the first of them as if the segment started there (rows
// of it in the clip before are few; the exact correction at emission covers them).
void ArrivalSteering::steer_clip(int from, torch::Tensor rows) const {
  for (const Target& t : targets_) {
    if (t.clip < 0 || !t.start_known || clips_[size_t(t.clip)].start != from) continue;
    const int a = std::max(t.begin, from) - from, n = t.end - from - a;
    if (n < 2) continue;
    torch::Tensor span = rows.narrow(0, a, n);
    RootChannels path = to_root(span, mean_, std_);
    steer_root(path, 0, {}, goal_in_body_frame(t));
    put_root(span, path, mean_, std_);
  }
}

std::pair<int, torch::Tensor> ArrivalSteering::finish_rows(int from, const torch::Tensor& rows) {
  if (!active()) return {from, rows};
  if (from != history_.rows())
    throw Error("ArrivalSteering: rows emitted out of order (got row " + std::to_string(from) + ", expected " +
                std::to_string(history_.rows()) + ")");
  const int n = int(rows.size(0));
  history_.conservativeResize(from + n, 3);
  history_.middleRows(from, n) = to_root(rows, mean_, std_);
  held_ = held_.defined() ? torch::cat({held_, rows}) : rows.clone();
  for (Target& t : targets_) {
    if (t.done || t.end - 1 >= from + n) continue;
    t.done = true;
    RootChannels path = history_.middleRows(t.begin, t.end - t.begin);
    const int fixed = std::max(0, released_ - t.begin);  // rows before released_ are decoded already
    const RootPose actual_start = integrate_root(history_.topRows(t.begin + 1));
    if (t.asked.in_talk_frame) t.start = actual_start;
    const RootPose start = t.asked.in_talk_frame ? actual_start : RootPose{};
    ArrivalGoal goal{t.asked.x, t.asked.z, std::nullopt};
    if (t.asked.facing_degrees) goal.heading = *t.asked.facing_degrees / kDegrees;
    t.free_rows = std::max(0, int(path.rows()) - 1 - fixed);
    if (t.free_rows > 0) {
      t.correction = steer_root(path, fixed, start, goal);
      history_.middleRows(t.begin, path.rows()) = path;
    }
    t.reached = integrate_root(path, start);
    t.missed_metres = std::hypot(goal.x - t.reached.x, goal.z - t.reached.z);
  }
  // Hold the last kHeldRows back: a target ending early in the next rows still has them to move.
  const int release = std::max(released_, from + n - kHeldRows);
  return release_to(release);
}

std::pair<int, torch::Tensor> ArrivalSteering::flush() {
  if (!active()) return {int(history_.rows()), torch::Tensor()};
  return release_to(int(history_.rows()));
}

std::pair<int, torch::Tensor> ArrivalSteering::release_to(int end) {
  const int from = released_, count = end - released_;
  if (count <= 0) return {from, torch::Tensor()};
  torch::Tensor out = held_.narrow(0, 0, count).clone();
  put_root(out, history_.middleRows(from, count), mean_, std_);
  held_ = held_.narrow(0, count, held_.size(0) - count);
  released_ = end;
  return {from, out};
}

void ArrivalSteering::learn_start_poses() {
  for (Target& t : targets_) {
    t.start_known = true;
    t.done = false;
    t.correction = {};
    t.reached = {};
  }
  history_.resize(0, 3);
  held_ = torch::Tensor();
  released_ = 0;
  passes_ = 2;
}

nlohmann::json ArrivalSteering::report() const {
  nlohmann::json out = nlohmann::json::array();
  for (const Target& t : targets_) {
    nlohmann::json entry = {{t.key >= 0 ? "key" : "segment", t.key >= 0 ? t.key : t.segment},
                            {"arrive", pair(t.asked.x, t.asked.z)},
                            {"arrive_in", t.asked.in_talk_frame ? "talk" : "segment"},
                            {"model_frames", {t.begin, t.end}},
                            {"reached", pair(t.reached.x, t.reached.z)},
                            {"reached_facing", t.reached.heading * kDegrees},
                            {"correction_m", t.correction.metres},
                            {"correction_degrees", t.correction.radians * kDegrees},
                            {"missed_m", t.missed_metres},
                            {"rows_steered_while_sampling", t.sampling_rows},
                            {"rows_corrected_at_the_end", t.free_rows},
                            {"passes", passes_}};
    if (t.asked.facing_degrees) entry["arrive_facing"] = *t.asked.facing_degrees;
    out.push_back(entry);
  }
  return out;
}

}  // namespace ft
