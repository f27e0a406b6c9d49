// BVH retargeting to SMPL-X and `convert bvh`: exact on SMPL-X's own skeleton, rest-pose corrected for
// an A-posed copy, feet planted and travel kept on real CMU walks/jumps, the BEAT 75-joint excerpt.
#include "freetalker/data/bvh_retarget.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "freetalker/data/convert_bvh.h"
#include "freetalker/io/bvh.h"
#include "freetalker/io/smplx_npz.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/rotations.h"
#include "data/real_motion.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;

double max_joint_error(const ft::Matrix& a, const ft::Matrix& b, int joints) {
  double worst = 0;
  for (int t = 0; t < a.rows(); ++t)
    for (int j = 0; j < joints; ++j) worst = std::max(worst, (ft::joint_at(a, t, j) - ft::joint_at(b, t, j)).norm());
  return worst;
}

// The largest angle, over frames and mapped bones (SMPL-X joint → mapped parent, leaving out bones
// from branching joints: pelvis, spine3, wrists), between the retargeted bone and the source bone.
double worst_bone_direction_deg(const ft::BvhFile& bvh, const ft::BoneMap& map, const ft::RetargetResult& r) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::Matrix p = ft::forward_kinematics(skel, r.clip);
  const ft::Matrix src = ft::bvh_world_positions(bvh);
  const auto src_of = map.resolve(bvh, skel);
  const int stride = static_cast<int>(std::lround(r.source_fps / r.clip.fps));
  double worst = 0;
  for (int t = 0; t < p.rows() && t * stride < src.rows(); ++t)
    for (int j = 1; j < 55; ++j) {
      const int parent = skel.parents[j];
      if (src_of[j] < 0 || src_of[parent] < 0 || parent == 0) continue;
      if (skel.names[parent].find("wrist") != std::string::npos || skel.names[parent] == "spine3") continue;
      const ft::Vec3 want = ft::joint_at(src, t * stride, src_of[j]) - ft::joint_at(src, t * stride, src_of[parent]);
      const ft::Vec3 got = ft::joint_at(p, t, j) - ft::joint_at(p, t, parent);
      worst = std::max(worst, std::acos(std::clamp(want.normalized().dot(got.normalized()), -1.0, 1.0)) * 180 / M_PI);
    }
  return worst;
}

TEST(ConvertBvhRetarget, SmplxOwnSkeletonRetargetsExactly) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::MotionClip clip = ft_test::beat2_excerpt();
  const ft::BvhFile bvh = ft::smplx_bvh(skel, clip);
  const ft::BoneMap map = ft::choose_bone_map(bvh, skel);
  EXPECT_EQ(map.name, "smplx");
  ft::RetargetConfig config;
  config.fps = clip.fps;
  const ft::RetargetResult r = ft::retarget_bvh(bvh, skel, map, config);
  EXPECT_EQ(r.mapped_joints, 55);
  EXPECT_EQ(r.units, "m");
  EXPECT_NEAR(r.root_scale, 1.0, 1e-9);
  ASSERT_EQ(r.clip.frames(), clip.frames());
  EXPECT_LT(max_joint_error(ft::forward_kinematics(skel, r.clip), ft::forward_kinematics(skel, clip), 55), 1e-4);
}

// The same motion on a copy of the skeleton whose arms rest 45° down (an A-pose): offsets below each
// shoulder turned by R (about the axis across the upper arm and the up axis: the arm is lowered, not
// twisted — a bone's direction cannot show twist), the BVH rotations compensated (L'_shoulder = L·R⁻¹,
// L'_below = R·L·R⁻¹) so the posed body is identical. Without rest-pose correction the arms would come
// out 45° off.
TEST(ConvertBvhRetarget, APosedSourceGivesTheSameSmplxPose) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::MotionClip clip = ft_test::beat2_excerpt();
  ft::Skeleton a_pose = skel;
  ft::MotionClip a_clip = clip;
  for (const char* side : {"left", "right"}) {
    const int shoulder = skel.index_of(std::string(side) + "_shoulder");
    const int elbow = skel.index_of(std::string(side) + "_elbow");
    const ft::Vec3 bone = skel.offset(elbow).normalized();
    const ft::Quat r(Eigen::AngleAxisd(M_PI / 4, bone.cross(ft::Vec3::UnitY()).normalized()));  // tip goes down
    std::vector<bool> below(55, false);
    for (int j = shoulder + 1; j < 55; ++j) below[j] = skel.parents[j] == shoulder || (skel.parents[j] > 0 && below[skel.parents[j]]);
    for (int j = 0; j < 55; ++j)
      if (below[j]) a_pose.rest.row(j) = (skel.rest_position(shoulder) + r * (skel.rest_position(j) - skel.rest_position(shoulder))).transpose();
    for (int t = 0; t < clip.frames(); ++t) {
      a_clip.set_rotation(t, shoulder, clip.rotation(t, shoulder) * r.conjugate());
      for (int j = 0; j < 55; ++j)
        if (below[j]) a_clip.set_rotation(t, j, r * clip.rotation(t, j) * r.conjugate());
    }
  }
  // The A-posed file really is a different rest pose with the same motion.
  ASSERT_LT(max_joint_error(ft::forward_kinematics(a_pose, a_clip), ft::forward_kinematics(skel, clip), 55), 1e-9);
  ft::RetargetConfig config;
  config.fps = clip.fps;
  const ft::RetargetResult r = ft::retarget_bvh(ft::smplx_bvh(a_pose, a_clip), skel, ft::BoneMap::builtin("smplx", skel), config);
  const ft::Matrix got = ft::forward_kinematics(skel, r.clip), want = ft::forward_kinematics(skel, clip);
  EXPECT_LT(max_joint_error(got, want, 55), 1e-4);
  // And each arm joint's local rotation is the SMPL-X one, twist included.
  for (int t = 0; t < clip.frames(); t += 10)
    for (const char* name : {"left_shoulder", "left_elbow", "right_wrist", "right_index2"}) {
      const int j = skel.index_of(name);
      EXPECT_LT(ft::angle_between(r.clip.rotation(t, j), clip.rotation(t, j)), 1e-3) << name << " frame " << t;
    }
}

// The same skeleton and motion exported Z up in centimetres (rest offsets, rotations and root path all
// turned by R = +90° about X, lengths × 100): axes and units are detected and undone.
TEST(ConvertBvhRetarget, ZUpCentimetreSourceComesOutYUpInMetres) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::MotionClip clip = ft_test::beat2_excerpt();
  const ft::Quat r(Eigen::AngleAxisd(M_PI / 2, ft::Vec3::UnitX()));
  ft::Skeleton z_up = skel;
  for (int j = 0; j < 55; ++j) z_up.rest.row(j) = (r * skel.rest_position(j)).transpose();
  ft::MotionClip z_clip = clip;
  for (int t = 0; t < clip.frames(); ++t) {
    for (int j = 0; j < 55; ++j) z_clip.set_rotation(t, j, r * clip.rotation(t, j) * r.conjugate());
    z_clip.translation.row(t) = (r * ft::Vec3(clip.translation.row(t).transpose())).transpose();
  }
  ft::BvhFile bvh = ft::smplx_bvh(z_up, z_clip);
  for (auto& joint : bvh.joints) joint.offset *= 100, joint.end_site *= 100;
  bvh.motion.leftCols(3) *= 100;  // the root's position channels come first
  ft::RetargetConfig config;
  config.fps = clip.fps;
  const ft::RetargetResult out = ft::retarget_bvh(bvh, skel, ft::BoneMap::builtin("smplx", skel), config);
  EXPECT_EQ(out.units, "cm");
  EXPECT_EQ(out.source_up, "+Z");
  EXPECT_LT(max_joint_error(ft::forward_kinematics(skel, out.clip), ft::forward_kinematics(skel, clip), 55), 1e-4);
}

struct FootStats {
  int contact_frames = 0;
  double spread_p95 = 0;     // |planted foot height − the clip's contact floor| (95th percentile), metres
  double offset_mean = 0;    // retargeted contact floor − the clip's lowest joint, metres
  double source_gap_p95 = 0; // |retargeted planted height − root_scale · source planted height| (p95)
  double travel_ratio = 0;   // retargeted pelvis travel / (source hips travel in metres × root scale)
  double heading_error_deg = 0;
  double worst_bone_deg = 0;  // worst_bone_direction_deg
};

double percentile95(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(0.95 * (v.size() - 1))];
}

// Contacts come from the SOURCE: a toe joint within 5 cm of its lowest height, moving slower than
// 0.25 m/s. The floor the retargeted feet must stand on is the median height of the planted SMPL-X foot
// joint (ball of the foot) — mocap toes sit a few cm above the clip's lowest joint, which is a crouch
// or a pointed foot — and every planted frame must be within 3 cm of it. The retargeted planted height
// must also follow the source's (scaled) planted height.
FootStats foot_stats(const std::string& file) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::BvhFile bvh = ft::read_bvh(file);
  const ft::BoneMap map = ft::choose_bone_map(bvh, skel);
  EXPECT_EQ(map.name, "cmu");
  const ft::RetargetResult r = ft::retarget_bvh(bvh, skel, map);
  EXPECT_EQ(r.units, "cmu");
  EXPECT_EQ(r.source_up, "+Y");
  const ft::Matrix src = ft::bvh_world_positions(bvh) * r.metres_per_unit;
  const ft::Matrix out = ft::forward_kinematics(skel, r.clip);
  const auto src_of = map.resolve(bvh, skel);
  const int stride = static_cast<int>(std::lround(r.source_fps / r.clip.fps));
  double src_floor = 1e9, out_floor = 1e9;
  for (int t = 0; t < src.rows(); ++t)
    for (int side : {10, 11}) src_floor = std::min(src_floor, src(t, 3 * src_of[side] + 1));
  for (int t = 0; t < out.rows(); ++t)
    for (int j = 0; j < 55; ++j) out_floor = std::min(out_floor, out(t, 3 * j + 1));
  std::vector<double> heights, gaps;
  for (int k = 1; k < out.rows() && k * stride + 1 < src.rows(); ++k) {
    for (int side : {10, 11}) {
      const int s = src_of[side];
      const ft::Vec3 now = ft::joint_at(src, k * stride, s), next = ft::joint_at(src, k * stride + 1, s);
      const double speed = (next - now).norm() * r.source_fps;
      if (now.y() - src_floor < 0.05 && speed < 0.25) {
        heights.push_back(out(k, 3 * side + 1) - out_floor);
        gaps.push_back(std::abs(out(k, 3 * side + 1) - r.root_scale * now.y()));
      }
    }
  }
  FootStats stats;
  stats.worst_bone_deg = worst_bone_direction_deg(bvh, map, r);
  stats.contact_frames = static_cast<int>(heights.size());
  if (heights.empty()) return stats;
  std::vector<double> sorted = heights;
  std::sort(sorted.begin(), sorted.end());
  const double contact_floor = sorted[sorted.size() / 2];
  std::vector<double> spread;
  for (double h : heights) spread.push_back(std::abs(h - contact_floor));
  stats.spread_p95 = percentile95(spread);
  stats.offset_mean = contact_floor;
  stats.source_gap_p95 = percentile95(gaps);
  const int hips = src_of[0];
  ft::Vec3 src_travel = ft::joint_at(src, src.rows() - 1, hips) - ft::joint_at(src, 0, hips);
  ft::Vec3 out_travel = ft::joint_at(out, out.rows() - 1, 0) - ft::joint_at(out, 0, 0);
  src_travel.y() = out_travel.y() = 0;
  stats.travel_ratio = out_travel.norm() / (src_travel.norm() * r.root_scale);
  stats.heading_error_deg = std::acos(std::clamp(src_travel.normalized().dot(out_travel.normalized()), -1.0, 1.0)) * 180 / M_PI;
  std::printf("[ retarget ] %s: %d planted-foot frames; within %.1f cm (p95) of the contact floor, which is %.1f cm "
              "above the lowest joint; %.1f cm (p95) from the scaled source; travel %.2f m (source %.2f m × root "
              "scale %.3f), ratio %.3f, direction off by %.2f°; worst bone direction %.3f°\n",
              fs::path(file).filename().c_str(), stats.contact_frames, 100 * stats.spread_p95, 100 * stats.offset_mean,
              100 * stats.source_gap_p95, out_travel.norm(), src_travel.norm(), r.root_scale, stats.travel_ratio,
              stats.heading_error_deg, stats.worst_bone_deg);
  return stats;
}

void expect_feet_on_the_floor_and_travel(const std::string& file) {
  const FootStats s = foot_stats(ft_test::shared_path(file));
  EXPECT_GT(s.contact_frames, 40);
  EXPECT_LT(s.spread_p95, 0.03);
  EXPECT_LT(s.source_gap_p95, 0.04);  // measured 3.0 cm (walk, crouching steps), 1.5 cm (jumps)
  EXPECT_LT(s.offset_mean, 0.08);
  EXPECT_NEAR(s.travel_ratio, 1.0, 0.05);
  EXPECT_LT(s.heading_error_deg, 5.0);
  EXPECT_LT(s.worst_bone_deg, 3.0);
}

TEST(ConvertBvhRetarget, CmuWalkKeepsFeetOnTheFloorAndTravel) { expect_feet_on_the_floor_and_travel("data/cmu/131_01.bvh"); }

TEST(ConvertBvhRetarget, CmuJumpsKeepFeetOnTheFloorAndTravel) { expect_feet_on_the_floor_and_travel("data/cmu/01_01.bvh"); }

TEST(ConvertBvhRetarget, BeatExcerptMapsFingersAndStandsUpright) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::BvhFile bvh = ft::read_bvh(ft_test::shared_path("data/beat/bvh_excerpt/10_kieks_0_96_96_1.bvh"));
  const ft::BoneMap map = ft::choose_bone_map(bvh, skel);
  EXPECT_EQ(map.name, "beat");
  const ft::RetargetResult r = ft::retarget_bvh(bvh, skel, map);
  EXPECT_EQ(r.units, "cm");
  EXPECT_EQ(r.mapped_joints, 52);  // all but jaw and eyes
  EXPECT_EQ(r.clip.frames(), 7);   // 39 frames at 120 fps = 0.317 s → 7 frames at 20 fps
  const ft::Matrix p = ft::forward_kinematics(skel, r.clip);
  // Head above the pelvis by about the SMPL-X rest distance; every mapped bone points where the
  // source bone points (directions agree even though lengths differ).
  EXPECT_GT(p(0, 3 * 15 + 1) - p(0, 1), 0.45);
  const double worst = worst_bone_direction_deg(bvh, map, r);
  std::printf("[ retarget ] BEAT excerpt: worst bone direction %.3f°\n", worst);
  EXPECT_LT(worst, 3.0);
}

TEST(ConvertBvh, CmuFilesBecomeCaptionedClipsAndBadFilesAreListed) {
  const fs::path scratch = ft_test::scratch_dir();
  std::ofstream(scratch / "broken.bvh") << "HIERARCHY\nROOT Hips\n{\n";
  ft::ConvertOptions options;
  options.output = (scratch / "data").string();
  ft::BvhConvertOptions bvh;
  bvh.captions_csv = ft_test::shared_path("data/cmu/descriptions.csv");
  const ft::ConvertSummary summary = ft::convert_bvh(
      {ft_test::shared_path("data/cmu/01_01.bvh"), ft_test::shared_path("data/cmu/131_01.bvh"), (scratch / "broken.bvh").string(),
       ft_test::shared_path("data/beat/bvh_excerpt/10_kieks_0_96_96_1.bvh")},
      bvh, options);
  EXPECT_EQ(summary.clips, 3);
  ASSERT_EQ(summary.skipped.size(), 1u);
  EXPECT_NE(summary.skipped[0].file.find("broken.bvh"), std::string::npos);
  EXPECT_NEAR(summary.minutes, (22.9 + 8.3) / 60.0, 0.02);
  EXPECT_NE(summary.text().find("10_kieks_0_96_96_1: map beat, 52 SMPL-X joints mapped, units cm"), std::string::npos)
      << summary.text();
  ft::TrainingDataset data = ft::TrainingDataset::load(options.output, "all");
  ASSERT_EQ(data.clips.size(), 3u);
  EXPECT_EQ(data.clips[2].id, "10_kieks_0_96_96_1");
  EXPECT_EQ(data.clips[2].motion.rows(), 6);  // 39 frames at 120 fps → 7 at 20 fps → 6 rows
  EXPECT_TRUE(data.clips[2].captions.empty());
  data.clips.pop_back();
  for (const auto& clip : data.clips) {
    EXPECT_EQ(clip.source, "bvh");
    ASSERT_EQ(clip.captions.size(), 1u);
    EXPECT_EQ(clip.motion.cols(), 659);
    EXPECT_EQ(clip.audio.size(), 0);
  }
  EXPECT_EQ(data.clips[0].captions[0], "playground - forward jumps, turn around");
}

TEST(ConvertBvh, BoneMapFilesAreCheckedLineByLine) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  ft_test::expect_error([&] { ft::BoneMap::parse("pelvis Hips\nleft_hnd LeftHand\n", "my.map", skel); }, "my.map:2");
  ft_test::expect_error([&] { ft::BoneMap::parse("pelvis\n", "my.map", skel); }, "no source bone");
  ft_test::expect_error([&] { ft::BoneMap::parse("pelvis Hips\npelvis Root\n", "my.map", skel); }, "twice");
  const ft::BoneMap map = ft::BoneMap::parse("# comment\npelvis mixamorig:Hips  # the root\n", "my.map", skel);
  ASSERT_EQ(map.entries.size(), 1u);
  EXPECT_EQ(map.entries[0].aliases[0], "mixamorig:Hips");
}

}  // namespace
