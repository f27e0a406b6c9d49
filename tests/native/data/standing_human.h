// A converted clip that must be an upright human: shared by the SmartBody and ASF/AMC converter tests.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>

#include "freetalker/data/training_dataset.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/motion_features.h"

namespace ft_test {

// Frame 0 of a clip's features decoded to SMPL-X joints (the canonical frame: floor at y = 0).
inline void expect_standing_human(const ft::DatasetClip& clip) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::Matrix p = ft::decode_features(skel, clip.motion.cast<double>(), 20.0).positions;
  ASSERT_TRUE(p.allFinite()) << clip.id;
  const auto y = [&](const char* joint) { return ft::joint_at(p, 0, skel.index_of(joint)).y(); };
  const double feet = std::min({y("left_ankle"), y("right_ankle"), y("left_foot"), y("right_foot")});
  EXPECT_GT(y("head") - feet, 1.3) << clip.id;
  EXPECT_LT(y("left_wrist"), y("head")) << clip.id;
  EXPECT_LT(y("right_wrist"), y("head")) << clip.id;
  EXPECT_NEAR(feet, 0.0, 0.1) << clip.id;
}

}  // namespace ft_test
