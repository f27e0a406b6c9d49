// AMASS / BEAT2 SMPL-X npz ↔ MotionClip.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "freetalker/base/error.h"
#include "freetalker/io/npy.h"
#include "freetalker/io/smplx_npz.h"
#include "test_support.h"

namespace {

// Quaternion from an axis-angle vector, built with Eigen alone so the check does not share code
// with the reader under test.
ft::Quat reference_quat(double x, double y, double z) {
  const ft::Vec3 v(x, y, z);
  const double angle = v.norm();
  if (angle == 0.0) return ft::Quat::Identity();
  return ft::Quat(Eigen::AngleAxisd(angle, v / angle));
}

// Same rotation (q and −q are the same rotation).
void expect_same_rotation(const ft::Quat& a, const ft::Quat& b, double tolerance) {
  EXPECT_NEAR(std::abs(a.coeffs().dot(b.coeffs())), 1.0, tolerance)
      << "a = " << a.coeffs().transpose() << ", b = " << b.coeffs().transpose();
}

void expect_error_containing(const std::string& path, const std::string& why) {
  try {
    ft::read_smplx_npz(path);
    ADD_FAILURE() << "no ft::Error thrown; expected one mentioning '" << why << "'";
  } catch (const ft::Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find(why), std::string::npos) << message;
  }
}

ft::NpzFile minimal_file(std::size_t frames) {
  ft::NpzFile file;
  file["poses"] = ft::NpyArray::from_values({frames, 165}, std::vector<double>(frames * 165, 0.1));
  file["trans"] = ft::NpyArray::from_values({frames, 3}, std::vector<double>(frames * 3, 0.5));
  file["mocap_frame_rate"] = ft::NpyArray::from_scalar(30, ft::NpyDType::i32);
  return file;
}

TEST(SmplxNpzRead, Beat2ClipMatchesItsAxisAngles) {
  const std::string path = ft_test::shared_path("data/beat2/2_scott_0_1_1.npz");
  const ft::SmplxMotion motion = ft::read_smplx_npz(path);
  const ft::MotionClip& clip = motion.clip;
  EXPECT_EQ(clip.frames(), 1906);
  EXPECT_EQ(clip.joints(), 55);
  EXPECT_EQ(clip.fps, 30.0);
  EXPECT_EQ(motion.gender, "neutral");
  ASSERT_EQ(motion.betas.size(), 300u);
  EXPECT_EQ(motion.betas[0], static_cast<double>(0.43769306f));  // numpy: np.load(path)['betas'][0]
  EXPECT_NO_THROW(clip.validate());

  const ft::NpzFile raw = ft::read_npz(path);
  const ft::Matrix poses = raw.at("poses").matrix();
  const ft::Matrix trans = raw.at("trans").matrix();
  EXPECT_EQ(clip.translation, trans);
  for (int t : {0, 1, 777, 1905})
    for (int j = 0; j < 55; ++j) {
      SCOPED_TRACE("frame " + std::to_string(t) + " joint " + std::to_string(j));
      expect_same_rotation(clip.rotation(t, j),
                           reference_quat(poses(t, 3 * j), poses(t, 3 * j + 1), poses(t, 3 * j + 2)), 1e-12);
    }
}

TEST(SmplxNpzRead, AmassSmplhLayoutIsPaddedTo55Joints) {
  // tests/data/npy/make_fixtures.py: 4 frames × 52 joints, 'mocap_framerate' = 120, gender b'female'.
  const std::string path = ft_test::test_data_path("npy/amass_smplh.npz");
  const ft::SmplxMotion motion = ft::read_smplx_npz(path);
  EXPECT_EQ(motion.clip.frames(), 4);
  EXPECT_EQ(motion.clip.joints(), 55);
  EXPECT_EQ(motion.clip.fps, 120.0);
  EXPECT_EQ(motion.gender, "female");
  ASSERT_EQ(motion.betas.size(), 16u);
  EXPECT_EQ(motion.betas[15], 1.5);
  const ft::Matrix poses = ft::read_npz(path).at("poses").matrix();
  for (int t = 0; t < 4; ++t) {
    for (int j = 0; j < 52; ++j)
      expect_same_rotation(motion.clip.rotation(t, j),
                           reference_quat(poses(t, 3 * j), poses(t, 3 * j + 1), poses(t, 3 * j + 2)), 1e-12);
    for (int j = 52; j < 55; ++j) expect_same_rotation(motion.clip.rotation(t, j), ft::Quat::Identity(), 0.0);
  }
}

TEST(SmplxNpzRead, OptionalKeysHaveDefaults) {
  const auto dir = ft_test::scratch_dir();
  ft::NpzFile file = minimal_file(3);
  file.erase("trans");
  file["poses"] = ft::NpyArray::from_values({3, 66}, std::vector<double>(3 * 66, 0.0), ft::NpyDType::f32);
  const std::string path = (dir / "body.npz").string();
  ft::write_npz(path, file);
  const ft::SmplxMotion motion = ft::read_smplx_npz(path);
  EXPECT_EQ(motion.clip.joints(), 55);
  EXPECT_TRUE(motion.clip.translation.isZero());
  EXPECT_EQ(motion.clip.translation.rows(), 3);
  EXPECT_TRUE(motion.betas.empty());
  EXPECT_EQ(motion.gender, "neutral");
}

TEST(SmplxNpzRead, BadFilesNameTheKey) {
  const auto dir = ft_test::scratch_dir();
  const std::string path = (dir / "bad.npz").string();
  const auto check = [&](const ft::NpzFile& file, const std::string& why) {
    ft::write_npz(path, file);
    expect_error_containing(path, why);
  };
  ft::NpzFile file = minimal_file(4);
  file.erase("mocap_frame_rate");
  check(file, "mocap_frame_rate");
  file = minimal_file(4);
  file.erase("poses");
  check(file, "'poses' missing");
  file = minimal_file(4);
  file["trans"] = ft::NpyArray::from_values({3, 3}, std::vector<double>(9, 0.0));
  check(file, "'trans'");
  file = minimal_file(4);
  file["poses"] = ft::NpyArray::from_values({4, 168}, std::vector<double>(4 * 168, 0.0));
  check(file, "168 columns");
  file["poses"] = ft::NpyArray::from_values({4, 63}, std::vector<double>(4 * 63, 0.0));
  check(file, "63 columns");
  file["poses"] = ft::NpyArray::from_values({4, 5, 33}, std::vector<double>(4 * 165, 0.0));
  check(file, "2-D");
  file = minimal_file(4);
  file["poses"].values[17] = std::numeric_limits<double>::quiet_NaN();
  check(file, "'poses' contains NaN");
  file = minimal_file(4);
  file["trans"].values[2] = std::numeric_limits<double>::infinity();
  check(file, "'trans' contains NaN or Inf");
  file = minimal_file(4);
  file["mocap_frame_rate"] = ft::NpyArray::from_scalar(0);
  check(file, "positive");
  file = minimal_file(4);
  file["gender"] = ft::NpyArray::from_scalar(1);
  check(file, "'gender'");
  expect_error_containing((dir / "missing.npz").string(), "cannot open");
}

TEST(SmplxNpzWrite, RoundTripIsLossless) {
  const auto dir = ft_test::scratch_dir();
  ft::SmplxMotion motion;
  motion.clip = ft::MotionClip(5, 55, 20.0);
  for (int t = 0; t < 5; ++t) {
    for (int j = 0; j < 55; ++j)
      motion.clip.set_rotation(t, j, reference_quat(0.01 * (t + 1), -0.02 * j, 0.03 * (j % 7)));
    motion.clip.translation.row(t) << 0.1 * t, 0.9, -0.25 * t;
  }
  motion.betas = {0.5, -1.25, 3.0};
  motion.gender = "female";
  const std::string path = (dir / "out.npz").string();
  ft::write_smplx_npz(path, motion);

  const ft::NpzFile raw = ft::read_npz(path);
  EXPECT_EQ(raw.at("poses").dtype, ft::NpyDType::f64);
  EXPECT_EQ(raw.at("poses").shape, (std::vector<std::size_t>{5, 165}));
  EXPECT_EQ(raw.at("trans").dtype, ft::NpyDType::f64);
  EXPECT_TRUE(raw.at("mocap_frame_rate").shape.empty());
  EXPECT_EQ(raw.at("gender").text, "female");

  const ft::SmplxMotion back = ft::read_smplx_npz(path);
  EXPECT_EQ(back.clip.frames(), 5);
  EXPECT_EQ(back.clip.fps, 20.0);
  EXPECT_EQ(back.betas, motion.betas);
  EXPECT_EQ(back.gender, "female");
  EXPECT_EQ(back.clip.translation, motion.clip.translation);
  for (int t = 0; t < 5; ++t)
    for (int j = 0; j < 55; ++j) expect_same_rotation(back.clip.rotation(t, j), motion.clip.rotation(t, j), 1e-12);

  // A clip that is not valid must not produce a file.
  ft::SmplxMotion broken = motion;
  broken.clip.translation(2, 1) = std::numeric_limits<double>::quiet_NaN();
  const std::string broken_path = (dir / "broken.npz").string();
  EXPECT_THROW(ft::write_smplx_npz(broken_path, broken), ft::Error);
  EXPECT_FALSE(std::filesystem::exists(broken_path));
}

}  // namespace
