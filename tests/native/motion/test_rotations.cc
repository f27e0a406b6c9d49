#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "freetalker/base/error.h"
#include "freetalker/motion/rotations.h"

namespace {

ft::Quat random_quat(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  ft::Quat q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized();
}

TEST(Rotations, AxisAngleKnownValues) {
  const ft::Quat q = ft::quat_from_axis_angle({0, M_PI / 2, 0});
  EXPECT_NEAR(q.w(), std::cos(M_PI / 4), 1e-12);
  EXPECT_NEAR(q.y(), std::sin(M_PI / 4), 1e-12);
  // +90° about +Y turns +Z into +X (right-handed, Hamilton).
  const ft::Vec3 v = q * ft::Vec3(0, 0, 1);
  EXPECT_NEAR(v.x(), 1.0, 1e-12);
  EXPECT_NEAR(v.z(), 0.0, 1e-12);
  EXPECT_TRUE(ft::quat_from_axis_angle({0, 0, 0}).isApprox(ft::Quat::Identity()));
}

TEST(Rotations, RoundTripsAgree) {
  std::mt19937 rng(3);
  for (int i = 0; i < 500; ++i) {
    const ft::Quat q = random_quat(rng);
    EXPECT_LT(ft::angle_between(q, ft::quat_from_axis_angle(ft::axis_angle_from_quat(q))), 1e-9);
    EXPECT_LT(ft::angle_between(q, ft::quat_from_matrix(q.toRotationMatrix())), 1e-9);
    const ft::Mat3 m = ft::matrix_from_rot6d(ft::rot6d_from_matrix(q.toRotationMatrix()));
    EXPECT_LT((m - q.toRotationMatrix()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Rotations, AxisAngleNearPiAndTiny) {
  const ft::Vec3 aa(0, M_PI - 1e-9, 0);
  EXPECT_LT((ft::axis_angle_from_quat(ft::quat_from_axis_angle(aa)) - aa).norm(), 1e-7);
  const ft::Vec3 tiny(1e-14, -2e-14, 0);
  EXPECT_LT((ft::axis_angle_from_quat(ft::quat_from_axis_angle(tiny)) - tiny).norm(), 1e-20);
}

TEST(Rotations, SixDStoresFirstTwoColumns) {
  ft::Mat3 m = ft::quat_from_axis_angle({0.3, -0.2, 1.1}).toRotationMatrix();
  const ft::Vec6 six = ft::rot6d_from_matrix(m);
  EXPECT_DOUBLE_EQ(six[0], m(0, 0));
  EXPECT_DOUBLE_EQ(six[1], m(1, 0));
  EXPECT_DOUBLE_EQ(six[2], m(2, 0));
  EXPECT_DOUBLE_EQ(six[3], m(0, 1));
  EXPECT_DOUBLE_EQ(six[5], m(2, 1));
  // Gram–Schmidt repairs a scaled, skewed 6D vector into the nearest frame with the same first column.
  ft::Vec6 noisy = six;
  noisy.head<3>() *= 3.0;
  noisy.tail<3>() += 0.1 * noisy.head<3>();
  EXPECT_LT((ft::matrix_from_rot6d(noisy) - m).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_THROW(ft::matrix_from_rot6d(ft::Vec6::Zero()), ft::Error);
}

TEST(Rotations, SlerpShortestPathAndEndpoints) {
  const ft::Quat a = ft::quat_about_y(0.0), b = ft::quat_about_y(1.0);
  EXPECT_LT(ft::angle_between(ft::slerp(a, b, 0.5), ft::quat_about_y(0.5)), 1e-12);
  ft::Quat b_flipped = b;
  b_flipped.coeffs() *= -1.0;  // same rotation, opposite hemisphere
  EXPECT_LT(ft::angle_between(ft::slerp(a, b_flipped, 0.25), ft::quat_about_y(0.25)), 1e-12);
  EXPECT_LT(ft::angle_between(ft::slerp(a, b, 1.0), b), 1e-12);
}

TEST(Rotations, BatchedMatchSingle) {
  std::mt19937 rng(5);
  ft::Matrix aa = ft::Matrix::Random(7, 9);
  const ft::Matrix q = ft::quats_from_axis_angles(aa);
  ASSERT_EQ(q.cols(), 12);
  EXPECT_LT((ft::axis_angles_from_quats(q) - aa).cwiseAbs().maxCoeff(), 1e-12);
  const ft::Matrix back = ft::quats_from_rot6d(ft::rot6d_from_quats(q));
  for (int r = 0; r < 7; ++r)
    for (int j = 0; j < 3; ++j)
      EXPECT_LT(ft::angle_between(ft::quat_from_wxyz(&q(r, 4 * j)), ft::quat_from_wxyz(&back(r, 4 * j))), 1e-9);
  EXPECT_THROW(ft::quats_from_axis_angles(ft::Matrix::Zero(2, 4)), ft::Error);
}

}  // namespace
