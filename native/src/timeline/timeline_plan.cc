// Planning a timeline into DoubleTake's chain of clips (DESIGN §9, docs/TIMELINE.md "Planning").
//
// Work happens on "units": contiguous stretches of the unfolded 20 fps timeline, each owned by one
// segment or one gap, whose new frames are then split into clips. Every step keeps the units covering
// [0, total) in timeline order; the steps only move boundaries or merge neighbours, so the chain formula
// and the total hold by construction and the rest is about where the boundaries go:
//   1. regions straight from the timeline (round(t · fps) boundaries);
//   2. gaps too short for a clip join the previous segment (else the next);
//   3. short segments borrow context, centred on the segment, from neighbours that can spare it; when
//      the neighbours cannot, the segment takes a neighbouring gap whole, else merges with its shorter
//      neighbouring segment (with a note) and tries again — a clip always overlaps its own segment;
//   4. split each unit into nearly equal clips of at most max_frames rows.
#include "freetalker/timeline/timeline_plan.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "freetalker/base/error.h"
#include "freetalker/timeline/segment_label.h"

namespace ft {
namespace {

struct Unit {
  int first = 0, end = 0;  // new frames [first, end)
  int segment = -1;        // index into Timeline::segments, −1 = gap
  bool padded = false;
  int length() const { return end - first; }
};

// "1.0", "1.25", "3.5": seconds to two decimals at most, always with a decimal point.
std::string secs(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.2f", value);
  std::string text = buffer;
  while (text.size() > 1 && text.back() == '0' && text[text.size() - 2] != '.') text.pop_back();
  return text;
}

class Planner {
 public:
  Planner(const Timeline& timeline, TimelinePlan& plan)
      : t_(timeline), c_(plan.config), plan_(plan), fps_(plan.config.model_fps) {}

  void run() {
    build_regions();
    if (plan_.total_frames < c_.min_frames()) return whole_timeline_clip();
    merge_short_gaps();
    for (std::size_t j = 0; j < units_.size(); ++j)
      while (units_[j].segment >= 0 && units_[j].length() < need(units_[j]) && !pad(j)) absorb_neighbour(j);
    split_into_clips();
  }

 private:
  const Timeline& t_;
  const PlanConfig& c_;
  TimelinePlan& plan_;
  const double fps_;
  std::vector<Unit> units_;
  std::vector<std::pair<int, int>> frames_;  // per segment: its own frames [f0, f1)

  std::string name(int segment) const { return segment_label(t_.segments[segment].index); }
  std::string seconds_of(int segment) const { return secs(t_.segments[segment].duration()); }
  std::string range(int first, int end) const { return secs(first / fps_) + "-" + secs(end / fps_) + " s"; }
  // The unit starting at frame 0 becomes the first clip, which has no handshake to share.
  int need(const Unit& u) const { return c_.min_new_frames(u.first == 0); }
  int total_need() const {
    int sum = 0;
    for (const Unit& u : units_) sum += need(u);
    return sum;
  }

  void build_regions() {
    const int total = plan_.total_frames;
    plan_.frame_segment.assign(static_cast<std::size_t>(total), -1);
    int cursor = 0;
    for (std::size_t i = 0; i < t_.segments.size(); ++i) {
      const auto& segment = t_.segments[i];
      const int f0 = static_cast<int>(std::min<long long>(std::llround(segment.start * fps_), total));
      const int f1 = static_cast<int>(std::min<long long>(std::llround(segment.end * fps_), total));
      frames_.emplace_back(f0, std::max(f0, f1));
      if (f1 <= f0) {
        plan_.notes.push_back(name(static_cast<int>(i)) + " (" + seconds_of(static_cast<int>(i)) +
                              " s) is shorter than one " + std::to_string(c_.model_fps) + " fps frame: skipped");
        continue;
      }
      std::fill(plan_.frame_segment.begin() + f0, plan_.frame_segment.begin() + f1, static_cast<int>(i));
      if (f0 > cursor) units_.push_back({cursor, f0, -1});
      units_.push_back({f0, f1, static_cast<int>(i)});
      cursor = f1;
    }
    if (cursor < total) units_.push_back({cursor, total, -1});
  }

  // Too short for DoubleTake's second take: one clip of everything, conditioned by the longest segment.
  void whole_timeline_clip() {
    PlannedClip clip;
    clip.length = plan_.total_frames;
    int longest = 0;
    for (const Unit& u : units_) {
      if (u.segment >= 0 && u.length() > longest) {
        longest = u.length();
        clip.segment = u.segment;
      }
    }
    clip.padded = clip.segment >= 0 && longest < clip.length;
    std::string note = "the whole timeline (" + secs(clip.length / fps_) + " s) is shorter than the " +
                       secs(c_.min_frames() / fps_) + " s minimum clip: generated as one clip";
    plan_.notes.push_back(note + (clip.segment >= 0 ? " conditioned by " + name(clip.segment) : " without conditioning"));
    for (const Unit& u : units_)
      if (u.segment >= 0 && u.segment != clip.segment)
        plan_.notes.push_back(name(u.segment) + " (" + seconds_of(u.segment) + " s) merged into " +
                              name(clip.segment) + ": its text and seed are not used (its audio is)");
    plan_.clips.push_back(clip);
  }

  void merge_into(std::size_t j, std::size_t into) {
    units_[into].first = std::min(units_[into].first, units_[j].first);
    units_[into].end = std::max(units_[into].end, units_[j].end);
    units_.erase(units_.begin() + static_cast<std::ptrdiff_t>(j));
  }

  void merge_short_gaps() {
    for (std::size_t j = 0; j < units_.size();) {
      const Unit u = units_[j];
      if (u.segment >= 0 || u.length() >= need(u) || units_.size() < 2) {
        ++j;
        continue;
      }
      const std::size_t into = j > 0 ? j - 1 : j + 1;
      plan_.notes.push_back("gap " + range(u.first, u.end) + " merged into " + name(units_[into].segment));
      merge_into(j, into);  // the next unit to look at now sits at j
    }
  }

  // Gives the short segment at j the frames it lacks, split so that its clip's rows (which include the h
  // rows shared with the previous clip) hold about as much context before the segment as after it.
  // Neighbours lend only what they can spare above their own minimum, and padded units lend nothing, so
  // every unit keeps overlapping its own segment. Returns false (changing nothing) when they cannot.
  bool pad(std::size_t j) {
    const int missing = need(units_[j]) - units_[j].length();
    const bool has_prev = j > 0, has_next = j + 1 < units_.size();
    const auto spare = [&](bool exists, std::size_t k) {
      return exists && !units_[k].padded ? std::max(0, units_[k].length() - need(units_[k])) : 0;
    };
    const int spare_before = spare(has_prev, j - 1), spare_after = spare(has_next, j + 1);
    const int want_before = !has_prev ? 0 : !has_next ? missing : std::clamp((missing - c_.handshake) / 2, 0, missing);
    int before = std::min(want_before, spare_before);
    const int after = std::min(missing - before, spare_after);
    before = std::min(missing - after, spare_before);
    if (before + after < missing) return false;
    units_[j].padded = true;
    units_[j].first -= before;
    units_[j].end += after;
    if (has_next) units_[j + 1].first += after;
    if (has_prev) units_[j - 1].end -= before;
    return true;
  }

  // When a short segment's neighbours cannot lend enough: it takes a neighbouring gap whole (gaps
  // first), else it and its shorter neighbouring segment become one unit, conditioned by whichever of
  // the two segments has more frames of its own. Both steps shrink the list, so padding always ends.
  void absorb_neighbour(std::size_t& j) {
    const bool has_prev = j > 0, has_next = j + 1 < units_.size();
    if ((has_prev && units_[j - 1].segment < 0) || (has_next && units_[j + 1].segment < 0)) {
      units_[j].padded = true;
      if (has_prev && units_[j - 1].segment < 0) {
        merge_into(j - 1, j);
        --j;
      } else {
        merge_into(j + 1, j);
      }
      return;
    }
    const std::size_t other =
        !has_next || (has_prev && units_[j - 1].length() <= units_[j + 1].length()) ? j - 1 : j + 1;
    const auto own = [&](std::size_t k) { return frames_[units_[k].segment].second - frames_[units_[k].segment].first; };
    const std::size_t keep = own(other) > own(j) || (own(other) == own(j) && other < j) ? other : j;
    const std::size_t lose = keep == j ? other : j;
    plan_.notes.push_back(name(units_[lose].segment) + " (" + seconds_of(units_[lose].segment) +
                          " s) has no room for a clip of its own (too many short segments close together): "
                          "merged into " + name(units_[keep].segment) + ", whose text and seed it uses");
    units_[keep].padded = false;
    merge_into(lose, keep);
    j = std::min(j, other);
  }

  void split_into_clips() {
    const int h = c_.handshake;
    for (const Unit& u : units_) {
      const bool first = u.first == 0;
      // m clips hold at most max_frames rows each; all but the timeline's first share h rows.
      const int capacity = c_.max_frames - h;
      const int m = std::max(1, (u.length() - (first ? h : 0) + capacity - 1) / capacity);
      const int rows = u.length() + (m - (first ? 1 : 0)) * h;
      const std::size_t clip_first = plan_.clips.size();
      for (int k = 0; k < m; ++k) {
        PlannedClip clip;
        clip.start = plan_.clips.empty() ? 0 : plan_.clips.back().end() - h;
        clip.length = rows / m + (k < rows % m ? 1 : 0);
        clip.segment = u.segment;
        clip.padded = u.padded;
        plan_.clips.push_back(clip);
      }
      if (u.padded) note_padding(u.segment, plan_.clips[clip_first].start, plan_.clips.back().end());
    }
    if (plan_.clips.back().end() != plan_.total_frames)
      throw Error(t_.source + ": internal error: planned clips end at frame " + std::to_string(plan_.clips.back().end()) +
                  ", not " + std::to_string(plan_.total_frames));
  }

  void note_padding(int segment, int clip_start, int clip_end) {
    const int before = frames_[segment].first - clip_start, after = clip_end - frames_[segment].second;
    std::string note = name(segment) + " (" + seconds_of(segment) + " s) is shorter than the " +
                       secs(c_.min_frames() / fps_) + " s minimum clip: generated ";
    if (before < 0 || after < 0)
      note += "in the clip at " + range(clip_start, clip_end);
    else if (before == after)
      note += "with " + secs(before / fps_) + " s of context on each side";
    else
      note += "with " + secs(before / fps_) + " s of context before and " + secs(after / fps_) + " s after";
    plan_.notes.push_back(note);
  }
};

}  // namespace

void PlanConfig::validate() const {
  const auto bad = [](const std::string& why) { throw Error("plan config: " + why); };
  if (model_fps < 1 || model_fps > 1000) bad("model_fps must lie in [1, 1000], got " + std::to_string(model_fps));
  if (handshake < 1 || handshake > 10000) bad("handshake must lie in [1, 10000], got " + std::to_string(handshake));
  if (blend < 0 || blend > 10000) bad("blend must lie in [0, 10000], got " + std::to_string(blend));
  if (max_frames < 2 * min_frames() - handshake || max_frames > 1000000)
    bad("max_frames = " + std::to_string(max_frames) + " must be at least 2·min_frames − handshake = " +
        std::to_string(2 * min_frames() - handshake) + " (min_frames = 2·handshake + 2·blend + 10 = " +
        std::to_string(min_frames()) + "), so every stretch can be split into clips that keep the minimum");
}

TimelinePlan plan_timeline(const Timeline& timeline, const PlanConfig& config) {
  config.validate();
  const std::string source = timeline.source.empty() ? "timeline" : timeline.source;
  if (timeline.segments.empty()) throw Error(source + ": the timeline has no segments");
  for (std::size_t i = 0; i < timeline.segments.size(); ++i) {
    const TimelineSegment& s = timeline.segments[i];
    const std::string where = source + ": " + segment_label(s.index) + ": ";
    if (!std::isfinite(s.start) || !std::isfinite(s.end) || s.start < 0 || !(s.end > s.start) ||
        s.end > kMaxTimelineSeconds)
      throw Error(where + "[" + secs(s.start) + ", " + secs(s.end) + ") is not a valid time range");
    if (i > 0 && s.start < timeline.segments[i - 1].end)
      throw Error(where + "starts before " + segment_label(timeline.segments[i - 1].index) +
                  " ends (segments must be sorted by start and must not overlap)");
  }
  TimelinePlan plan;
  plan.config = config;
  plan.total_frames = static_cast<int>(std::llround(timeline.duration() * config.model_fps));
  if (plan.total_frames < 1)
    throw Error(source + ": the timeline lasts " + std::to_string(timeline.duration()) + " s, less than one " +
                std::to_string(config.model_fps) + " fps frame");
  Planner(timeline, plan).run();
  return plan;
}

}  // namespace ft
