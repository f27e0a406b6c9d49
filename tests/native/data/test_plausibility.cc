// The plausibility gate: real SMPL-X motion passes with its numbers; each check fails on the damage it
// is there for (NaN, a body lying down, a pelvis teleport, stretched bones, a knee bent forwards); a
// BVH converted through a map that wires the arms to the legs is warned about by default and refused
// under strict, in the summary the CLI prints.
#include "freetalker/data/plausibility.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "freetalker/data/convert_bvh.h"
#include "freetalker/io/smplx_npz.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/motion_features.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;

bool have_shared(const std::string& rel) { return fs::exists(ft_test::shared_path(rel)); }

// 10 s of the real BEAT2 talk at 20 fps, as world joint positions.
ft::Matrix beat2_positions() {
  const ft::MotionClip full = ft::resample(ft::read_smplx_npz(ft_test::shared_path("data/beat2/2_scott_0_1_1.npz")).clip, 20.0);
  ft::MotionClip clip(200, 55, 20.0);
  clip.rotations = full.rotations.topRows(200);
  clip.translation = full.translation.topRows(200);
  return ft::forward_kinematics(ft::Skeleton::smplx_neutral(), clip);
}

bool has_failure(const ft::PlausibilityReport& r, const std::string& needle) {
  for (const auto& f : r.failures)
    if (f.find(needle) != std::string::npos) return true;
  return false;
}

TEST(PlausibilityGate, RealBeat2TalkPassesWithItsNumbers) {
  if (!have_shared("data/beat2/2_scott_0_1_1.npz")) GTEST_SKIP() << "no ../shared/data/beat2";
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::Matrix p = beat2_positions();
  const ft::PlausibilityReport direct = ft::check_plausibility(skel, p);
  EXPECT_TRUE(direct.passed()) << direct.text();
  EXPECT_NEAR(direct.smplx_standing_m, 1.49, 0.02);
  EXPECT_GT(direct.standing_m, 1.4);
  EXPECT_LT(direct.bone_error_m, 1e-9);
  // Through the features, as DatasetWriter runs it: float32 rows decode to the same body.
  ft::MotionClip clip = ft::resample(ft::read_smplx_npz(ft_test::shared_path("data/beat2/2_scott_0_1_1.npz")).clip, 20.0);
  const ft::PlausibilityReport features = ft::check_feature_plausibility(skel, ft::encode_features(skel, clip).cast<float>());
  EXPECT_TRUE(features.passed()) << features.text();
  EXPECT_LT(features.bone_error_m, 1e-4);
  EXPECT_NE(features.numbers().find("standing 1.4"), std::string::npos) << features.numbers();
}

TEST(PlausibilityGate, EachCheckFailsOnItsDamage) {
  if (!have_shared("data/beat2/2_scott_0_1_1.npz")) GTEST_SKIP() << "no ../shared/data/beat2";
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::Matrix good = beat2_positions();

  ft::Matrix nan = good;
  nan(17, 40) = std::nan("");
  EXPECT_TRUE(has_failure(ft::check_plausibility(skel, nan), "not finite"));

  // Lying on its back: (x, y, z) → (x, −z, y) about the pelvis height, as a Z-up file read as Y up.
  ft::Matrix lying = good;
  for (int t = 0; t < good.rows(); ++t)
    for (int j = 0; j < 55; ++j) lying(t, 3 * j + 1) = -good(t, 3 * j + 2), lying(t, 3 * j + 2) = good(t, 3 * j + 1);
  const ft::PlausibilityReport down = ft::check_plausibility(skel, lying);
  EXPECT_TRUE(has_failure(down, "standing")) << down.text();
  EXPECT_LT(down.standing_m, 0.5);

  // The whole body jumps 2 m sideways between two frames (40 m/s).
  ft::Matrix teleport = good;
  for (int t = 100; t < good.rows(); ++t)
    for (int j = 0; j < 55; ++j) teleport(t, 3 * j) += 2.0;
  const ft::PlausibilityReport jump = ft::check_plausibility(skel, teleport);
  EXPECT_TRUE(has_failure(jump, "pelvis moves at 40.")) << jump.text();
  EXPECT_TRUE(has_failure(jump, "m/s (limit 25.0)")) << jump.text();

  // Every joint 10 % further from the pelvis: bones 1–6 cm too long (another skeleton's positions).
  ft::Matrix stretched = good;
  for (int t = 0; t < good.rows(); ++t)
    for (int j = 0; j < 55; ++j)
      for (int k : {0, 1, 2}) stretched(t, 3 * j + k) = good(t, k) + 1.1 * (good(t, 3 * j + k) - good(t, k));
  EXPECT_TRUE(has_failure(ft::check_plausibility(skel, stretched), "off SMPL-X's length"));

  // The left shin swung 60° forward of the thigh in every frame (knee rotated the wrong way round).
  ft::Matrix knee = good;
  for (int t = 0; t < good.rows(); ++t) {
    const ft::Vec3 left = (ft::joint_at(good, t, 1) - ft::joint_at(good, t, 2)).normalized();
    const ft::Vec3 k = ft::joint_at(good, t, 4);
    const Eigen::AngleAxisd forward(-M_PI / 3, left);  // about the left axis, negative: the shin tips forward
    for (int j : {7, 10}) knee.row(t).segment<3>(3 * j) = (k + forward * (ft::joint_at(good, t, j) - k)).transpose();
  }
  const ft::PlausibilityReport bent = ft::check_plausibility(skel, knee);
  EXPECT_TRUE(has_failure(bent, "wrong way")) << bent.text();
  EXPECT_GT(bent.backward_knee_fraction, 0.9);  // all but the frames whose knee was already bent > 30°

  ft::MatrixF rows = ft::MatrixF::Zero(5, 659);  // all-zero rotations do not decode
  EXPECT_TRUE(has_failure(ft::check_feature_plausibility(skel, rows), "do not decode"));
}

TEST(PlausibilityGate, LimitsAreChecked) {
  ft::PlausibilityLimits limits;
  limits.max_joint_speed_mps = 0;
  ft_test::expect_error([&] { limits.validate(); }, "max_joint_speed_mps");
  ft::PlausibilityLimits fraction;
  fraction.max_backward_knee_fraction = 2;
  ft_test::expect_error([&] { fraction.validate(); }, "max_backward_knee_fraction");
  ft_test::expect_error([&] { ft::check_plausibility(ft::Skeleton::smplx_neutral(), ft::Matrix::Zero(3, 66)); }, "165");
}

// A user's map file: right for CMU's cgspeed names (01_01: LeftUpLeg, LeftArm, ...), but on 100STYLE's
// rig (which has none of those) its second names wire the arms to the legs and the legs to the arms.
constexpr const char* kArmsForLegs = R"(pelvis Hips
left_hip LeftUpLeg LeftShoulder
right_hip RightUpLeg RightShoulder
spine1 LowerBack Chest
spine2 Spine Chest3
spine3 Spine1 Chest4
left_knee LeftLeg LeftElbow
right_knee RightLeg RightElbow
left_ankle LeftFoot LeftWrist
right_ankle RightFoot RightWrist
neck Neck
head Head
left_shoulder LeftArm LeftHip
right_shoulder RightArm RightHip
left_elbow LeftForeArm LeftKnee
right_elbow RightForeArm RightKnee
left_wrist LeftHand LeftAnkle
right_wrist RightHand RightAnkle
)";

TEST(PlausibilityGate, ArmsMappedToLegsAreWarnedAboutAndRefusedUnderStrict) {
  if (!have_shared("data/100style/Angry_FW.bvh")) GTEST_SKIP() << "no ../shared/data/100style";
  const fs::path scratch = ft_test::scratch_dir();
  std::ofstream(scratch / "arms_for_legs.txt") << kArmsForLegs;
  ft::BvhConvertOptions bvh;
  bvh.bone_map = (scratch / "arms_for_legs.txt").string();
  ft::ConvertOptions options;
  options.output = (scratch / "warned").string();
  const std::string file = ft_test::shared_path("data/100style/Angry_FW.bvh");
  const ft::ConvertSummary warned = ft::convert_bvh({file}, bvh, options);
  ASSERT_EQ(warned.clips, 1);  // kept...
  ASSERT_EQ(warned.plausibility.size(), 1u);
  const ft::PlausibilityReport& gate = warned.plausibility[0];
  EXPECT_FALSE(gate.passed());
  std::printf("[ gate ] arms mapped to legs: %s\n", gate.text().c_str());
  EXPECT_TRUE(has_failure(gate, "wrong way")) << gate.text();  // knees bend where the elbows do
  EXPECT_GT(gate.backward_knee_fraction, 0.3);
  const std::string text = warned.text();  // ...and listed with its numbers
  EXPECT_NE(text.find("plausibility gate: 0 passed, 1 failed"), std::string::npos) << text;
  EXPECT_NE(text.find("WARN Angry_FW: "), std::string::npos) << text;
  EXPECT_NE(text.find("map problem: left_shoulder ← LeftHip does not hang below"), std::string::npos) << text;

  options.output = (scratch / "strict").string();
  options.strict = true;
  ft_test::expect_error([&] { ft::convert_bvh({file}, bvh, options); }, "implausible motion, refused (--strict): standing");
  EXPECT_FALSE(fs::exists(scratch / "strict" / "dataset.json"));
}

TEST(PlausibilityGate, StrictKeepsPlausibleClipsAndSkipsTheRest) {
  if (!have_shared("data/cmu/01_01.bvh") || !have_shared("data/100style/Angry_FW.bvh")) GTEST_SKIP() << "no ../shared/data";
  const fs::path scratch = ft_test::scratch_dir();
  std::ofstream(scratch / "arms_for_legs.txt") << kArmsForLegs;
  ft::ConvertOptions options;
  options.output = (scratch / "data").string();
  options.strict = true;
  ft::BvhConvertOptions bvh;
  bvh.bone_map = (scratch / "arms_for_legs.txt").string();
  const ft::ConvertSummary s = ft::convert_bvh(
      {ft_test::shared_path("data/cmu/01_01.bvh"), ft_test::shared_path("data/100style/Angry_FW.bvh")}, bvh, options);
  EXPECT_EQ(s.clips, 1);
  ASSERT_EQ(s.plausibility.size(), 1u);
  EXPECT_EQ(s.plausibility[0].clip, "01_01");
  EXPECT_TRUE(s.plausibility[0].passed()) << s.plausibility[0].text();
  ASSERT_EQ(s.skipped.size(), 1u);
  EXPECT_NE(s.skipped[0].file.find("Angry_FW.bvh"), std::string::npos);
  EXPECT_NE(s.skipped[0].reason.find("implausible motion, refused (--strict)"), std::string::npos) << s.skipped[0].reason;
  EXPECT_NE(s.text().find("plausibility gate: 1 passed, 0 failed"), std::string::npos) << s.text();
}

}  // namespace
