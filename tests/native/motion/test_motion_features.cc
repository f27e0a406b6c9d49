#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "freetalker/base/error.h"
#include "freetalker/io/smplx_npz.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/motion/rotations.h"
#include "test_support.h"

namespace {

using L = ft::FeatureLayout;

struct RoundTripError {
  double max_position_m = 0, max_rotation_rad = 0;
};

// Compares the decoded motion with the input moved into the canonical frame, frames 0..T−2.
RoundTripError round_trip(const ft::Skeleton& s, const ft::MotionClip& clip, bool through_float32 = false) {
  ft::Canonicalization canon;
  ft::Matrix feats = ft::encode_features(s, clip, &canon);
  if (through_float32) feats = feats.cast<float>().cast<double>();  // as stored in .npy files and models
  EXPECT_EQ(feats.rows(), clip.frames() - 1);
  EXPECT_EQ(feats.cols(), 659);
  const ft::DecodedMotion back = ft::decode_features(s, feats, clip.fps);
  const ft::MotionClip expected = ft::canonicalize(s, clip, canon);
  const ft::Matrix p_expected = ft::forward_kinematics(s, expected);
  const ft::Matrix p_decoded = ft::forward_kinematics(s, back.clip);
  RoundTripError e;
  for (int t = 0; t < back.clip.frames(); ++t)
    for (int j = 0; j < 55; ++j) {
      e.max_position_m = std::max(e.max_position_m, (ft::joint_at(p_expected, t, j) - ft::joint_at(p_decoded, t, j)).norm());
      e.max_position_m = std::max(e.max_position_m, (ft::joint_at(p_expected, t, j) - ft::joint_at(back.positions, t, j)).norm());
      e.max_rotation_rad = std::max(e.max_rotation_rad, ft::angle_between(expected.rotation(t, j), back.clip.rotation(t, j)));
    }
  return e;
}

// A walk in a curve with swinging limbs, turning 3/4 of a circle, standing on the ground.
ft::MotionClip synthetic_walk(int frames) {
  ft::MotionClip clip(frames, 55, 20.0);
  std::mt19937 rng(7);
  std::normal_distribution<double> jitter(0.0, 0.05);
  for (int t = 0; t < frames; ++t) {
    const double phase = t * 0.3, yaw = 1.5 * M_PI * t / frames + 0.7;
    clip.set_rotation(t, 0, ft::quat_about_y(yaw) * ft::quat_from_axis_angle({0.05 * std::sin(phase), 0, 0}));
    clip.set_rotation(t, 1, ft::quat_from_axis_angle({0.4 * std::sin(phase), 0, 0.05}));
    clip.set_rotation(t, 2, ft::quat_from_axis_angle({-0.4 * std::sin(phase), 0, -0.05}));
    clip.set_rotation(t, 4, ft::quat_from_axis_angle({0.3 + 0.3 * std::cos(phase), 0, 0}));
    clip.set_rotation(t, 16, ft::quat_from_axis_angle({0, 0.2, -1.2 + 0.2 * std::sin(phase)}));
    for (int j = 25; j < 55; ++j) clip.set_rotation(t, j, ft::quat_from_axis_angle({jitter(rng), jitter(rng), jitter(rng)}));
    clip.translation.row(t) << 2.0 * std::sin(yaw), 0.35 + 0.02 * std::sin(2 * phase), 2.0 * std::cos(yaw);
  }
  return clip;
}

TEST(MotionFeatures, SyntheticRoundTripIsExact) {
  const ft::Skeleton s = ft::Skeleton::smplx_neutral();
  const RoundTripError e = round_trip(s, synthetic_walk(120));
  EXPECT_LT(e.max_position_m, 1e-9);
  EXPECT_LT(e.max_rotation_rad, 1e-9);
}

TEST(MotionFeatures, CanonicalFrameConventions) {
  const ft::Skeleton s = ft::Skeleton::smplx_neutral();
  ft::MotionClip clip(40, 55, 20.0);
  for (int t = 0; t < 40; ++t) {
    // Facing −X (yaw −90°), walking forward along −X at 1 m/s, 3 m up in the air of the world.
    clip.set_rotation(t, 0, ft::quat_about_y(-M_PI / 2));
    clip.translation.row(t) << 5.0 - t * 0.05, 3.0, -2.0;
  }
  ft::Canonicalization canon;
  const ft::Matrix f = ft::encode_features(s, clip, &canon);
  const ft::Matrix p = ft::forward_kinematics(s, clip);
  double lowest = 1e9;
  for (int j = 0; j < 55; ++j) lowest = std::min(lowest, p(0, 3 * j + 1));
  for (int t = 0; t < f.rows(); ++t) {
    EXPECT_NEAR(f(t, L::kRootYawVelocity), 0.0, 1e-12);
    // Forward = +Z in the heading frame. The rest skeleton's hips and shoulders are not exactly
    // square to the pelvis (≈0.2°), so the heading is not exactly the root's yaw.
    EXPECT_NEAR(f(t, L::kRootVelocity), 0.0, 5e-4);
    EXPECT_NEAR(f(t, L::kRootVelocity + 1), 0.05, 1e-5);
    EXPECT_NEAR(f(t, L::kRootHeight), p(0, 1) - lowest, 1e-9);
    EXPECT_GT(f(t, L::kRic + 3 * (16 - 1)), 0.1);           // left shoulder at +X
    for (int k = 0; k < 4; ++k) EXPECT_EQ(f(t, L::kContacts + k), 0.0);  // 5 cm per frame: sliding
  }
  // Frame 0's pelvis moved to x = z = 0 and the body turned to face +Z.
  const ft::Vec3 pelvis0 = canon.apply(ft::joint_at(p, 0, 0));
  EXPECT_NEAR(pelvis0.x(), 0.0, 1e-12);
  EXPECT_NEAR(pelvis0.z(), 0.0, 1e-12);
  EXPECT_LT(ft::angle_between(canon.facing, ft::quat_about_y(M_PI / 2)), 0.5 * M_PI / 180);
}

TEST(MotionFeatures, TurningInPlaceShowsInYawVelocity) {
  const ft::Skeleton s = ft::Skeleton::smplx_neutral();
  ft::MotionClip clip(200, 55, 20.0);
  for (int t = 0; t < 200; ++t) clip.set_rotation(t, 0, ft::quat_about_y(0.02 * t));
  const ft::Matrix f = ft::encode_features(s, clip, nullptr, ft::FeatureConfig{0.0, 0.002});
  for (int t = 0; t < f.rows(); ++t) EXPECT_NEAR(f(t, L::kRootYawVelocity), 0.02, 1e-9);  // body turns +Y
  for (int k = 0; k < 4; ++k) EXPECT_EQ(f(10, L::kContacts + k), 1.0);  // feet barely move: contact
}

TEST(MotionFeatures, RejectsBadInput) {
  const ft::Skeleton s = ft::Skeleton::smplx_neutral();
  EXPECT_THROW(ft::encode_features(s, ft::MotionClip(1, 55, 20)), ft::Error);
  EXPECT_THROW(ft::encode_features(s, ft::MotionClip(5, 22, 20)), ft::Error);
  EXPECT_THROW(ft::decode_features(s, ft::Matrix::Zero(3, 263)), ft::Error);
  ft::Matrix nan = ft::Matrix::Zero(3, 659);
  nan(1, 7) = NAN;
  EXPECT_THROW(ft::decode_features(s, nan), ft::Error);
}

// The acceptance test on REAL motion: BEAT2 (Y up, checked by FK: the head sits 0.59 m above
// the pelvis along +Y, the left hip at +X) → 20 fps → 659 → decode.
TEST(MotionFeatures, Beat2RoundTripWithinOneMillimetreAndHalfDegree) {
  const ft::Skeleton s = ft::Skeleton::smplx_neutral();
  const ft::SmplxMotion m = ft::read_smplx_npz(ft_test::shared_path("data/beat2/2_scott_0_1_1.npz"));
  const ft::MotionClip clip = ft::resample(m.clip, 20.0);
  ASSERT_GT(clip.frames(), 1200);
  const ft::Matrix p = ft::forward_kinematics(s, clip);
  EXPECT_GT(p(0, 3 * 15 + 1) - p(0, 1), 0.5);  // Y up
  const RoundTripError e = round_trip(s, clip);
  RecordProperty("max_position_error_m", std::to_string(e.max_position_m));
  RecordProperty("max_rotation_error_rad", std::to_string(e.max_rotation_rad));
  EXPECT_LT(e.max_position_m, 1e-3);
  EXPECT_LT(e.max_rotation_rad, 0.5 * M_PI / 180.0);
  std::printf("BEAT2 round trip: max joint error %.3g m, max rotation error %.3g deg\n", e.max_position_m,
              e.max_rotation_rad * 180.0 / M_PI);
  const RoundTripError e32 = round_trip(s, clip, /*through_float32=*/true);
  EXPECT_LT(e32.max_position_m, 1e-3);
  EXPECT_LT(e32.max_rotation_rad, 0.5 * M_PI / 180.0);
  std::printf("BEAT2 round trip through float32 features: max joint error %.3g m, max rotation error %.3g deg\n",
              e32.max_position_m, e32.max_rotation_rad * 180.0 / M_PI);
}

}  // namespace

// generate() decodes a long talk chunk by chunk: the pieces must join into exactly the whole.
namespace {
TEST(MotionFeatures, ChunkedDecodeEqualsWholeDecode) {
  const ft::Skeleton s = ft::Skeleton::smplx_neutral();
  const ft::SmplxMotion m = ft::read_smplx_npz(ft_test::shared_path("data/beat2/2_scott_0_1_1.npz"));
  ft::MotionClip clip = ft::resample(m.clip, 20.0);
  for (int t = 0; t < clip.frames(); ++t)  // a walk in a circle, so heading and position both integrate
    clip.translation.row(t) += ft::Vec3(std::sin(0.01 * t), 0, std::cos(0.01 * t) - 1).transpose();
  const ft::Matrix f = ft::encode_features(s, clip);
  const ft::DecodedMotion whole = ft::decode_features(s, f, 20.0);
  ft::DecodeState state;
  int at = 0;
  for (int chunk : {1, 177, 400, 61}) {
    const int n = std::min<int>(chunk, int(f.rows()) - at);
    const ft::DecodedMotion part = ft::decode_features(s, f.middleRows(at, n), 20.0, state);
    EXPECT_LT((part.positions - whole.positions.middleRows(at, n)).cwiseAbs().maxCoeff(), 1e-9) << "chunk at " << at;
    EXPECT_LT((part.clip.translation - whole.clip.translation.middleRows(at, n)).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((part.clip.rotations - whole.clip.rotations.middleRows(at, n)).cwiseAbs().maxCoeff(), 1e-12);
    at += n;
  }
  EXPECT_EQ(at, std::min<int>(639, int(f.rows())));
}
}  // namespace
