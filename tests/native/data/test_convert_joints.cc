// Fitting SMPL-X to joint positions and `convert joints`: a known motion's FK positions fit back to
// within 1 cm; the real HumanML3D new_joints clip fits with its residual reported.
#include "freetalker/data/convert_joints.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "freetalker/io/npy.h"
#include "freetalker/io/smplx_npz.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/rotations.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;

ft::Matrix body_positions(const ft::Matrix& all) { return all.leftCols(3 * ft::kBodyJointCount); }

TEST(ConvertJointsFit, BeatTwoMotionFitsBackWithinOneCentimetre) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::MotionClip full = ft::resample(ft::read_smplx_npz(ft_test::shared_path("data/beat2/2_scott_0_1_1.npz")).clip, 20.0);
  ft::MotionClip clip(200, 55, 20.0);  // 10 s
  clip.rotations = full.rotations.middleRows(100, 200);
  clip.translation = full.translation.middleRows(100, 200);
  const ft::Matrix target = body_positions(ft::forward_kinematics(skel, clip));
  const auto start = std::chrono::steady_clock::now();
  const ft::JointsFit fit = ft::fit_smplx_to_joints(skel, target, 20.0);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const ft::Matrix got = body_positions(ft::forward_kinematics(skel, fit.clip));
  double mean = 0;
  for (int t = 0; t < got.rows(); ++t)
    for (int j = 0; j < ft::kBodyJointCount; ++j)
      mean += (ft::joint_at(got, t, j) - ft::joint_at(target, t, j)).norm() / (got.rows() * ft::kBodyJointCount);
  std::printf("[ joints fit ] BEAT2 FK positions, 200 frames: mean %.2f mm, worst frame %.2f mm, %.2f s\n", 1000 * mean,
              1000 * fit.max_error_m, seconds);
  EXPECT_LT(mean, 0.01);
  EXPECT_NEAR(fit.mean_error_m, mean, 1e-9);
  EXPECT_LT(fit.max_error_m, 0.02);
  EXPECT_LT(fit.bone_length_mismatch_m, 1e-9);  // same skeleton
  // Joints the positions cannot see stay at rest.
  for (const char* leaf : {"head", "left_wrist", "jaw", "left_index1"})
    EXPECT_LT(ft::angle_between(fit.clip.rotation(50, skel.index_of(leaf)), ft::Quat::Identity()), 1e-12) << leaf;
}

TEST(ConvertJointsFit, HumanML3DNewJointsFitWithReportedResidual) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::NpyArray array = ft::read_npy(ft_test::shared_path("data/humanml3d/new_joints/012314.npy"));
  ASSERT_EQ(array.shape.size(), 3u);
  const ft::Matrix target = Eigen::Map<const ft::Matrix>(array.values.data(), array.shape[0], 66);
  const ft::JointsFit fit = ft::fit_smplx_to_joints(skel, target, 20.0);
  std::printf("[ joints fit ] HumanML3D 012314 (%d frames): mean %.2f cm, worst frame %.2f cm; its bones differ from "
              "SMPL-X's by %.2f cm on average\n", fit.clip.frames(), 100 * fit.mean_error_m, 100 * fit.max_error_m,
              100 * fit.bone_length_mismatch_m);
  // The residual is bounded by the skeleton difference, not by a failed fit.
  EXPECT_LT(fit.mean_error_m, 0.03);
  EXPECT_LT(fit.max_error_m, 0.06);
  const ft::Matrix got = ft::forward_kinematics(skel, fit.clip);
  EXPECT_GT(got(0, 3 * 15 + 1) - got(0, 1), 0.4);  // head above the pelvis: upright
}

TEST(ConvertJoints, NewJointsFileBecomesAClipAndBadShapesAreListed) {
  const fs::path scratch = ft_test::scratch_dir();
  ft::write_npy((scratch / "wrong.npy").string(), ft::NpyArray::from_matrix(ft::Matrix::Zero(10, 5)));
  ft::ConvertOptions options;
  options.output = (scratch / "data").string();
  const ft::ConvertSummary summary = ft::convert_joints(
      {ft_test::shared_path("data/humanml3d/new_joints/012314.npy"), (scratch / "wrong.npy").string()}, {}, options);
  EXPECT_EQ(summary.clips, 1);
  ASSERT_EQ(summary.skipped.size(), 1u);
  EXPECT_NE(summary.skipped[0].reason.find("22"), std::string::npos) << summary.skipped[0].reason;
  EXPECT_NE(summary.text().find("fit residual"), std::string::npos);
  const ft::TrainingDataset data = ft::TrainingDataset::load(options.output, "all");
  ASSERT_EQ(data.clips.size(), 1u);
  EXPECT_EQ(data.clips[0].source, "joints");
  EXPECT_EQ(data.clips[0].motion.rows(), 169);  // 170 frames at 20 fps
}

}  // namespace
