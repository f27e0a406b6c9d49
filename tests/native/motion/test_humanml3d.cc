#include <gtest/gtest.h>

#include "freetalker/base/error.h"
#include "freetalker/io/npy.h"
#include "freetalker/motion/humanml3d.h"
#include "test_support.h"

namespace {

ft::Matrix load_joints(const std::string& rel) {
  const ft::NpyArray a = ft::read_npy(ft_test::shared_path(rel));
  EXPECT_EQ(a.shape.size(), 3u);
  return Eigen::Map<const ft::Matrix>(a.values.data(), static_cast<Eigen::Index>(a.shape[0]), 66);
}

// new_joint_vecs/012314.npy is HumanML3D's own 263-d encoding; new_joints/012314.npy its recover_from_ric
// (one joint set per feature row, so the clip's final frame is missing). Re-encoding the joints must give
// back the vectors: exactly once that frame is restored, and away from the end without it (the heading
// smoothing, radius 80 frames, reaches the missing frame only from the last rows).
TEST(HumanML3D, ReproducesDatasetVectors) {
  const ft::Matrix joints = load_joints("data/humanml3d/new_joints/012314.npy");
  const ft::Matrix expected = ft::read_npy(ft_test::shared_path("data/humanml3d/new_joint_vecs/012314.npy")).matrix();
  ASSERT_EQ(joints.rows(), expected.rows());

  const ft::Matrix full = ft::restore_final_frame(joints, expected);
  const ft::Matrix ours = ft::encode_humanml3d(full);
  ASSERT_EQ(ours.rows(), expected.rows());
  ASSERT_EQ(ours.cols(), 263);
  Eigen::Index row, col;
  const double max_err = (ours - expected).cwiseAbs().maxCoeff(&row, &col);
  std::printf("HumanML3D 263 re-encoding (final frame restored): max abs error %.3g (row %ld, col %ld)\n", max_err,
              long(row), long(col));
  RecordProperty("max_abs_error", std::to_string(max_err));
  EXPECT_LT(max_err, 1e-4);

  const ft::Matrix from_joints_only = ft::encode_humanml3d(joints);
  ASSERT_EQ(from_joints_only.rows(), joints.rows() - 1);
  const Eigen::Index unaffected = from_joints_only.rows() - 80;
  const double err_joints_only =
      (from_joints_only.topRows(unaffected) - expected.topRows(unaffected)).cwiseAbs().maxCoeff();
  const double err_tail = (from_joints_only - expected.topRows(from_joints_only.rows())).cwiseAbs().maxCoeff();
  std::printf("HumanML3D 263 from new_joints alone: max abs error %.3g on rows < %ld, %.3g on all rows\n",
              err_joints_only, long(unaffected), err_tail);
  EXPECT_LT(err_joints_only, 1e-4);
}

TEST(HumanML3D, RecoverFromRicGivesBackTheJoints) {
  const ft::Matrix joints = load_joints("data/humanml3d/new_joints/012314.npy");
  const ft::Matrix vecs = ft::read_npy(ft_test::shared_path("data/humanml3d/new_joint_vecs/012314.npy")).matrix();
  const ft::Matrix recovered = ft::recover_from_ric(vecs, 22);
  ASSERT_EQ(recovered.rows(), joints.rows());
  EXPECT_LT((recovered - joints).cwiseAbs().maxCoeff(), 1e-5);
  // And our own encoding decodes to the joints we fed in.
  const ft::Matrix again = ft::recover_from_ric(ft::encode_humanml3d(joints), 22);
  EXPECT_LT((again - joints.topRows(again.rows())).cwiseAbs().maxCoeff(), 1e-4);
}

TEST(HumanML3D, RejectsWrongShapes) {
  EXPECT_THROW(ft::encode_humanml3d(ft::Matrix::Zero(10, 165)), ft::Error);
  EXPECT_THROW(ft::encode_humanml3d(ft::Matrix::Zero(1, 66)), ft::Error);
  EXPECT_THROW(ft::recover_from_ric(ft::Matrix::Zero(3, 10), 22), ft::Error);
}

}  // namespace
