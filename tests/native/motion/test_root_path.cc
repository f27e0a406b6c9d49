#include <gtest/gtest.h>

#include <cmath>

#include "freetalker/base/error.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/motion/root_path.h"
#include "freetalker/motion/rotations.h"
#include "test_support.h"

namespace {

using L = ft::FeatureLayout;

// A body walking a quarter circle of radius 3 m in 6 s at 20 fps, turning with the path.
ft::Matrix curved_walk_features() {
  ft::MotionClip clip(121, 55, 20.0);
  for (int t = 0; t < clip.frames(); ++t) {
    const double yaw = 0.5 * M_PI * t / 120.0;
    clip.set_rotation(t, 0, ft::quat_about_y(yaw));
    clip.set_rotation(t, 1, ft::quat_from_axis_angle({0.4 * std::sin(0.3 * t), 0, 0}));
    clip.set_rotation(t, 2, ft::quat_from_axis_angle({-0.4 * std::sin(0.3 * t), 0, 0}));
    clip.translation.row(t) << 3.0 * (1 - std::cos(yaw)), 0.0, 3.0 * std::sin(yaw);
  }
  return ft::encode_features(ft::Skeleton::smplx_neutral(), clip);
}

TEST(RootPath, IntegrationFollowsTheDecoder) {
  const ft::Matrix features = curved_walk_features();
  const ft::MatrixF rows = features.cast<float>();
  const ft::DecodedMotion decoded = ft::decode_features(ft::Skeleton::smplx_neutral(), features, 20.0);
  const ft::RootChannels path = ft::root_channels(rows);
  for (int n : {2, 40, int(rows.rows())}) {
    const ft::RootPose end = ft::integrate_root(path.topRows(n));
    EXPECT_NEAR(end.x, decoded.positions(n - 1, 0), 1e-4) << n;
    EXPECT_NEAR(end.z, decoded.positions(n - 1, 2), 1e-4) << n;
  }
  // Nearly a quarter circle of radius 3 m, curving left: the chord (whatever the canonical frame's
  // smoothed first heading) and a left turn.
  const ft::RootPose end = ft::integrate_root(path);
  EXPECT_NEAR(std::hypot(end.x, end.z), 6.0 * std::sin(0.25 * M_PI * 119 / 120), 0.02);
  EXPECT_GT(end.x, 2.0);
  EXPECT_NEAR(end.heading, M_PI / 2, 0.25);  // HumanML3D's heading is smoothed (σ = 20 frames) at the ends
}

TEST(RootPath, SteeringArrivesExactlyAndKeepsFixedRows) {
  ft::RootChannels path = ft::root_channels(curved_walk_features().cast<float>());
  const ft::RootChannels before = path;
  const ft::ArrivalGoal goal{-1.0, 4.0, -M_PI / 4};  // ahead and to the right, turned 45° right
  const double heading_before = ft::integrate_root(path).heading;
  const ft::SteeringCorrection c = ft::steer_root(path, 30, {}, goal);
  const ft::RootPose end = ft::integrate_root(path);
  EXPECT_NEAR(end.x, -1.0, 1e-9);
  EXPECT_NEAR(end.z, 4.0, 1e-9);
  EXPECT_NEAR(end.heading, -M_PI / 4, 1e-9);
  EXPECT_GT(c.metres, 0.1);
  EXPECT_NEAR(c.radians, heading_before + M_PI / 4, 1e-9);
  EXPECT_EQ(path.topRows(30), before.topRows(30));           // already decoded: untouched
  EXPECT_EQ(path.row(path.rows() - 1), before.row(path.rows() - 1));  // the last row's velocity moves nothing
}

TEST(RootPath, SteeringShiftsMostWhereTheBodyAlreadyMoves) {
  // Stands for 40 rows, walks forward at 1.2 m/s for 40, stands for 40.
  ft::RootChannels path = ft::RootChannels::Zero(120, 3);
  path.middleRows(40, 40).col(2).setConstant(1.2 / 20);
  ft::steer_root(path, 0, {}, {0.0, 3.0, std::nullopt});  // 2.4 m walked, 3 m asked
  EXPECT_NEAR(ft::integrate_root(path).z, 3.0, 1e-9);
  const double standing = path.middleRows(0, 40).col(2).cwiseAbs().maxCoeff();
  const double walking = path.middleRows(40, 40).col(2).minCoeff();
  EXPECT_GT(walking, 1.2 / 20);
  EXPECT_LT(standing, 0.25 * (walking - 1.2 / 20));  // the floor share only
}

TEST(RootPath, StartPoseAndFramesCompose) {
  ft::RootChannels path = ft::RootChannels::Zero(50, 3);
  path.col(2).setConstant(0.05);  // straight ahead, 2.45 m
  const ft::RootPose start{M_PI / 2, 1.0, -2.0};  // facing +X
  const ft::RootPose end = ft::integrate_root(path, start);
  EXPECT_NEAR(end.x, 1.0 + 49 * 0.05, 1e-9);
  EXPECT_NEAR(end.z, -2.0, 1e-9);
  const ft::RootPose local = ft::relative_to(start, end);
  EXPECT_NEAR(local.x, 0.0, 1e-9);
  EXPECT_NEAR(local.z, 49 * 0.05, 1e-9);
  const ft::RootPose back = ft::compose(start, local);
  EXPECT_NEAR(back.x, end.x, 1e-9);
  EXPECT_NEAR(back.z, end.z, 1e-9);
  // A goal in the outer frame, reached from a start pose there.
  ft::steer_root(path, 0, start, {0.0, 0.0, std::nullopt});
  const ft::RootPose home = ft::integrate_root(path, start);
  EXPECT_NEAR(home.x, 0.0, 1e-9);
  EXPECT_NEAR(home.z, 0.0, 1e-9);
}

TEST(RootPath, HeadingTurnsTheShortWay) {
  ft::RootChannels path = ft::RootChannels::Zero(21, 3);
  ft::steer_root(path, 0, {}, {0.0, 0.0, 1.5 * M_PI});  // 270° left = 90° right
  EXPECT_NEAR(ft::integrate_root(path).heading, -M_PI / 2, 1e-9);
}

TEST(RootPath, RefusesAPathWithNoFreeRow) {
  ft::RootChannels path = ft::RootChannels::Zero(5, 3);
  ft_test::expect_error([&] { ft::steer_root(path, 4, {}, {1.0, 0.0, std::nullopt}); }, "no free row");
}

}  // namespace
