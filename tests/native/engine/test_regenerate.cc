// regenerate(): one segment sampled again, every frame outside it and its transitions bit-identical to the
// base, seams at the span's ends as smooth as DoubleTake's own, and a base of another layout refused.
#include "freetalker/engine/regenerate.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "freetalker/base/error.h"
#include "freetalker/eval/seam_metrics.h"
#include "freetalker/timeline/timeline.h"
#include "test_support.h"

namespace {

const std::string kTiny = std::string(FT_ASSETS_DIR) + "/models/tiny-random.ftm";

// Three 5-s text segments; `middle_seed` set = the regenerated take of segment 1.
// γ 1 on every segment: the seam comparison below is calibrated there. At the default γ (2.5) the test's
// small synthetic model jumps everywhere — its own DoubleTake hand-overs score 260 against 76 — and a
// regenerated seam (227) is still no worse than the base in the same windows (274), but the naive
// splice (210) is as jumpy as the rest and no longer a bar to beat.
ft::Timeline three_segments(std::optional<std::uint64_t> middle_seed = {}, double fps = 30, double last_end = 15) {
  nlohmann::json middle = {{"start", 5.0}, {"end", 10.0}, {"text", "a person bows"}, {"gamma", 1.0}};
  if (middle_seed) middle["seed"] = *middle_seed;
  nlohmann::json j = {{"fps", fps},
                      {"seed", 7},
                      {"segments",
                       {{{"start", 0.0}, {"end", 5.0}, {"text", "a person waves with the right hand"}, {"gamma", 1.0}},
                        middle,
                        {{"start", 10.0}, {"end", last_end}, {"text", "a person claps"}, {"gamma", 1.0}}}}};
  return ft::parse_timeline(j, "", "three.json");
}

ft::GenerateConfig fast(const std::string& model = kTiny, int steps = 4) {
  ft::GenerateConfig c;
  c.model = model;
  c.steps = steps;
  c.method = "ddim";
  c.threads = 1;
  return c;
}

bool frame_equal(const ft::GeneratedMotion& a, const ft::GeneratedMotion& b, int f) {
  return a.clip.rotations.row(f) == b.clip.rotations.row(f) && a.clip.translation.row(f) == b.clip.translation.row(f) &&
         a.positions.row(f) == b.positions.row(f);
}

}  // namespace

TEST(Regenerate, OnlyTheSegmentAndItsTransitionsChange) {
  const ft::GeneratedMotion base = ft::generate(three_segments(), fast());
  ASSERT_EQ(base.features.rows(), 300);
  ASSERT_EQ(base.features.cols(), 659);
  const ft::GeneratedMotion again = ft::regenerate(three_segments(99), fast(), base, {1});
  const nlohmann::json& r = again.report["regenerated"];
  EXPECT_EQ(r["segments"], nlohmann::json::array({1}));
  ASSERT_EQ(r["spans"].size(), 1u);
  const int begin = r["spans"][0]["frames"][0], end = r["spans"][0]["frames"][1];
  EXPECT_EQ(r["spans"][0]["model_frames"], nlohmann::json::array({80, 220})) << "segment 1 ± the 1-s transition";
  // The span is segment 1 (frames 150–300) and 1 s of transition each side, give or take a resampling tap.
  EXPECT_GE(begin, 120 - 2);
  EXPECT_LE(begin, 120);
  EXPECT_GE(end, 330);
  EXPECT_LE(end, 330 + 3);
  ASSERT_EQ(again.clip.frames(), 450);
  for (int f = 0; f < 450; ++f)
    if (f < begin || f >= end) ASSERT_TRUE(frame_equal(again, base, f)) << "frame " << f << " outside the span changed";
  for (int k = 0; k < 300; ++k)
    if (k < 80 || k >= 220) ASSERT_EQ(again.features.row(k), base.features.row(k)) << "model row " << k;
  int changed = 0;
  for (int f = 150; f < 300; ++f) changed += !frame_equal(again, base, f);
  EXPECT_EQ(changed, 150) << "every frame of the regenerated segment is new";
  EXPECT_TRUE(again.positions.allFinite());
  // The result is a base in turn, and regenerating with the base's own conditions changes the span only.
  const ft::GeneratedMotion third = ft::regenerate(three_segments(), fast(), again, {0, 2});
  EXPECT_EQ(third.report["regenerated"]["segments"], nlohmann::json::array({0, 2}));
  const nlohmann::json& spans = third.report["regenerated"]["spans"];
  ASSERT_EQ(spans.size(), 2u);
  EXPECT_EQ(spans[0]["model_frames"], nlohmann::json::array({0, 120}));
  EXPECT_EQ(spans[1]["model_frames"], nlohmann::json::array({180, 300}));
  EXPECT_EQ(spans[1]["frames"][1], 450);
  const int kept_from = spans[0]["frames"][1], kept_to = spans[1]["frames"][0];
  EXPECT_GT(kept_to - kept_from, 80) << "the middle of segment 1 lies outside both spans";
  for (int f = kept_from; f < kept_to; ++f) ASSERT_TRUE(frame_equal(third, again, f)) << "frame " << f;
}

TEST(Regenerate, ABaseOfAnotherLayoutIsRefusedNamingTheMismatch) {
  const ft::GeneratedMotion base = ft::generate(three_segments(), fast());
  ft_test::expect_error([&] { ft::regenerate(three_segments(99, 30, 16), fast(), base, {1}); }, "another duration");
  ft_test::expect_error([&] { ft::regenerate(three_segments(99, 25), fast(), base, {1}); }, "fps");
  ft_test::expect_error([&] { ft::regenerate(three_segments(99), fast(), base, {5}); }, "no segment at position 5 (the timeline has 3 segments: positions 0–2)");
  nlohmann::json moved = ft::timeline_to_json(three_segments());
  moved["segments"][1]["start"] = 6.0;
  ft_test::expect_error([&] { ft::regenerate(ft::parse_timeline(moved, "", "moved.json"), fast(), base, {1}); },
                        "the segments moved");
  ft::GeneratedMotion featureless = base;
  featureless.features.resize(0, 0);
  ft_test::expect_error([&] { ft::regenerate(three_segments(99), fast(), featureless, {1}); }, "no model-rate feature rows");
}

// On a trained model (a random one's every frame is a jump, test_seams.cc): the span's two ends stand out no
// more than DoubleTake's own hand-overs, and far less than splicing a fresh take of the segment in.
// Foot planting is off for the comparison with the naive splice: it keeps both takes' roots near where
// their feet stand, which shrinks the splice's jump (255 → 163 here) more than the regenerated seam's;
// with planting on, the regenerated ends must still be no worse than the base's own frames there.
void expect_span_ends_as_smooth_as_double_take_seams(bool foot_planting) {
  ft::GenerateConfig config = fast(ft_test::test_data_path("models/synth-small.ftm"), 50);
  config.foot_planting = foot_planting;
  const ft::GeneratedMotion base = ft::generate(three_segments(), config);
  const ft::GeneratedMotion again = ft::regenerate(three_segments(99), config, base, {1});
  const ft::GeneratedMotion fresh = ft::generate(three_segments(99), config);
  const int begin = again.report["regenerated"]["spans"][0]["frames"][0], end = again.report["regenerated"]["spans"][0]["frames"][1];
  ft::Matrix spliced = base.positions;  // the naive splice: the fresh take's frames dropped into the span
  spliced.middleRows(begin, end - begin) = fresh.positions.middleRows(begin, end - begin);
  // Each transition is 1 s wide, so a seam is its largest jump anywhere in it: centred on the
  // transition (5 s − 0.5 s, 10 s + 0.5 s), ±18 frames reaches the span's ends at 30 fps.
  ft::SeamConfig wide;
  wide.window_frames = 18;
  wide.exclusion_seconds = 1.0;
  const std::vector<double> transitions = {4.5, 10.5};
  ASSERT_LE(transitions[0] * base.fps - wide.window_frames, begin);
  ASSERT_GE(transitions[1] * base.fps + wide.window_frames, end - 1);
  const ft::SeamReport own = ft::measure_seams(base.positions, base.fps, base.transitions, wide);
  const ft::SeamReport regenerated = ft::measure_seams(again.positions, again.fps, transitions, wide);
  const ft::SeamReport naive = ft::measure_seams(spliced, base.fps, transitions, wide);
  const ft::SeamReport before = ft::measure_seams(base.positions, base.fps, transitions, wide);  // the base there
  std::printf("[ regenerate, foot planting %s ] largest jump in a transition / median elsewhere, mean (worst): regenerated %.1f (%.1f), "
              "naive splice %.1f (%.1f), the base in the same windows %.1f (%.1f); DoubleTake's own hand-overs %.1f (%.1f)\n",
              foot_planting ? "on" : "off", regenerated.mean_ratio, regenerated.worst_ratio, naive.mean_ratio, naive.worst_ratio, before.mean_ratio,
              before.worst_ratio, own.mean_ratio, own.worst_ratio);
  if (!foot_planting) {
    EXPECT_LT(regenerated.worst_ratio, naive.worst_ratio);
    EXPECT_LT(regenerated.mean_ratio, 0.8 * naive.mean_ratio);
  }
  EXPECT_LE(regenerated.mean_ratio, 1.25 * before.mean_ratio) << "no seam worse than the base had in those windows";
  EXPECT_LE(regenerated.worst_ratio, 1.25 * std::max(before.worst_ratio, own.worst_ratio));
}

TEST(Regenerate, TheSpanEndsAreAsSmoothAsDoubleTakeSeams) {
  expect_span_ends_as_smooth_as_double_take_seams(false);
  expect_span_ends_as_smooth_as_double_take_seams(true);
}
