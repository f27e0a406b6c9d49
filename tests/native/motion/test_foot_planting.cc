#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "freetalker/io/smplx_npz.h"
#include "freetalker/motion/foot_planting.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/motion/rotations.h"
#include "test_support.h"

namespace {

using L = ft::FeatureLayout;
constexpr double kFps = 20.0;
constexpr int kFeet[] = {7, 8, 10, 11};

ft::Skeleton skeleton() { return ft::Skeleton::smplx_neutral(); }

// A body in the rest pose, its root moved along by `translation` and turned by `yaw` each frame.
ft::Matrix rest_pose_features(int frames, ft::Vec3 step, double yaw_per_frame) {
  ft::MotionClip clip(frames, 55, kFps);
  for (int t = 0; t < frames; ++t) {
    clip.set_rotation(t, 0, ft::quat_about_y(yaw_per_frame * t));
    clip.translation.row(t) = (step * t).transpose();
  }
  return ft::encode_features(skeleton(), clip);
}

ft::Matrix positions(const ft::Matrix& features) { return ft::decode_features(skeleton(), features, kFps).positions; }

double ground_step(const ft::Matrix& p, int t, int joint) {
  return std::hypot(p(t + 1, 3 * joint) - p(t, 3 * joint), p(t + 1, 3 * joint + 2) - p(t, 3 * joint + 2));
}

// The horizontal step of the foot joint that moves least, frame t → t + 1.
double stance_step(const ft::Matrix& p, int t) {
  double least = 1e9;
  for (int j : kFeet) least = std::min(least, ground_step(p, t, j));
  return least;
}

double travel(const ft::Matrix& p) {
  double metres = 0;
  for (int t = 0; t + 1 < p.rows(); ++t) metres += ground_step(p, t, 0);
  return metres;
}

TEST(FootPlanting, AStandingBodyThatGlidesStaysWhereItsFeetAre) {
  // Both feet on the floor, the whole body sliding forward at 0.6 m/s: what a gliding "walk" looks like.
  ft::Matrix rows = rest_pose_features(80, {0, 0, 0.03}, 0.0);
  ASSERT_GT(travel(positions(rows)), 2.0);
  ft::FootPlanting planting(skeleton(), kFps);
  const ft::FootPlantingStats stats = ft::plant_feet(planting, rows);
  EXPECT_EQ(stats.steps, int(rows.rows()) - 1);
  EXPECT_EQ(stats.planted_steps, stats.steps);
  EXPECT_NEAR(stats.mean_slip_mm, 30.0, 1.0);
  const ft::Matrix p = positions(rows);
  EXPECT_LT(travel(p), 0.01);
  for (int t = 10; t + 10 < p.rows(); ++t) EXPECT_LT(stance_step(p, t), 1e-6) << t;
}

TEST(FootPlanting, TurningOnTheSpotPivotsOverAFootInsteadOfSlidingIt) {
  // The body turns about its pelvis at 1 rad/s: every foot joint swings on a circle round it.
  const ft::Matrix before = rest_pose_features(80, ft::Vec3::Zero(), 0.05);
  const ft::Matrix p0 = positions(before);
  ASSERT_GT(stance_step(p0, 40), 0.004);  // > 8 cm/s
  ft::Matrix rows = before;
  ft::FootPlanting planting(skeleton(), kFps);
  ft::plant_feet(planting, rows);
  const ft::Matrix p = positions(rows);
  for (int t = 10; t + 10 < p.rows(); ++t) EXPECT_LT(stance_step(p, t), 2e-4) << t;
  // Only the ground velocity changed: the same poses and the same turn.
  EXPECT_EQ(rows.col(L::kRootYawVelocity), before.col(L::kRootYawVelocity));
  EXPECT_EQ(rows.rightCols(L::kDim - L::kRootHeight), before.rightCols(L::kDim - L::kRootHeight));
}

TEST(FootPlanting, FeetOffTheFloorOrMovingFastAreLeftAlone) {
  ft::FootPlanting planting(skeleton(), kFps);
  ft::Matrix running = rest_pose_features(40, {0, 0, 0.1}, 0.0);  // 2 m/s: no stance foot slips that fast
  const ft::Matrix running_before = running;
  EXPECT_EQ(ft::plant_feet(planting, running).planted_steps, 0);
  EXPECT_EQ(running, running_before);

  ft::FootPlanting again(skeleton(), kFps);
  ft::Matrix lifted = rest_pose_features(40, {0, 0, 0.03}, 0.0);
  for (int t = 0; t < lifted.rows(); ++t)  // the whole body 20 cm up: a jump's flight
    for (int j = 1; j < 55; ++j) lifted(t, L::kRic + 3 * (j - 1) + 1) += 0.2;
  const ft::Matrix lifted_before = lifted;
  EXPECT_EQ(ft::plant_feet(again, lifted).planted_steps, 0);
  EXPECT_EQ(lifted, lifted_before);
}

TEST(FootPlanting, RealMotionKeepsItsPathWithinCentimetres) {
  // BEAT2: a real speaker whose feet stay put. Planting must not invent a walk.
  const ft::SmplxMotion m = ft::read_smplx_npz(ft_test::shared_path("data/beat2/2_scott_0_1_1.npz"));
  const ft::Matrix before = ft::encode_features(skeleton(), ft::resample(m.clip, kFps));
  ft::Matrix rows = before;
  ft::FootPlanting planting(skeleton(), kFps);
  const ft::FootPlantingStats stats = ft::plant_feet(planting, rows);
  EXPECT_GT(stats.planted_steps, stats.steps * 9 / 10);  // the speaker stands throughout
  EXPECT_LT(stats.mean_slip_mm, 2.0);  // real stance feet barely slip: little to correct
  const ft::Matrix p0 = positions(before), p = positions(rows);
  double drift = 0, change = 0;
  for (int t = 0; t < p.rows(); ++t) drift = std::max(drift, std::hypot(p(t, 0) - p0(t, 0), p(t, 2) - p0(t, 2)));
  for (int t = 0; t + 1 < p.rows(); ++t) change = std::max(change, std::abs(ground_step(p, t, 0) - ground_step(p0, t, 0)));
  EXPECT_LT(drift, 0.05);   // over a minute
  EXPECT_LT(change, 0.003); // m per frame: no visible jolt
  std::printf("BEAT2 planted: %d of %d steps, mean slip %.2f mm, root moved at most %.3f m over %.0f s, "
              "its step changed by at most %.2f mm\n",
              stats.planted_steps, stats.steps, stats.mean_slip_mm, drift, p.rows() / kFps, 1000 * change);
}

TEST(FootPlanting, ChunkByChunkEqualsTheWholeMotion) {
  ft::Matrix whole = rest_pose_features(90, {0.01, 0, 0.02}, 0.03);  // 89 rows
  ASSERT_EQ(whole.rows(), 89);
  ft::Matrix chunked = whole;
  ft::FootPlanting all(skeleton(), kFps);
  ft::plant_feet(all, whole);
  ft::FootPlanting planting(skeleton(), kFps);
  int at = 0, released = 0;
  const auto take = [&](const ft::FootPlanting::Ready& r) {
    EXPECT_EQ(r.first, released);
    chunked.block(r.first, L::kRootVelocity, r.velocity.rows(), 2) = r.velocity;
    released += int(r.velocity.rows());
  };
  for (int n : {1, 3, 17, 1, 40, 27}) {
    take(planting.push(chunked.middleRows(at, n)));
    at += n;
  }
  take(planting.finish());
  EXPECT_EQ(released, 89);
  EXPECT_LT((chunked - whole).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(planting.stats().planted_steps, all.stats().planted_steps);
}

TEST(FootPlanting, BadSettingsAndRowsNameTheProblem) {
  ft::FootPlantingConfig c;
  c.contact_height = 0;
  ft_test::expect_error([&] { ft::FootPlanting(skeleton(), kFps, c); }, "contact_height");
  c = {};
  c.max_slip_speed = NAN;
  ft_test::expect_error([&] { ft::FootPlanting(skeleton(), kFps, c); }, "max_slip_speed");
  c = {};
  c.smoothing_frames = 1e9;
  ft_test::expect_error([&] { ft::FootPlanting(skeleton(), kFps, c); }, "smoothing_frames");
  ft::FootPlanting planting(skeleton(), kFps);
  ft_test::expect_error([&] { planting.push(ft::Matrix::Zero(3, 263)); }, "659 columns");
  planting.finish();
  ft_test::expect_error([&] { planting.push(ft::Matrix::Zero(3, 659)); }, "after finish");
}

}  // namespace
