// Bone maps and the rigs of ../shared/data: each file gets the map written for its naming, a map that
// wires arms to legs is caught by its anatomy, a pelvis with no mapped spine1 stays upright (the
// 100STYLE contortion), and retargeted 100STYLE / AnimatedDrawings / CMU put head, hands and feet
// where the source has them.
#include "freetalker/data/bone_map.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>

#include "freetalker/data/bvh_retarget.h"
#include "freetalker/io/smplx_npz.h"
#include "freetalker/motion/kinematics.h"
#include "data/real_motion.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;

bool have_shared(const std::string& rel) { return fs::exists(ft_test::shared_path(rel)); }

TEST(BoneMap, EachRigInSharedDataGetsTheMapOfItsNaming) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const std::pair<const char*, const char*> cases[] = {
      {"data/100style/Angry_FW.bvh", "100style"},
      {"data/animated-drawings/dab.bvh", "animated_drawings"},
      {"data/cmu/01_01.bvh", "cmu"},
      {"data/cmu/131_01.bvh", "cmu"},
      {"data/cmu/14_14_jumping_jacks_30fps_excerpt.bvh", "cmu"},
      {"data/beat/bvh_excerpt/10_kieks_0_96_96_1.bvh", "beat"},
      {"data/smartbody/PNGestures/skeletons/pnskeleton.bvh", "perception_neuron"},
      {"data/smpl-skeletons/smpl22_template_momask.bvh", "mixamo"},
  };
  int checked = 0;
  for (const auto& [file, expected] : cases) {
    if (!have_shared(file)) continue;
    const ft::BvhFile bvh = ft::read_bvh(ft_test::shared_path(file));
    const ft::BoneMap map = ft::choose_bone_map(bvh, skel);
    EXPECT_EQ(map.name, expected) << file;
    const ft::BoneMapScore score = ft::score_bone_map(bvh, skel, map);
    EXPECT_TRUE(score.problems.empty()) << file << ": " << score.problems[0];
    EXPECT_GE(score.body_joints, 20) << file;  // PN has no toes
    ++checked;
  }
  if (checked == 0) GTEST_SKIP() << "no ../shared/data";
}

TEST(BoneMap, ArmsWiredToLegsAreAnatomicalProblems) {
  if (!have_shared("data/100style/Angry_FW.bvh")) GTEST_SKIP() << "no ../shared/data/100style";
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::BvhFile bvh = ft::read_bvh(ft_test::shared_path("data/100style/Angry_FW.bvh"));
  const ft::BoneMap swapped = ft::BoneMap::parse(
      "pelvis Hips\nleft_hip LeftShoulder\nright_hip RightShoulder\nspine1 Chest\nneck Neck\nhead Head\n"
      "left_knee LeftElbow\nright_knee RightElbow\nleft_shoulder LeftHip\nright_shoulder RightHip\n"
      "left_elbow LeftKnee\nright_elbow RightKnee\n",
      "swapped.txt", skel);
  const ft::BoneMapScore bad = ft::score_bone_map(bvh, skel, swapped);
  ASSERT_FALSE(bad.problems.empty());
  const auto mentions = [&](const std::string& needle) {
    return std::any_of(bad.problems.begin(), bad.problems.end(), [&](const std::string& p) { return p.find(needle) != std::string::npos; });
  };
  EXPECT_TRUE(mentions("left_shoulder ← LeftHip does not hang below spine1 ← Chest"));
  EXPECT_TRUE(mentions("left_knee ← LeftElbow is not below the pelvis"));
  EXPECT_LT(bad.score(), ft::score_bone_map(bvh, skel, ft::BoneMap::builtin("100style", skel)).score());
  // Left and right swapped throughout: only the toes (pointing backwards) can tell.
  const ft::BoneMap mirrored = ft::BoneMap::parse(
      "pelvis Hips\nleft_hip RightHip\nright_hip LeftHip\nhead Head\nleft_ankle RightAnkle\nright_ankle LeftAnkle\n"
      "left_foot RightToe\nright_foot LeftToe\n",
      "mirrored.txt", skel);
  const ft::BoneMapScore mirror = ft::score_bone_map(bvh, skel, mirrored);
  ASSERT_EQ(mirror.problems.size(), 2u);
  EXPECT_NE(mirror.problems[0].find("points backwards"), std::string::npos) << mirror.problems[0];
}

// SMPL-X's own skeleton mapped without spine1 (as 100STYLE was through the cmu map): the pelvis's
// only other targets, the two hips, lie on one line, so without the spine target the fit was free to
// turn the pelvis about the hip axis — it flipped, trunk down, legs folded (head 0.84 m above the feet).
TEST(BoneMap, PelvisStaysUprightWhenSpine1IsUnmapped) {
  if (!have_shared("data/beat2/2_scott_0_1_1.npz")) GTEST_SKIP() << "no ../shared/data/beat2";
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::MotionClip clip = ft_test::beat2_excerpt();
  std::string text;
  for (int j = 0; j < 22; ++j)
    if (skel.names[j] != "spine1") text += skel.names[j] + " " + skel.names[j] + "\n";
  ft::RetargetConfig config;
  config.fps = clip.fps;
  const ft::RetargetResult r =
      ft::retarget_bvh(ft::smplx_bvh(skel, clip), skel, ft::BoneMap::parse(text, "no_spine1.txt", skel), config);
  const ft::Matrix got = ft::forward_kinematics(skel, r.clip), want = ft::forward_kinematics(skel, clip);
  double worst = 0;
  for (int t = 0; t < clip.frames(); ++t)
    for (int j : {15, 20, 21, 7, 8}) worst = std::max(worst, (ft::joint_at(got, t, j) - ft::joint_at(want, t, j)).norm());
  std::printf("[ retarget ] spine1 unmapped: head, wrists, ankles within %.1f cm of the original\n", 100 * worst);
  EXPECT_LT(worst, 0.05);  // spine1's own bend is lost (it moves with the pelvis); nothing flips
}

// The SMPL-X frame of a source, as the retargeter snaps it: rows = left, up, forward.
ft::Mat3 source_axes(const ft::BvhFile& bvh, const std::vector<int>& src) {
  const std::vector<ft::Vec3> rest = ft::bvh_rest_pose(bvh);
  const auto snap = [](const ft::Vec3& v) {
    int a = 0;
    v.cwiseAbs().maxCoeff(&a);
    return ft::Vec3((v[a] >= 0 ? 1.0 : -1.0) * ft::Vec3::Unit(a));
  };
  const ft::Vec3 up = snap(rest[src[15]] - rest[src[0]]), left = snap(rest[src[1]] - rest[src[2]]);
  ft::Mat3 w;
  w.row(0) = left.transpose(), w.row(1) = up.transpose(), w.row(2) = left.cross(up).transpose();
  return w;
}

struct EffectorAgreement {
  double mean_deg = 0, p95_deg = 0;  // angle between the source's and SMPL-X's limb vectors
  double reach_gap = 0;              // mean |source reach − SMPL-X reach|, each over its own chain length
  double standing_m = 0;             // tallest head-above-lower-ankle height of the result
};

// The limbs as vectors from their root: pelvis → head, shoulder → wrist, hip → ankle. Rigs differ in
// proportions, so directions are compared, and reaches each relative to the rig's own chain length
// (the mapped joints' rest bones along the limb): a straight arm reaches 1 on any rig.
constexpr int kLimbs[5][2] = {{0, 15}, {16, 20}, {17, 21}, {1, 7}, {2, 8}};

double chain_length(const ft::Skeleton& skel, const std::vector<int>& src, int root, int end,
                    const std::function<ft::Vec3(int)>& rest) {
  double length = 0;
  int below = end;
  for (int j = skel.parents[end]; j >= root && below != root; j = skel.parents[j]) {
    if (src[j] < 0) continue;
    length += (rest(below) - rest(j)).norm();
    below = j;
    if (j == root) break;
  }
  return length;
}

EffectorAgreement effector_agreement(const std::string& file) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::BvhFile bvh = ft::read_bvh(file);
  const ft::BoneMap map = ft::choose_bone_map(bvh, skel);
  const ft::RetargetResult r = ft::retarget_bvh(bvh, skel, map);
  const auto src = map.resolve(bvh, skel);
  const ft::Mat3 w = source_axes(bvh, src);
  const ft::Matrix s = ft::bvh_world_positions(bvh), p = ft::forward_kinematics(skel, r.clip);
  const std::vector<ft::Vec3> rest = ft::bvh_rest_pose(bvh);
  const double stride = r.source_fps / r.clip.fps;
  std::vector<double> angles, gaps;
  double per_limb[5] = {0, 0, 0, 0, 0};
  EffectorAgreement a;
  for (int t = 0; t < p.rows(); ++t) {
    const int k = std::min(static_cast<int>(std::lround(t * stride)), bvh.num_frames() - 1);
    for (int e = 0; e < 5; ++e) {
      const int root = kLimbs[e][0], end = kLimbs[e][1];
      const ft::Vec3 vs = w * (ft::joint_at(s, k, src[end]) - ft::joint_at(s, k, src[root]));
      const ft::Vec3 vp = ft::joint_at(p, t, end) - ft::joint_at(p, t, root);
      angles.push_back(std::atan2(vs.cross(vp).norm(), vs.dot(vp)) * 180 / M_PI);
      const double s_len = chain_length(skel, src, root, end, [&](int j) { return rest[src[j]]; });
      const double p_len = chain_length(skel, src, root, end, [&](int j) { return ft::Vec3(skel.rest_position(j)); });
      gaps.push_back(std::abs(vs.norm() / s_len - vp.norm() / p_len));
      per_limb[e] += angles.back() / p.rows();
    }
    a.standing_m = std::max(a.standing_m, p(t, 3 * 15 + 1) - std::min(p(t, 3 * 7 + 1), p(t, 3 * 8 + 1)));
  }
  for (double v : angles) a.mean_deg += v / angles.size();
  for (double v : gaps) a.reach_gap += v / gaps.size();
  std::sort(angles.begin(), angles.end());
  a.p95_deg = angles[static_cast<std::size_t>(0.95 * (angles.size() - 1))];
  std::printf("[ retarget ] %s (map %s): limbs %.1f° mean (trunk %.1f°, arms %.1f° %.1f°, legs %.1f° %.1f°), %.1f° p95 "
              "from the source's; reach off by %.3f of the chain; standing %.2f m\n",
              fs::path(file).filename().c_str(), map.name.c_str(), a.mean_deg, per_limb[0], per_limb[1], per_limb[2], per_limb[3],
              per_limb[4], a.p95_deg, a.reach_gap, a.standing_m);
  return a;
}

TEST(BoneMap, RetargetedSourcesKeepHeadHandsAndFeetWhereTheSourceHasThem) {
  int checked = 0;
  for (const char* file : {"data/100style/Angry_FW.bvh", "data/100style/Elated_FW.bvh", "data/animated-drawings/dab.bvh",
                           "data/animated-drawings/zombie.bvh", "data/animated-drawings/wave_hello.bvh", "data/cmu/01_01.bvh",
                           "data/cmu/131_01.bvh"}) {
    if (!have_shared(file)) continue;
    const EffectorAgreement a = effector_agreement(ft_test::shared_path(file));
    EXPECT_LT(a.mean_deg, 6.0) << file;
    EXPECT_LT(a.p95_deg, 15.0) << file;
    EXPECT_LT(a.reach_gap, 0.08) << file;
    EXPECT_GT(a.standing_m, 1.35) << file;  // SMPL-X stands 1.49 m head above ankles
    ++checked;
  }
  if (checked == 0) GTEST_SKIP() << "no ../shared/data";
}

}  // namespace
