// Planning timelines into DoubleTake clip chains (DESIGN §9, docs/TIMELINE.md "Planning").
#include "freetalker/timeline/timeline_plan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>

#include "freetalker/base/error.h"
#include "freetalker/timeline/timeline.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;

constexpr int kH = 20, kMin = 70, kMax = 180;

ft::Timeline timeline_of(const std::vector<std::pair<double, double>>& spans) {
  ft::Timeline t;
  t.source = "test.json";
  for (std::size_t i = 0; i < spans.size(); ++i) {
    ft::TimelineSegment s;
    s.index = static_cast<int>(i);
    s.start = spans[i].first;
    s.end = spans[i].second;
    t.segments.push_back(s);
  }
  return t;
}

std::vector<int> lengths(const ft::TimelinePlan& plan) {
  std::vector<int> out;
  for (const auto& clip : plan.clips) out.push_back(clip.length);
  return out;
}

bool any_note_contains(const ft::TimelinePlan& plan, const std::string& needle) {
  for (const auto& note : plan.notes)
    if (note.find(needle) != std::string::npos) return true;
  return false;
}

std::string all_notes(const ft::TimelinePlan& plan) {
  std::string text;
  for (const auto& note : plan.notes) text += note + "\n";
  return text;
}

// The invariants every plan keeps (timeline_plan.h); returns a description of the first one broken.
std::string broken_invariant(const ft::Timeline& t, const ft::TimelinePlan& plan) {
  const int total = static_cast<int>(std::llround(t.duration() * 20));
  if (plan.total_frames != total) return "total_frames";
  if (plan.frame_segment.size() != static_cast<std::size_t>(total)) return "frame_segment size";
  if (plan.clips.empty() || plan.clips[0].start != 0) return "first clip start";
  for (std::size_t i = 1; i < plan.clips.size(); ++i)
    if (plan.clips[i].start != plan.clips[i - 1].end() - kH) return "chain at clip " + std::to_string(i);
  if (plan.clips.back().end() != total) return "last clip end";
  int sum = 0;
  for (const auto& clip : plan.clips) sum += clip.length;
  if (sum - static_cast<int>(plan.clips.size() - 1) * kH != total) return "unfolded length";
  if (total < kMin) return plan.clips.size() == 1 ? "" : "short timeline gives one clip";
  int last = -1;
  std::vector<int> conditioned(t.segments.size(), 0), own_frames(t.segments.size(), 0);
  for (int f = 0; f < total; ++f)
    if (plan.frame_segment[f] >= 0) ++own_frames[plan.frame_segment[f]];
  for (const auto& clip : plan.clips) {
    if (clip.length < kMin || clip.length > kMax) return "clip length " + std::to_string(clip.length);
    if (clip.segment >= 0) {
      if (clip.segment < last) return "clip order";
      last = clip.segment;
      ++conditioned[clip.segment];
      if (clip.padded && own_frames[clip.segment] >= kMin) return "padded clip of a long segment";
    }
  }
  // Clips stay where their segment is: each overlaps its segment's own frames, a padded one contains them.
  for (const auto& clip : plan.clips) {
    if (clip.segment < 0) continue;
    const auto& seg = t.segments[clip.segment];
    const int f0 = static_cast<int>(std::llround(seg.start * 20)), f1 = static_cast<int>(std::llround(seg.end * 20));
    if (!(clip.start < f1 && clip.end() > f0)) return "clip away from segment " + std::to_string(clip.segment);
    if (clip.padded && !(clip.start <= f0 && clip.end() >= f1)) return "padded clip does not contain its segment";
  }
  // Every segment of >= 1 frame conditions a clip, or a note says which segment it was merged into;
  // a segment long enough for a clip of its own is never merged away.
  for (std::size_t s = 0; s < t.segments.size(); ++s) {
    if (own_frames[s] == 0 || conditioned[s] > 0) continue;
    if (own_frames[s] >= kMin) return "long segment " + std::to_string(s) + " has no clip";
    if (!any_note_contains(plan, "segment " + std::to_string(t.segments[s].index + 1) + " (")) return "silent merge";
  }
  return "";
}

ft::TimelinePlan plan_checked(const ft::Timeline& t) {
  const ft::TimelinePlan plan = ft::plan_timeline(t);
  EXPECT_EQ(broken_invariant(t, plan), "") << all_notes(plan);
  return plan;
}

TEST(TimelinePlan, InvariantsHoldOverRandomTimelines) {
  std::mt19937_64 rng(20240605);
  const auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  int padded = 0, merged_gaps = 0, crowded = 0, short_ones = 0;
  for (int trial = 0; trial < 5000; ++trial) {
    ft::Timeline t;
    t.source = "random.json";
    const int count = 1 + static_cast<int>(rng() % 12);
    double at = rng() % 3 == 0 ? uniform(0, 5) : 0.0;
    for (int i = 0; i < count; ++i) {
      const int kind = static_cast<int>(rng() % 10);
      const double length = kind < 3 ? uniform(0.01, 1.5) : kind < 8 ? uniform(1.5, 9) : uniform(9, 70);
      ft::TimelineSegment s;
      s.index = i;
      s.start = at;
      s.end = at + length;
      t.segments.push_back(s);
      at = s.end + (rng() % 3 == 0 ? uniform(0, rng() % 2 ? 0.6 : 6) : 0.0);
    }
    if (std::llround(t.duration() * 20) < 1) continue;  // an error, tested in BadInputsAreErrors
    const ft::TimelinePlan plan = ft::plan_timeline(t);
    const std::string broken = broken_invariant(t, plan);
    ASSERT_EQ(broken, "") << "trial " << trial << "\n" << all_notes(plan);
    for (const auto& clip : plan.clips) padded += clip.padded;
    merged_gaps += any_note_contains(plan, "gap ");
    crowded += any_note_contains(plan, "no room");
    short_ones += plan.total_frames < kMin;
  }
  // The random timelines did exercise every rule.
  EXPECT_GT(padded, 100);
  EXPECT_GT(merged_gaps, 100);
  EXPECT_GT(crowded, 100);
  EXPECT_GT(short_ones, 10);
}

TEST(TimelinePlan, SixtySecondsOfSpeechAreEightChainedClips) {
  const ft::TimelinePlan plan = plan_checked(timeline_of({{0.0, 60.0}}));
  EXPECT_EQ(plan.total_frames, 1200);
  ASSERT_EQ(plan.clips.size(), 8u);
  for (const auto& clip : plan.clips) {
    EXPECT_LE(clip.length, kMax);
    EXPECT_GE(clip.length, 167);  // nearly equal: 1340 rows over 8 clips
    EXPECT_EQ(clip.segment, 0);
    EXPECT_FALSE(clip.padded);
  }
  EXPECT_TRUE(plan.notes.empty());
}

TEST(TimelinePlan, ShortSegmentBetweenLongOnesIsPaddedWithContext) {
  ft::Timeline t = timeline_of({{0.0, 10.0}, {10.0, 11.0}, {11.0, 20.0}});
  t.segments[1].text = "bows";
  const ft::TimelinePlan plan = plan_checked(t);
  const auto bows = std::find_if(plan.clips.begin(), plan.clips.end(), [](const auto& c) { return c.segment == 1; });
  ASSERT_NE(bows, plan.clips.end());
  EXPECT_TRUE(bows->padded);
  EXPECT_EQ(bows->length, kMin);
  EXPECT_LE(bows->start, 200);  // contains the segment's frames [200, 220)
  EXPECT_GE(bows->end(), 220);
  EXPECT_EQ(200 - bows->start, bows->end() - 220);  // centred
  EXPECT_TRUE(any_note_contains(
      plan, "segment 2 (1.0 s) is shorter than the 3.5 s minimum clip: generated with 1.25 s of context on each side"))
      << all_notes(plan);
  // The speech stays where the timeline puts it, whatever clip carries it.
  EXPECT_EQ(plan.frame_segment[199], 0);
  EXPECT_EQ(plan.frame_segment[200], 1);
  EXPECT_EQ(plan.frame_segment[220], 2);
}

TEST(TimelinePlan, TinyGapIsMergedIntoThePreviousSegment) {
  const ft::TimelinePlan plan = plan_checked(timeline_of({{0.0, 5.0}, {5.5, 10.0}}));
  EXPECT_EQ(lengths(plan), (std::vector<int>{110, 110}));  // 100 + 10 gap frames; 90 new + handshake
  EXPECT_EQ(plan.clips[0].segment, 0);
  EXPECT_EQ(plan.clips[1].segment, 1);
  EXPECT_TRUE(any_note_contains(plan, "gap 5.0-5.5 s merged into segment 1")) << all_notes(plan);
  EXPECT_EQ(plan.frame_segment[105], -1);  // still a gap for the audio
}

TEST(TimelinePlan, LongGapIsUnconditionedMotion) {
  const ft::TimelinePlan plan = plan_checked(timeline_of({{5.0, 10.0}}));
  ASSERT_EQ(plan.clips.size(), 2u);
  EXPECT_EQ(plan.clips[0].segment, -1);
  EXPECT_EQ(plan.clips[0].length, 100);
  EXPECT_EQ(plan.clips[1].segment, 0);
  EXPECT_TRUE(plan.notes.empty());
}

TEST(TimelinePlan, TwoSecondTimelineIsOneClip) {
  const ft::TimelinePlan plan = plan_checked(timeline_of({{0.0, 2.0}}));
  ASSERT_EQ(plan.clips.size(), 1u);
  EXPECT_EQ(plan.clips[0].length, 40);
  EXPECT_EQ(plan.clips[0].segment, 0);
  EXPECT_FALSE(plan.clips[0].padded);
  // Two segments in 2 s share that one clip; the longer one conditions it, the note names the other.
  const ft::TimelinePlan both = plan_checked(timeline_of({{0.0, 0.5}, {0.5, 2.0}}));
  ASSERT_EQ(both.clips.size(), 1u);
  EXPECT_EQ(both.clips[0].segment, 1);
  EXPECT_TRUE(any_note_contains(both, "segment 1 (0.5 s) merged into segment 2")) << all_notes(both);
}

TEST(TimelinePlan, PaperDemoLayoutGivesThePaperClips) {
  // DoubleTake's demo (DESIGN notes §6): clips [120, 90, 130, 130, 130, 80, 70], 630 frames unfolded.
  // Read from the bundled example, with a stand-in speech file next to a copy of it.
  const fs::path dir = ft_test::scratch_dir();
  fs::copy_file(std::string(FT_ASSETS_DIR) + "/examples/demo_timeline.json", dir / "demo_timeline.json");
  std::ofstream(dir / "speech.wav") << "RIFF";
  const ft::Timeline t = ft::load_timeline((dir / "demo_timeline.json").string());
  ASSERT_EQ(t.segments.size(), 7u);
  EXPECT_EQ(t.output_frames(), 945);  // 31.5 s at 30 fps
  const ft::TimelinePlan plan = plan_checked(t);
  EXPECT_EQ(plan.total_frames, 630);
  EXPECT_EQ(lengths(plan), (std::vector<int>{120, 90, 130, 130, 130, 80, 70}));
  for (int i = 0; i < 7; ++i) EXPECT_EQ(plan.clips[i].segment, i);
  EXPECT_TRUE(plan.notes.empty()) << all_notes(plan);
  EXPECT_TRUE(t.segments[3].has_audio() && !t.segments[3].has_text());
  EXPECT_TRUE(t.segments[2].has_audio() && t.segments[2].has_text());
  EXPECT_FALSE(t.segments[0].has_audio());
}

TEST(TimelinePlan, ShortSegmentsApartEachKeepTheirClip) {
  const ft::TimelinePlan plan = plan_checked(timeline_of({{0, 10}, {10, 11}, {11, 20}, {20, 21}, {21, 30}}));
  for (int s = 0; s < 5; ++s)
    EXPECT_TRUE(std::any_of(plan.clips.begin(), plan.clips.end(), [&](const auto& c) { return c.segment == s; }));
  EXPECT_FALSE(any_note_contains(plan, "no room")) << all_notes(plan);
}

TEST(TimelinePlan, CrowdedShortSegmentsMergeWithANote) {
  // Five 0.5-s segments in a row cannot each have a 3.5-s clip where the timeline puts them: they
  // become one clip conditioned by the first, the notes name the others, the long segment keeps its own.
  const ft::TimelinePlan plan =
      plan_checked(timeline_of({{0.0, 0.5}, {0.5, 1.0}, {1.0, 1.5}, {1.5, 2.0}, {2.0, 2.5}, {2.5, 30.0}}));
  EXPECT_EQ(plan.clips[0].segment, 0);
  EXPECT_EQ(plan.clips[0].start, 0);
  EXPECT_GE(plan.clips[0].end(), 50);  // covers all five
  for (int s = 1; s <= 4; ++s)
    EXPECT_TRUE(any_note_contains(plan, "segment " + std::to_string(s + 1) + " (0.5 s) has no room for a clip of its own"))
        << all_notes(plan);
  EXPECT_EQ(plan.clips.back().segment, 5);
  // Five 1-s segments and nothing else (100 frames): one clip of 70 and no room for another.
  const ft::TimelinePlan crowded = plan_checked(timeline_of({{0, 1}, {1, 2}, {2, 3}, {3, 4}, {4, 5}}));
  EXPECT_EQ(crowded.clips.size(), 1u);
  EXPECT_TRUE(any_note_contains(crowded, "has no room for a clip of its own")) << all_notes(crowded);
}

TEST(TimelinePlan, SubFrameSegmentIsSkippedWithANote) {
  const ft::TimelinePlan plan = plan_checked(timeline_of({{0.0, 5.0}, {5.0, 5.01}, {5.01, 10.0}}));
  EXPECT_TRUE(any_note_contains(plan, "segment 2 (0.01 s) is shorter than one 20 fps frame: skipped"));
  EXPECT_EQ(plan.clips.size(), 2u);
}

TEST(TimelinePlan, BadInputsAreErrors) {
  ft_test::expect_error([] { ft::plan_timeline(ft::Timeline{}); }, "no segments");
  ft_test::expect_error([] { ft::plan_timeline(timeline_of({{0.0, 0.01}})); }, "test.json: the timeline lasts");
  ft_test::expect_error([] { ft::plan_timeline(timeline_of({{0.0, 2.0}, {1.0, 3.0}})); }, "test.json: segment 2");
  ft::PlanConfig config;
  config.max_frames = 100;  // < 2·70 − 20
  ft_test::expect_error([&] { ft::plan_timeline(timeline_of({{0.0, 10.0}}), config); }, "max_frames = 100");
  config = {};
  config.handshake = 0;
  ft_test::expect_error([&] { config.validate(); }, "handshake");
  EXPECT_EQ(ft::PlanConfig{}.min_frames(), 70);
  EXPECT_NO_THROW(ft::PlanConfig{}.validate());
}

}  // namespace
