// BVH reader/writer tests. Expected joint positions of the real files come from an independent numpy
// forward kinematics (whitespace split, 3×3 matrices multiplied in channel order, frame 0):
//   01_01 LeftToeBase (11.5261, 0.9853, −14.158), RightToeBase (7.2594, 0.6712, −14.1174), Head y 25.4613
//   131_01 LeftToe (8.8548, 1.3321, −33.4942), RightToe (3.2943, 1.0968, −32.1379)
//   BEAT 10_kieks Head (1.4298, 66.8577, −1.9117), LeftToeBaseEnd (5.5831, −84.304, 13.3779)
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>

#include "freetalker/base/error.h"
#include "freetalker/io/bvh.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/rotations.h"
#include "test_support.h"

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

std::string slurp(const std::string& path) {
  std::ostringstream s;
  s << std::ifstream(path, std::ios::binary).rdbuf();
  return s.str();
}

// The count on the file's own "Frames:" line, found without the parser.
long frames_line_value(const std::string& path) {
  const std::string text = slurp(path);
  return std::strtol(text.c_str() + text.find("Frames:") + 7, nullptr, 10);
}

ft::Vec3 world(const ft::BvhFile& bvh, const ft::Matrix& positions, int t, const std::string& name) {
  const int j = bvh.index_of(name);
  EXPECT_GE(j, 0) << name;
  return ft::joint_at(positions, t, std::max(j, 0));
}

void expect_near3(const ft::Vec3& a, const ft::Vec3& b, double tol) {
  EXPECT_LE((a - b).cwiseAbs().maxCoeff(), tol) << a.transpose() << " vs " << b.transpose();
}

const std::string kRootChannels = "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation";

// A two-joint file (9 channels) with `root_channels` on the root and `motion` after the hierarchy.
std::string small_bvh(const std::string& root_channels = kRootChannels,
                      const std::string& motion = "MOTION\nFrames: 2\nFrame Time: 0.05\n1 2 3 10 20 30 5 6 7\n0 0 0 0 0 0 0 0 0\n") {
  return "HIERARCHY\nROOT hips\n{\n\tOFFSET 0 1 0\n\t" + root_channels +
         "\n\tJOINT chest\n\t{\n\t\tOFFSET 0 0.5 0\n\t\tCHANNELS 3 Xrotation Yrotation Zrotation\n"
         "\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 0.2 0\n\t\t}\n\t}\n}\n" + motion;
}

TEST(BvhRead, Cmu0101) {
  const std::string path = ft_test::shared_path("data/cmu/01_01.bvh");
  const ft::BvhFile bvh = ft::read_bvh(path);
  EXPECT_EQ(bvh.joints.size(), 31u);
  EXPECT_EQ(bvh.num_frames(), frames_line_value(path));
  EXPECT_EQ(bvh.num_frames(), 2752);
  EXPECT_EQ(bvh.num_channels(), 6 + 30 * 3);
  EXPECT_DOUBLE_EQ(bvh.frame_time, 0.0083333);
  EXPECT_EQ(bvh.joints[0].name, "Hips");
  EXPECT_EQ(bvh.joints[bvh.index_of("LeftToeBase")].parent, bvh.index_of("LeftFoot"));
  EXPECT_TRUE(bvh.joints[bvh.index_of("LeftToeBase")].has_end_site);
  const ft::Matrix p = ft::bvh_world_positions(bvh);
  ASSERT_EQ(p.cols(), 3 * 31);
  expect_near3(world(bvh, p, 0, "LeftToeBase"), {11.5261, 0.9853, -14.158}, 1e-3);
  expect_near3(world(bvh, p, 0, "RightToeBase"), {7.2594, 0.6712, -14.1174}, 1e-3);
  // Feet on the ground: the lowest joint is within a few % of the ~25-unit body height.
  double lowest = 1e9;
  for (int j = 0; j < 31; ++j) lowest = std::min(lowest, p(0, 3 * j + 1));
  EXPECT_GT(lowest, -0.5);
  EXPECT_LT(lowest, 1.5);
  EXPECT_GT(world(bvh, p, 0, "Head").y(), 20.0);
}

TEST(BvhRead, Cmu13101WithCrlf) {
  const std::string path = ft_test::shared_path("data/cmu/131_01.bvh");
  ASSERT_NE(slurp(path).find('\r'), std::string::npos);
  const ft::BvhFile bvh = ft::read_bvh(path);
  EXPECT_EQ(bvh.joints.size(), 31u);
  EXPECT_EQ(bvh.num_frames(), frames_line_value(path));
  EXPECT_EQ(bvh.num_frames(), 994);
  EXPECT_NEAR(1.0 / bvh.frame_time, 120.0, 1e-2);
  const ft::Matrix p = ft::bvh_world_positions(bvh);
  expect_near3(world(bvh, p, 0, "LeftToe"), {8.8548, 1.3321, -33.4942}, 1e-3);
  expect_near3(world(bvh, p, 0, "RightToe"), {3.2943, 1.0968, -32.1379}, 1e-3);
}

TEST(BvhRead, BeatExcerpt) {
  const std::string path = ft_test::shared_path("data/beat/bvh_excerpt/10_kieks_0_96_96_1.bvh");
  const ft::BvhFile bvh = ft::read_bvh(path);
  EXPECT_EQ(bvh.joints.size(), 75u);
  EXPECT_EQ(bvh.num_frames(), 39);
  EXPECT_EQ(bvh.num_frames(), frames_line_value(path));
  EXPECT_DOUBLE_EQ(bvh.frame_time, 0.008333);
  const ft::Matrix p = ft::bvh_world_positions(bvh);
  expect_near3(world(bvh, p, 0, "Head"), {1.4298, 66.8577, -1.9117}, 1e-3);
  expect_near3(world(bvh, p, 0, "LeftToeBaseEnd"), {5.5831, -84.304, 13.3779}, 1e-3);
}

TEST(BvhRead, ChannelsComposeInFileOrder) {
  const ft::BvhFile bvh = ft::parse_bvh(small_bvh(), "small.bvh");
  using Eigen::AngleAxisd;
  const ft::Quat root_expected(AngleAxisd(10 * kDeg, ft::Vec3::UnitZ()) * AngleAxisd(20 * kDeg, ft::Vec3::UnitX()) *
                               AngleAxisd(30 * kDeg, ft::Vec3::UnitY()));
  const ft::Quat chest_expected(AngleAxisd(5 * kDeg, ft::Vec3::UnitX()) * AngleAxisd(6 * kDeg, ft::Vec3::UnitY()) *
                                AngleAxisd(7 * kDeg, ft::Vec3::UnitZ()));
  EXPECT_LT(ft::angle_between(bvh.local_rotation(0, 0), root_expected), 1e-12);
  EXPECT_LT(ft::angle_between(bvh.local_rotation(0, 1), chest_expected), 1e-12);
  expect_near3(bvh.local_translation(0, 0), {1, 2, 3}, 0);   // position channels replace the offset
  expect_near3(bvh.local_translation(0, 1), {0, 0.5, 0}, 0);  // no position channels: the offset
  const ft::Matrix p = ft::bvh_world_positions(bvh);
  expect_near3(ft::joint_at(p, 0, 1), ft::Vec3(1, 2, 3) + root_expected * ft::Vec3(0, 0.5, 0), 1e-12);
  EXPECT_THROW(bvh.local_rotation(2, 0), ft::Error);
  EXPECT_THROW(bvh.local_rotation(0, 2), ft::Error);
}

TEST(BvhRead, ThreeChannelRootAndOddLayout) {
  // Position-only root, lower-case keywords, CRLF, spaces, '{' on the name line, a named End Site,
  // a joint name with a space and a blank line between frames.
  const std::string text =
      "hierarchy\r\nroot Hips {\r\n  offset 0 0 0\r\n  channels 3 Xposition Yposition Zposition\r\n"
      "  joint Left Arm\r\n  {\r\n offset 1 0 0\r\n channels 3 Yrotation Xrotation Zrotation\r\n"
      "  end site tip\r\n  {\r\n offset 1 0 0\r\n  }\r\n  }\r\n}\r\nmotion\r\nframes: 2\r\nframe time: .5\r\n"
      "1 2 3 90 0 0\r\n\r\n+4 5 6 -0 0 0\r\n";
  const ft::BvhFile bvh = ft::parse_bvh(text, "odd.bvh");
  ASSERT_EQ(bvh.joints.size(), 2u);
  EXPECT_EQ(bvh.joints[0].name, "Hips");
  EXPECT_EQ(bvh.joints[1].name, "Left Arm");
  EXPECT_TRUE(bvh.joints[1].has_end_site);
  EXPECT_EQ(bvh.num_frames(), 2);
  EXPECT_EQ(bvh.motion(1, 0), 4.0);
  EXPECT_DOUBLE_EQ(bvh.frame_time, 0.5);
  const ft::Quat about_y(Eigen::AngleAxisd(90 * kDeg, ft::Vec3::UnitY()));
  EXPECT_LT(ft::angle_between(bvh.local_rotation(0, 1), about_y), 1e-12);
}

TEST(BvhRoundTrip, CmuWriteThenReadIsIdentical) {
  const ft::BvhFile original = ft::read_bvh(ft_test::shared_path("data/cmu/01_01.bvh"));
  const std::string path = (ft_test::scratch_dir() / "01_01_copy.bvh").string();
  ft::write_bvh(path, original);
  const ft::BvhFile back = ft::read_bvh(path);
  ASSERT_EQ(back.joints.size(), original.joints.size());
  for (size_t j = 0; j < back.joints.size(); ++j) {
    const ft::BvhJoint &a = back.joints[j], &b = original.joints[j];
    EXPECT_TRUE(a.name == b.name && a.parent == b.parent && a.offset == b.offset && a.channels == b.channels &&
                a.channel_offset == b.channel_offset && a.has_end_site == b.has_end_site && a.end_site == b.end_site)
        << b.name;
  }
  EXPECT_EQ(back.frame_time, original.frame_time);
  EXPECT_TRUE(back.motion == original.motion);
  EXPECT_EQ(ft::format_bvh(back), ft::format_bvh(original));
  // Atomic write: nothing but the target is left in the folder.
  int entries = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(std::filesystem::path(path).parent_path()))
    ++entries;
  EXPECT_EQ(entries, 1);
  EXPECT_THROW(ft::write_bvh("/nonexistent-folder/x.bvh", original), ft::Error);
}

TEST(BvhRoundTrip, WriterNestsJointsListedOutOfDepthFirstOrder) {
  ft::BvhFile bvh = ft::parse_bvh(small_bvh(), "small.bvh");
  // hips → {chest → hand, arm}, but listed hips, chest, arm, hand: the writer must nest hand in chest.
  bvh.joints.push_back({"arm", 0, ft::Vec3(0.3, 0, 0), {ft::BvhChannel::Zrotation}, 9});
  bvh.joints.push_back({"hand", 1, ft::Vec3(0.3, 0, 0), {ft::BvhChannel::Zrotation}, 10});  // chest's child
  bvh.motion.conservativeResize(Eigen::NoChange, 11);
  bvh.motion.col(9).setConstant(15.0);
  bvh.motion.col(10).setConstant(-25.0);
  const ft::BvhFile back = ft::parse_bvh(ft::format_bvh(bvh), "nested.bvh");
  const ft::Matrix before = ft::bvh_world_positions(bvh), after = ft::bvh_world_positions(back);
  for (const char* name : {"hips", "chest", "arm", "hand"}) {
    expect_near3(world(back, after, 0, name), world(bvh, before, 0, name), 1e-12);
  }
}

ft::MotionClip random_clip(const ft::Skeleton& skeleton, int frames, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  ft::MotionClip clip(frames, skeleton.num_joints(), 20.0);
  for (int t = 0; t < frames; ++t) {
    for (int j = 0; j < skeleton.num_joints(); ++j) {
      clip.set_rotation(t, j, ft::Quat(normal(rng), normal(rng), normal(rng), normal(rng)).normalized());
    }
    clip.translation.row(t) << normal(rng), 0.3 * normal(rng), normal(rng);
  }
  return clip;
}

void expect_clip_round_trip(const ft::Skeleton& skeleton, const ft::MotionClip& clip, ft::BvhRotationOrder order,
                            const std::string& path) {
  ft::write_smplx_bvh(path, skeleton, clip, order);
  const ft::BvhFile bvh = ft::read_bvh(path);
  const ft::MotionClip back = ft::smplx_clip_from_bvh(bvh, skeleton);
  ASSERT_EQ(back.frames(), clip.frames());
  ASSERT_EQ(back.joints(), clip.joints());
  EXPECT_EQ(back.fps, clip.fps);
  double worst_angle = 0.0;
  for (int t = 0; t < clip.frames(); ++t) {
    for (int j = 0; j < clip.joints(); ++j)
      worst_angle = std::max(worst_angle, ft::angle_between(back.rotation(t, j), clip.rotation(t, j)));
  }
  const double worst_translation = (back.translation - clip.translation).cwiseAbs().maxCoeff();
  EXPECT_LT(worst_angle, 1e-4);
  EXPECT_LT(worst_translation, 1e-6);
  // The file's own kinematics put every joint where SMPL-X forward kinematics does.
  const ft::Matrix fk = ft::forward_kinematics(skeleton, clip), from_file = ft::bvh_world_positions(bvh);
  double worst_position = 0.0;
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    const int k = bvh.index_of(skeleton.names[j]);
    for (int t = 0; t < clip.frames(); ++t)
      worst_position = std::max(worst_position, (ft::joint_at(from_file, t, k) - ft::joint_at(fk, t, j)).norm());
  }
  EXPECT_LT(worst_position, 1e-5);
  std::printf("BVH round trip: rotation %.2g rad, translation %.2g m, FK %.2g m\n", worst_angle, worst_translation,
              worst_position);
}

TEST(BvhSmplx, HierarchyFollowsTheSkeleton) {
  const ft::Skeleton skeleton = ft::Skeleton::smplx_neutral();
  ft::MotionClip clip = random_clip(skeleton, 3, 7);
  clip.fps = 30.0;
  const ft::BvhFile bvh = ft::smplx_bvh(skeleton, clip, ft::BvhRotationOrder::ZXY);
  ASSERT_EQ(bvh.joints.size(), 55u);
  EXPECT_EQ(bvh.joints[0].name, "pelvis");
  EXPECT_DOUBLE_EQ(bvh.frame_time, 1.0 / 30.0);
  using C = ft::BvhChannel;
  EXPECT_EQ(bvh.joints[0].channels,
            (std::vector<C>{C::Xposition, C::Yposition, C::Zposition, C::Zrotation, C::Xrotation, C::Yrotation}));
  expect_near3(bvh.joints[0].offset, skeleton.rest_position(0), 0);
  for (const ft::BvhJoint& joint : bvh.joints) {
    const int j = skeleton.index_of(joint.name);
    expect_near3(joint.offset, skeleton.offset(j), 0);
    if (j > 0) {
      EXPECT_EQ(bvh.joints[joint.parent].name, skeleton.names[skeleton.parents[j]]);
      EXPECT_EQ(joint.channels, (std::vector<C>{C::Zrotation, C::Xrotation, C::Yrotation}));
    }
    bool has_children = false;
    for (const ft::BvhJoint& other : bvh.joints) has_children |= other.parent >= 0 && &bvh.joints[other.parent] == &joint;
    EXPECT_EQ(joint.has_end_site, !has_children) << joint.name;
  }
  for (int axis = 0; axis < 3; ++axis)
    EXPECT_NEAR(bvh.motion(1, axis), skeleton.rest(0, axis) + clip.translation(1, axis), 1e-6);
  EXPECT_EQ(ft::smplx_bvh(skeleton, clip, ft::BvhRotationOrder::XYZ).joints[3].channels,
            (std::vector<C>{C::Xrotation, C::Yrotation, C::Zrotation}));
}

TEST(BvhSmplx, RandomClipRoundTripsZxyAndXyz) {
  const ft::Skeleton skeleton = ft::Skeleton::smplx_neutral();
  const ft::MotionClip clip = random_clip(skeleton, 40, 20240611);
  const auto dir = ft_test::scratch_dir();
  expect_clip_round_trip(skeleton, clip, ft::BvhRotationOrder::ZXY, (dir / "zxy.bvh").string());
  expect_clip_round_trip(skeleton, clip, ft::BvhRotationOrder::XYZ, (dir / "xyz.bvh").string());
}

TEST(BvhSmplx, GimbalLockRoundTrips) {
  const ft::Skeleton skeleton = ft::Skeleton::smplx_neutral();
  const auto dir = ft_test::scratch_dir();
  // Middle axis at ±90° (and a hair off it), where the outer two angles trade off.
  const double middles[] = {90.0, -90.0, 90.0 - 1e-7, -90.0 + 1e-9, 89.999, 90.0 + 1e-6};
  for (auto order : {ft::BvhRotationOrder::ZXY, ft::BvhRotationOrder::XYZ}) {
    const ft::Vec3 first = order == ft::BvhRotationOrder::ZXY ? ft::Vec3::UnitZ() : ft::Vec3::UnitX();
    const ft::Vec3 middle = order == ft::BvhRotationOrder::ZXY ? ft::Vec3::UnitX() : ft::Vec3::UnitY();
    const ft::Vec3 last = order == ft::BvhRotationOrder::ZXY ? ft::Vec3::UnitY() : ft::Vec3::UnitZ();
    ft::MotionClip clip(6, skeleton.num_joints(), 20.0);
    for (int t = 0; t < 6; ++t) {
      for (int j = 0; j < skeleton.num_joints(); ++j) {
        const double a = (j * 37 % 360 - 180) * kDeg, c = (j * 53 % 360 - 180) * kDeg;
        clip.set_rotation(t, j, ft::Quat(Eigen::AngleAxisd(a, first) * Eigen::AngleAxisd(middles[t] * kDeg, middle) *
                                         Eigen::AngleAxisd(c, last)));
      }
    }
    expect_clip_round_trip(skeleton, clip, order, (dir / "gimbal.bvh").string());
  }
}

TEST(BvhSmplx, MismatchedSkeletonsAreErrors) {
  const ft::Skeleton skeleton = ft::Skeleton::smplx_neutral();
  try {
    ft::smplx_clip_from_bvh(ft::read_bvh(ft_test::shared_path("data/cmu/01_01.bvh")), skeleton);
    FAIL() << "expected ft::Error";
  } catch (const ft::Error& e) {
    EXPECT_NE(std::string(e.what()).find("pelvis, left_hip"), std::string::npos) << e.what();
  }
  ft::BvhFile bvh = ft::smplx_bvh(skeleton, random_clip(skeleton, 2, 3));
  bvh.joints[bvh.index_of("left_wrist")].name = "left_hand";
  EXPECT_THROW(ft::smplx_clip_from_bvh(bvh, skeleton), ft::Error);
  const ft::MotionClip wrong_joints(2, 22, 20.0);
  EXPECT_THROW(ft::smplx_bvh(skeleton, wrong_joints), ft::Error);
}

// Writes a known SMPL-X clip (60 frames at 30 fps, waving right arm) for tests/blender/run_blender_tests.sh.
TEST(BvhSmplx, WritesFileForBlender) {
  const char* out = std::getenv("FT_BLENDER_BVH_OUT");
  if (out == nullptr || *out == '\0') GTEST_SKIP() << "FT_BLENDER_BVH_OUT not set";
  const ft::Skeleton skeleton = ft::Skeleton::smplx_neutral();
  ft::MotionClip clip(60, skeleton.num_joints(), 30.0);
  for (int t = 0; t < 60; ++t) {
    const double phase = 2.0 * 3.14159265358979323846 * t / 30.0;
    clip.set_rotation(t, skeleton.index_of("right_shoulder"), ft::quat_from_axis_angle({0, 0, 1.2 + 0.3 * std::sin(phase)}));
    clip.set_rotation(t, skeleton.index_of("right_elbow"), ft::quat_from_axis_angle({0, 0.8 * std::sin(phase), 0}));
    clip.translation.row(t) << 0.0, 0.0, 0.01 * t;
  }
  ft::write_smplx_bvh(out, skeleton, clip);
  EXPECT_EQ(ft::read_bvh(out).num_frames(), 60);
}

// Each malformed input must throw ft::Error naming the file label (and the line, "label:N:").
void expect_bad(const std::string& text, const std::string& fragment) {
  try {
    ft::parse_bvh(text, "bad.bvh");
    ADD_FAILURE() << "no error for input expecting '" << fragment << "'";
  } catch (const ft::Error& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind("bad.bvh:", 0), 0u) << message;
    EXPECT_NE(message.find(fragment), std::string::npos) << message;
  }
}

const std::string kMotionHeader = "MOTION\nFrames: 1\nFrame Time: 0.05\n";

TEST(BvhMalformed, StructuralErrors) {
  expect_bad("", "empty");
  expect_bad(" \n\t\r\n", "empty");
  expect_bad("ROOT x", "HIERARCHY");
  expect_bad(small_bvh().substr(0, small_bvh().find("MOTION")), "MOTION");
  expect_bad(small_bvh().substr(0, small_bvh().find("\t\tEnd Site")), "unbalanced braces");
  expect_bad(small_bvh(kRootChannels, "}\n" + kMotionHeader),
             "unbalanced braces");
  expect_bad(small_bvh(kRootChannels,
                       "ROOT b\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\n" + kMotionHeader),
             "more than one ROOT");
  expect_bad(small_bvh("CHANNELS 3 Xposition Yposition Wrotation"), "unknown channel 'Wrotation'");
  expect_bad(small_bvh("CHANNELS 7 Xposition Yposition Zposition Zrotation Xrotation Yrotation Xrotation"), "0 to 6");
  expect_bad(small_bvh("OFFSET 1 1 1"), "second OFFSET");
  expect_bad("HIERARCHY\nROOT a\n{\nCHANNELS 1 Xrotation\n}\n" + kMotionHeader + "0\n", "no OFFSET");
  expect_bad("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 0\n}\n" + kMotionHeader + "\n", "no channels");
  expect_bad("HIERARCHY\nROOT\n{\n", "without a name");
  expect_bad("HIERARCHY\nROOT a{{\n", "ends in '{'");  // would not survive a write
  expect_bad(small_bvh().replace(small_bvh().find("End Site"), 8, "End Sites"), "expected 'End Site'");
}

TEST(BvhMalformed, MotionErrors) {
  const std::string header = "MOTION\nFrames: 2\nFrame Time: 0.05\n";
  const std::string long_frame = "1.000 2.000 3.000 4.000 5.000 6.000 7.000 8.000 9.000\n";
  expect_bad(small_bvh(kRootChannels, header + long_frame), "truncated: Frames: says 2 but only 1");
  expect_bad(small_bvh(kRootChannels, header + "1 2 3 4 5 6 7 8 9 10\n1 2 3 4 5 6 7 8 9\n"), "more than 9 values");
  expect_bad(small_bvh(kRootChannels, header + "1 2 3 4 5 6 7 8\n1 2 3 4 5 6 7 8 9\n"), "has 8 values, expected 9");
  expect_bad(small_bvh(kRootChannels, header + "1 2 3 4 5 6 7 8 9\n1 2 3 4 5 6 7 8 9\n1 2 3 4 5 6 7 8 9\n"), "more frame lines");
  expect_bad(small_bvh(kRootChannels, header + "1 2 3 4 5 6 7 8 9\n1 2 3 4 5 1.2.3 7 8 9\n"), "bad number '1.2.3'");
  expect_bad(small_bvh(kRootChannels, header + "1 2 3 4 5 6 7 8 9\n1 2 3 4 5 abc 7 8 9\n"), "bad number 'abc'");
  expect_bad(small_bvh(kRootChannels, header + "1 2 3 nan 5 6 7 8 9\n1 2 3 4 5 6 7 8 9\n"), "non-finite");
  expect_bad(small_bvh(kRootChannels, header + "1 2 3 -inf 5 6 7 8 9\n1 2 3 4 5 6 7 8 9\n"), "non-finite");
  expect_bad(small_bvh(kRootChannels, header + "1 2 3 1e999 5 6 7 8 9\n1 2 3 4 5 6 7 8 9\n"), "out of range");
  expect_bad(small_bvh(kRootChannels, "MOTION\nFrames: 1\nFrame Time: 0\n1 2 3 4 5 6 7 8 9\n"), "Frame Time must be positive");
  expect_bad(small_bvh(kRootChannels, "MOTION\nFrames: 1\nFrame Time: -0.1\n1 2 3 4 5 6 7 8 9\n"), "positive");
  expect_bad(small_bvh(kRootChannels, "MOTION\nFrames: -1\nFrame Time: 0.1\n"), "negative frame count");
  expect_bad(small_bvh(kRootChannels, "MOTION\nFrames: x\nFrame Time: 0.1\n"), "whole number");
  expect_bad(small_bvh(kRootChannels, "MOTION\nFrame Time: 0.1\n"), "Frames:");
  expect_bad(small_bvh(kRootChannels, "MOTION\nFrames: 999999999999\nFrame Time: 0.05\n"), "remaining bytes");
  expect_bad(small_bvh(kRootChannels, "MOTION\nFrames: 1000000\nFrame Time: 0.05\n1 2 3 4 5 6 7 8 9\n"), "truncated file?");
  // The line number points at the bad frame: lines 16-18 are the MOTION header, 19-20 the frames.
  expect_bad(small_bvh(kRootChannels, header + "1 2 3 4 5 6 7 8 9\n1 2 3 4 5 6 7 8 x\n"), "bad.bvh:20:");
}

TEST(BvhMalformed, DeepNestingIsAnErrorNotAStackOverflow) {
  std::string text = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n";
  for (int i = 0; i < 100000; ++i) text += "JOINT j\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n";
  expect_bad(text, "nested deeper than 1000");
}

TEST(BvhMalformed, MissingFileNamesIt) {
  try {
    ft::read_bvh("/nonexistent/missing.bvh");
    FAIL() << "expected ft::Error";
  } catch (const ft::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/missing.bvh"), std::string::npos);
  }
}

TEST(BvhMalformed, WideFlatHierarchyParsesQuickly) {
  // 30000 sibling joints and 30 frames: linear work; a quadratic parser would take minutes here.
  std::string text = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n";
  for (int i = 0; i < 30000; ++i) text += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 1 0\nCHANNELS 1 Zrotation\n}\n";
  text += "}\nMOTION\nFrames: 30\nFrame Time: 0.1\n";
  std::string line = "1 2 3";
  for (int i = 0; i < 30000; ++i) line += " 0.5";
  for (int t = 0; t < 30; ++t) text += line + "\n";
  const ft::BvhFile bvh = ft::parse_bvh(text, "wide.bvh");
  EXPECT_EQ(bvh.num_channels(), 30003);
  EXPECT_EQ(ft::bvh_world_positions(bvh).cols(), 3 * 30001);
}

}  // namespace
