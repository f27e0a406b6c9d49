#include <gtest/gtest.h>

#include <cmath>

#include "freetalker/base/error.h"
#include "freetalker/eval/seam_metrics.h"

namespace {

// Two joints swinging smoothly at 30 fps for 10 s.
ft::Matrix swinging(int frames, double fps) {
  ft::Matrix p(frames, 6);
  for (int f = 0; f < frames; ++f) {
    const double t = f / fps;
    p.row(f) << std::sin(2 * t), 1.0, 0.3 * t, 0.5 * std::cos(3 * t), 1.2, 0.3 * t;
  }
  return p;
}

TEST(SeamMetrics, SmoothMotionHasNoSeam) {
  const ft::Matrix p = swinging(300, 30);
  const ft::SeamReport r = ft::measure_seams(p, 30, {3.0, 6.0});
  ASSERT_EQ(r.ratios.size(), 2u);
  for (double ratio : r.ratios) EXPECT_LT(ratio, 2.0);
  EXPECT_GT(r.median_jump, 0);
}

TEST(SeamMetrics, APoseSnapAtATransitionStandsOut) {
  ft::Matrix p = swinging(300, 30);
  for (int f = 181; f < 300; ++f) p.row(f).array() += 0.05;  // both joints jump 8.7 cm at 6.0 s + 1 frame
  const ft::SeamReport r = ft::measure_seams(p, 30, {3.0, 6.0});
  EXPECT_LT(r.ratios[0], 2.0);
  EXPECT_GT(r.ratios[1], 20.0);
  EXPECT_DOUBLE_EQ(r.worst_ratio, r.ratios[1]);
  // A snap 5 frames away from the stated transition is outside the ±3-frame window.
  ft::SeamConfig narrow;
  narrow.window_frames = 1;
  EXPECT_LT(ft::measure_seams(p, 30, {5.8}, narrow).ratios[0], 2.0);
}

TEST(SeamMetrics, ReversalCountsAsAJump) {
  // A joint moving at constant speed that turns back: speed is unchanged, velocity is not.
  ft::Matrix p(200, 3);
  for (int f = 0; f < 200; ++f) p.row(f) << (f < 100 ? f : 200 - f) * 0.01 + 0.001 * std::sin(f * 0.3), 0, 0;
  EXPECT_GT(ft::measure_seams(p, 20, {5.0}).ratios[0], 20.0);
}

TEST(SeamMetrics, RejectsTooLittleReference) {
  const ft::Matrix p = swinging(20, 20);
  EXPECT_THROW(ft::measure_seams(p, 20, {0.5}), ft::Error);
  EXPECT_THROW(ft::measure_seams(ft::Matrix(100, 4), 20, {}), ft::Error);
  ft::SeamConfig bad;
  bad.window_frames = -1;
  EXPECT_THROW(ft::measure_seams(swinging(100, 20), 20, {}, bad), ft::Error);
}

}  // namespace
