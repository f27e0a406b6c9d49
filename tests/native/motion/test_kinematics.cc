#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "freetalker/base/error.h"
#include "freetalker/io/npy.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/rotations.h"
#include "test_support.h"

namespace {

TEST(Skeleton, NeutralSmplxFromAssets) {
  const ft::Skeleton s = ft::Skeleton::smplx_neutral();
  ASSERT_EQ(s.num_joints(), 55);
  EXPECT_EQ(s.names[0], "pelvis");
  EXPECT_EQ(s.names[54], "right_thumb3");
  EXPECT_EQ(s.index_of("left_wrist"), 20);
  EXPECT_EQ(s.parents[15], 12);  // head ← neck
  EXPECT_EQ(s.parents[22], 15);  // jaw ← head
  EXPECT_EQ(s.parents[40], 21);  // right_index1 ← right_wrist
  // Y up, facing +Z, subject's left = +X.
  EXPECT_GT(s.rest(15, 1), s.rest(0, 1) + 0.4);
  EXPECT_GT(s.rest(16, 0), 0.1);
  EXPECT_LT(s.rest(17, 0), -0.1);
  EXPECT_THROW(s.index_of("tail"), ft::Error);
}

TEST(Skeleton, RejectsBrokenJson) {
  const auto dir = ft_test::scratch_dir();
  const std::string path = (dir / "bad.json").string();
  { std::ofstream(path) << R"({"joint_names": ["a", "b"], "parents": [-1, 5], "rest_positions_m": [[0,0,0],[0,1,0]]})"; }
  try {
    ft::Skeleton::from_json_file(path);
    FAIL() << "expected an error";
  } catch (const ft::Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("parent"), std::string::npos) << e.what();
  }
  { std::ofstream(path) << "{ not json"; }
  EXPECT_THROW(ft::Skeleton::from_json_file(path), ft::Error);
  EXPECT_THROW(ft::Skeleton::from_json_file((dir / "missing.json").string()), ft::Error);
}

// A synthetic SMPL-X model file: 60 vertices, joints regressed as averages of vertex pairs, 4 betas.
TEST(SmplxModel, RestJointsFromBetas) {
  const auto dir = ft_test::scratch_dir();
  const int V = 60, J = 55, B = 4;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> vt(V * 3), sd(V * 3 * B), jr(J * V, 0.0), kt(2 * J);
  for (auto& x : vt) x = u(rng);
  for (auto& x : sd) x = 0.01 * u(rng);
  for (int j = 0; j < J; ++j) {
    jr[j * V + j] = 0.5;
    jr[j * V + j + 5] = 0.5;
  }
  const ft::Skeleton neutral = ft::Skeleton::smplx_neutral();
  for (int j = 0; j < J; ++j) {
    kt[j] = j == 0 ? 4294967295.0 : neutral.parents[j];
    kt[J + j] = j;
  }
  ft::NpzFile npz;
  npz["v_template"] = ft::NpyArray::from_values({V, 3}, vt);
  npz["shapedirs"] = ft::NpyArray::from_values({V, 3, B}, sd);
  npz["J_regressor"] = ft::NpyArray::from_values({J, V}, jr);
  npz["kintree_table"] = ft::NpyArray::from_values({2, J}, kt, ft::NpyDType::u32);
  const std::string path = (dir / "SMPLX_TEST.npz").string();
  ft::write_npz(path, npz);

  const ft::SmplxModel model = ft::SmplxModel::load(path);
  EXPECT_EQ(model.num_betas(), B);
  const std::vector<double> betas = {0.5, -1.0};
  const ft::Skeleton s = model.skeleton(betas);
  EXPECT_EQ(s.parents, neutral.parents);
  // Independent evaluation: joint 7 = mean of vertices 7 and 12 after shape blending.
  for (int c = 0; c < 3; ++c) {
    auto vertex = [&](int v) {
      return vt[v * 3 + c] + betas[0] * sd[(v * 3 + c) * B + 0] + betas[1] * sd[(v * 3 + c) * B + 1];
    };
    EXPECT_NEAR(s.rest(7, c), 0.5 * (vertex(7) + vertex(12)), 1e-12);
  }
  EXPECT_THROW(model.rest_joints({1, 2, 3, 4, 5}), ft::Error);  // more betas than the model has

  npz.erase("J_regressor");
  ft::write_npz(path, npz);
  try {
    ft::SmplxModel::load(path);
    FAIL();
  } catch (const ft::Error& e) {
    EXPECT_NE(std::string(e.what()).find("J_regressor"), std::string::npos) << e.what();
  }
}

TEST(Kinematics, RestPoseReproducesRestJoints) {
  const ft::Skeleton s = ft::Skeleton::smplx_neutral();
  ft::MotionClip clip(2, 55, 30);
  clip.translation.row(1) << 1.0, 2.0, 3.0;
  const ft::Matrix p = ft::forward_kinematics(s, clip);
  for (int j = 0; j < 55; ++j) {
    EXPECT_LT((ft::joint_at(p, 0, j) - s.rest_position(j)).norm(), 1e-12);
    EXPECT_LT((ft::joint_at(p, 1, j) - s.rest_position(j) - ft::Vec3(1, 2, 3)).norm(), 1e-12);
  }
}

TEST(Kinematics, RotatingTheElbowMovesOnlyTheForearm) {
  const ft::Skeleton s = ft::Skeleton::smplx_neutral();
  ft::MotionClip clip(1, 55, 30);
  const int elbow = s.index_of("left_elbow"), wrist = s.index_of("left_wrist");
  clip.set_rotation(0, elbow, ft::quat_from_axis_angle({0, M_PI / 2, 0}));
  ft::Matrix globals;
  const ft::Matrix p = ft::forward_kinematics(s, clip, &globals);
  const ft::Vec3 bone = s.offset(wrist);  // points along +X for the left arm
  const ft::Vec3 expected = s.rest_position(elbow) + ft::Vec3(bone.z(), bone.y(), -bone.x());
  EXPECT_LT((ft::joint_at(p, 0, wrist) - expected).norm(), 1e-12);
  EXPECT_LT((ft::joint_at(p, 0, s.index_of("right_wrist")) - s.rest_position(21)).norm(), 1e-12);
  EXPECT_LT(ft::angle_between(ft::quat_from_wxyz(&globals(0, 4 * wrist)), clip.rotation(0, elbow)), 1e-12);
}

TEST(MotionClip, ResampleBySlerp) {
  ft::MotionClip clip(31, 55, 30.0);  // 1 s at 30 fps: joint 5 turns 0 → 1 rad about Y
  for (int t = 0; t < 31; ++t) {
    clip.set_rotation(t, 5, ft::quat_about_y(t / 30.0));
    clip.translation(t, 0) = t / 30.0;
  }
  const ft::MotionClip out = ft::resample(clip, 20.0);
  ASSERT_EQ(out.frames(), 21);
  EXPECT_DOUBLE_EQ(out.fps, 20.0);
  for (int k = 0; k < 21; ++k) {
    EXPECT_LT(ft::angle_between(out.rotation(k, 5), ft::quat_about_y(k / 20.0)), 1e-9);
    EXPECT_NEAR(out.translation(k, 0), k / 20.0, 1e-12);
  }
  ft::MotionClip bad = clip;
  bad.rotations(3, 0) = NAN;
  EXPECT_THROW(ft::resample(bad, 20.0), ft::Error);
  EXPECT_THROW(ft::resample(clip, 0.0), ft::Error);
}

}  // namespace
