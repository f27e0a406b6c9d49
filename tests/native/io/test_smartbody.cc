// SmartBody .sk / .skm reading and the baked BVH: a hand-made skeleton whose prerot turns the joint
// frame, so the hand positions below are worked out by hand; a BVH skeleton (PNGestures' layout); the
// real ICT files; and broken input, with errors that name the file and line.
#include "freetalker/io/smartbody.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "freetalker/base/error.h"
#include "freetalker/motion/kinematics.h"
#include "test_support.h"

namespace {

// Base (the root) at 1 m; Arm 0.5 m along +X with prerot 90° about Z, so the Arm frame's X is world
// +Y and Hand, 0.3 m along the Arm frame's X, rests straight above the Arm.
const char* kSkeleton = R"(# SK Skeleton Definition
set_name Tiny

skeleton
root Base
{ offset 0 1 0
  prerot axis 0 0 0 ang 0
  channel XPos 0 free
  channel YPos 0 free
  channel ZPos 0 free
  channel Quat

  joint Arm
  { offset 0.5 0 0
    prerot  axis 0 0 1 ang 90
    channel Quat
    joint Hand
    { offset 0.3 0 0
    }
  }
}
end
)";

// Frame 0: rest. Frame 1: the root moves 0.1 m along +X and the Arm turns 90° about its own Y axis
// (world −X after the prerot), written over two lines. Lines after the frames are metadata.
const char* kMotion = R"(SkMotion

name "Tiny@Idle01_RaiseLf01"

channels 5
Base XPos
Base YPos
Base ZPos
Arm Quat
Base Quat
frames 2
kt 0 fr 0 0 0 0 0 0 0 0 0
kt 0.033333 fr 0.1 0 0
 0 1.5707963267948966 0 0 0 0
ready time: 0.5
noise_joints: "l_shoulder l_elbow"
)";

ft::Vec3 position(const ft::Matrix& world, const ft::BvhFile& bvh, int frame, const char* joint) {
  return ft::joint_at(world, frame, bvh.index_of(joint));
}

TEST(SmartBodySkeleton, ReadsTreeOffsetsPrerotsAndChannels) {
  const ft::SmartBodySkeleton sk = ft::parse_smartbody_skeleton(kSkeleton, "tiny.sk");
  EXPECT_EQ(sk.name, "Tiny");
  ASSERT_EQ(sk.joints.size(), 3u);
  EXPECT_EQ(sk.joints[1].name, "Arm");
  EXPECT_EQ(sk.joints[2].parent, 1);
  EXPECT_EQ(sk.joints[1].offset, ft::Vec3(0.5, 0, 0));
  EXPECT_EQ(sk.joints[0].channels.size(), 4u);
  EXPECT_EQ(sk.joints[1].channels, std::vector<ft::SkChannel>{ft::SkChannel::Quat});
  EXPECT_NEAR((sk.joints[1].prerot * ft::Vec3::UnitX() - ft::Vec3::UnitY()).norm(), 0, 1e-12);
  EXPECT_TRUE(sk.joints[0].prerot.isApprox(ft::Quat::Identity()));
}

TEST(SmartBodyMotion, ReadsChannelsFramesAndMetadata) {
  const ft::SmartBodyMotion m = ft::parse_smartbody_motion(kMotion, "tiny.skm");
  EXPECT_EQ(m.name, "Tiny@Idle01_RaiseLf01");
  ASSERT_EQ(m.channels.size(), 5u);
  EXPECT_EQ(m.channels[3].joint, "Arm");
  EXPECT_EQ(m.channels[4].column, 6);  // three positions, then the Arm's three numbers
  ASSERT_EQ(m.values.rows(), 2);
  ASSERT_EQ(m.values.cols(), 9);
  EXPECT_DOUBLE_EQ(m.values(1, 4), M_PI / 2);
  EXPECT_EQ(m.fps(), 30.0);
  ASSERT_EQ(m.metadata.size(), 2u);
  EXPECT_EQ(m.metadata[0].first, "ready time");
  EXPECT_EQ(m.metadata[0].second, "0.5");
  EXPECT_EQ(m.metadata[1].second, "\"l_shoulder l_elbow\"");
}

TEST(SmartBodyBvh, PrerotIsBakedIntoTheRestPoseAndRotations) {
  const ft::SmartBodySkeleton sk = ft::parse_smartbody_skeleton(kSkeleton, "tiny.sk");
  const ft::BvhFile bvh = ft::smartbody_bvh(sk, ft::parse_smartbody_motion(kMotion, "tiny.skm"));
  EXPECT_NEAR(bvh.frame_time, 1.0 / 30, 1e-6);
  // The BVH rest pose is SmartBody's: Hand's offset turned into the world frame by the Arm's prerot.
  EXPECT_NEAR((bvh.joints[2].offset - ft::Vec3(0, 0.3, 0)).norm(), 0, 1e-12);
  const ft::Matrix world = ft::bvh_world_positions(bvh);
  EXPECT_NEAR((position(world, bvh, 0, "Hand") - ft::Vec3(0.5, 1.3, 0)).norm(), 0, 1e-9);
  // Frame 1: SmartBody's G_arm = prerot · q = Rz(90°) · Ry(90°) sends the Arm frame's X to world −Z,
  // so the Hand sits 0.3 m behind the Arm, which moved with the root to (0.6, 1, 0).
  EXPECT_NEAR((position(world, bvh, 1, "Arm") - ft::Vec3(0.6, 1, 0)).norm(), 0, 1e-9);
  EXPECT_NEAR((position(world, bvh, 1, "Hand") - ft::Vec3(0.6, 1, -0.3)).norm(), 0, 1e-6);
  // The BVH rotation is the conjugated one: 90° about world −X.
  const ft::Quat arm = bvh.local_rotation(1, 1);
  EXPECT_NEAR(ft::Quat(Eigen::AngleAxisd(M_PI / 2, -ft::Vec3::UnitX())).angularDistance(arm), 0, 1e-6);
}

TEST(SmartBodyBvh, BvhSkeletonTakesPositionsAsOffsetsPlusChannels) {
  // PNGestures' layout: a BVH skeleton in cm, every joint with position channels that the .skm adds to
  // the offsets; prerot is identity.
  const ft::BvhFile skeleton_bvh = ft::parse_bvh(R"(HIERARCHY
ROOT Hips
{
  OFFSET 0 90 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Leg
  {
    OFFSET 10 -40 0
    CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -40 0
    }
  }
}
MOTION
Frames: 1
Frame Time: 0.0416667
0 0 0 0 0 0 0 0 0 0 0 0
)", "pn.bvh");
  const ft::SmartBodySkeleton sk = ft::smartbody_skeleton_from_bvh(skeleton_bvh, "pn");
  const ft::SmartBodyMotion m = ft::parse_smartbody_motion(R"(SkMotion
name "stop2"
channels 4
Hips XPos
Hips YPos
Leg ZPos
Hips Quat
frames 1
kt 0 fr 5 -2 3 0 1.5707963267948966 0
)", "stop2.skm");
  const ft::BvhFile bvh = ft::smartbody_bvh(sk, m);
  const ft::Matrix world = ft::bvh_world_positions(bvh);
  // Hips at (0 + 5, 90 − 2, 0); Leg offset (10, −40, 0 + 3) turned 90° about +Y: (3, −40, −10).
  EXPECT_NEAR((position(world, bvh, 0, "Hips") - ft::Vec3(5, 88, 0)).norm(), 0, 1e-9);
  EXPECT_NEAR((position(world, bvh, 0, "Leg") - ft::Vec3(8, 48, -10)).norm(), 0, 1e-6);
  EXPECT_TRUE(bvh.joints[1].has_end_site);
}

TEST(SmartBodyFiles, RealIctSkeletonAndMotionStandUpright) {
  const std::string sk_path = ft_test::shared_path("data/smartbody/Gestures2/skeletons/ChrBrad2.sk");
  const std::string skm_path = ft_test::shared_path("data/smartbody/Gestures2/motions/ChrBrad@Idle01_BeatLowBt01.skm");
  if (!std::filesystem::exists(sk_path) || !std::filesystem::exists(skm_path)) GTEST_SKIP() << "no SmartBody data";
  const ft::SmartBodySkeleton sk = ft::read_smartbody_skeleton(sk_path);
  EXPECT_EQ(sk.name, "ChrBrad");
  EXPECT_EQ(sk.joints.size(), 119u);
  const ft::SmartBodyMotion m = ft::read_smartbody_motion(skm_path);
  EXPECT_EQ(m.channels.size(), 201u);
  EXPECT_EQ(m.values.rows(), 62);
  EXPECT_EQ(m.values.cols(), 399);  // 99 Quat channels × 3 + 102 positions, as the file says
  EXPECT_EQ(m.fps(), 30.0);
  std::vector<std::string> ignored;
  const ft::BvhFile bvh = ft::smartbody_bvh(sk, m, &ignored);
  EXPECT_TRUE(ignored.empty());
  const ft::Matrix world = ft::bvh_world_positions(bvh);
  // Standing: the ball of the foot on the floor, the skull 1.6 m up, the wrists at the hips.
  EXPECT_NEAR(position(world, bvh, 0, "JtBallLf").y(), 0.0, 0.02);
  EXPECT_NEAR(position(world, bvh, 0, "JtSkullA").y(), 1.58, 0.03);
  for (const char* wrist : {"JtWristLf", "JtWristRt"}) EXPECT_LT(position(world, bvh, 0, wrist).y(), 1.0) << wrist;
  EXPECT_GT(position(world, bvh, 0, "JtWristLf").x(), position(world, bvh, 0, "JtWristRt").x());  // left is +X
}

TEST(SmartBodyErrors, NameTheFileLineAndField) {
  using ft_test::expect_error;
  expect_error([] { ft::parse_smartbody_skeleton("root A\n{ offset 0 1\n}\n", "bad.sk"); }, "bad.sk:3: 'offset': expected a number, got '}'");
  expect_error([] { ft::parse_smartbody_skeleton("root A\n{ channel Swing\n}\n", "bad.sk"); }, "bad.sk:2: channel type 'Swing'");
  expect_error([] { ft::parse_smartbody_skeleton("root A\n{ visgeo x\n}\n", "bad.sk"); }, "bad.sk:2: 'visgeo'");
  expect_error([] { ft::parse_smartbody_skeleton("root A\n{ offset 0 1 0\n", "bad.sk"); }, "never closed");
  expect_error([] { ft::parse_smartbody_motion("SkMotion\nchannels 1\nA Quat\nframes 1\nkt 0 fr 1 2\n", "bad.skm"); },
               "bad.skm:5: frame 0 of 1 has 2 numbers, the channel list needs 3");
  expect_error([] { ft::parse_smartbody_motion("SkMotion\nchannels 1\nA XRot\n", "bad.skm"); }, "bad.skm:3: expected 'JOINT TYPE'");
  expect_error([] { ft::parse_smartbody_motion("SkMotion\nchannels 1\nA XPos\nframes 1\nkt 0 fr 1\nkt 1 fr 2\n", "bad.skm"); },
               "more frames");
  expect_error([] { ft::parse_smartbody_motion("HIERARCHY\n", "bad.skm"); }, "not a SmartBody motion");
}

// Hostile input that native/fuzz/fuzz_smartbody.cc is there to catch (issue 21): each of these once
// ended in something other than an ft::Error.

// A two-line header once made the reader allocate frames × columns (here 10^7 × 3000 doubles, 240 GB)
// before reading a single frame: std::bad_alloc, or the sanitizers' out-of-memory abort.
TEST(SmartBodyHostile, AFramesLineAllocatesOnlyWhatTheFramesHold) {
  std::string skm = "SkMotion\nchannels 1000\n";
  for (int k = 0; k < 1000; ++k) skm += "J" + std::to_string(k) + " Quat\n";
  ft_test::expect_error([&] { ft::parse_smartbody_motion(skm + "frames 10000000\nkt 0 fr 0\n", "huge.skm"); },
                        "frame 0 of 10000000 has 1 numbers, the channel list needs 3000");
}

// One recursion per nesting level: 100,000 levels overflowed the call stack (and the duplicate-name
// check made each level scan every joint before it).
TEST(SmartBodyHostile, NestingBeyondTheLimitIsAnErrorNotAStackOverflow) {
  const auto nested = [](int levels) {
    std::string sk = "root r {\n";
    for (int k = 1; k < levels; ++k) sk += "joint j" + std::to_string(k) + " {\n";
    return sk + std::string(static_cast<std::size_t>(levels), '}') + "\n";
  };
  EXPECT_EQ(ft::parse_smartbody_skeleton(nested(1000), "deep.sk").joints.size(), 1000u);
  ft_test::expect_error([&] { ft::parse_smartbody_skeleton(nested(100000), "deep.sk"); },
                        "deep.sk:1001: joints nested deeper than 1000");
}

}  // namespace
