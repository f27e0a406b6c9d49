// Trimming held calibration poses: a synthetic leading T-pose (and trailing rest pose) around real
// BEAT2 motion is cut to the frame; CMU's cgspeed rest frame 0 and AnimatedDrawings' held T-pose are
// found in the real files; 100STYLE (no calibration frames) loses nothing; `convert bvh --trim none`
// keeps every frame.
#include "freetalker/data/bvh_trim.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "freetalker/data/convert_bvh.h"
#include "freetalker/io/smplx_npz.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;

bool have_shared(const std::string& rel) { return fs::exists(ft_test::shared_path(rel)); }

// The BEAT2 talk's first 60 frames as an SMPL-X BVH, with `before` frames of SMPL-X's rest T-pose in
// front (a little jitter on every angle, as a held pose has) and `after` at the end; the last
// `leaving` frames of the leading T-pose lower both arms 4° a frame (120°/s: no longer held).
ft::BvhFile talk_between_t_poses(int before, int after, int leaving = 0) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::MotionClip full = ft::read_smplx_npz(ft_test::shared_path("data/beat2/2_scott_0_1_1.npz")).clip;
  ft::MotionClip clip(60, 55, full.fps);
  clip.rotations = full.rotations.topRows(60);
  clip.translation = full.translation.topRows(60);
  const ft::BvhFile talk = ft::smplx_bvh(skel, clip);
  ft::BvhFile out = talk;
  out.motion.resize(before + talk.num_frames() + after, talk.num_channels());
  out.motion.middleRows(before, talk.num_frames()) = talk.motion;
  for (int t = 0; t < before + after; ++t) {
    const int row = t < before ? t : before + talk.num_frames() + (t - before);
    out.motion.row(row) = talk.motion.row(t < before ? 0 : talk.num_frames() - 1);
    for (std::size_t j = 1; j < talk.joints.size(); ++j)  // every joint but the root at rest, drifting ±0.3°
      for (int c = 0; c < 3; ++c) out.motion(row, talk.joints[j].channel_offset + c) = 0.3 * std::sin(0.1 * t + 0.9 * j + c);
  }
  for (int k = 1; k <= leaving; ++k)
    for (const auto& [name, sign] : {std::pair<const char*, double>{"left_shoulder", -1}, {"right_shoulder", 1}}) {
      const ft::BvhJoint& joint = talk.joints[talk.index_of(name)];
      const int z = static_cast<int>(std::find(joint.channels.begin(), joint.channels.end(), ft::BvhChannel::Zrotation) - joint.channels.begin());
      out.motion(before - leaving + k - 1, joint.channel_offset + z) += sign * 4.0 * k;  // about +Z: the arm's tip goes down
    }
  return out;
}

TEST(BvhTrim, SyntheticTPoseAroundRealMotionIsCutToTheFrame) {
  if (!have_shared("data/beat2/2_scott_0_1_1.npz")) GTEST_SKIP() << "no ../shared/data/beat2";
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::BvhFile bvh = talk_between_t_poses(45, 12, 6);
  const ft::BoneMap map = ft::BoneMap::builtin("smplx", skel);
  const ft::CalibrationTrim trim = ft::find_calibration_frames(bvh, skel, map);
  EXPECT_EQ(trim.start, 45);  // 39 held frames and the 6 on the way out (arms 4°…24° down)
  EXPECT_EQ(trim.end, 12);
  EXPECT_NEAR(trim.start_s, 45 * bvh.frame_time, 1e-12);
  const ft::BvhFile kept = ft::trim_bvh(bvh, trim);
  ASSERT_EQ(kept.num_frames(), 60);
  EXPECT_EQ(kept.motion.row(0), bvh.motion.row(45));
  // Nothing to cut in the talk itself.
  const ft::CalibrationTrim none = ft::find_calibration_frames(kept, skel, map);
  EXPECT_EQ(none.start + none.end, 0);
  // A take that is all T-pose leaves nothing: an error, not an empty clip.
  ft::BvhFile still = bvh;
  still.motion = bvh.motion.topRows(40);
  ft_test::expect_error([&] { ft::find_calibration_frames(still, skel, map); }, "all 40 frames are a held T-pose");
  ft_test::expect_error([&] { ft::trim_bvh(bvh, {60, 57, 0, 0}); }, "cannot drop 60 + 57 of 117 frames");
}

TEST(BvhTrim, RealTakesLoseTheirCalibrationFramesOnly) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  struct Case {
    const char* file;
    int min_start, max_start;
  };
  // 01_01: cgspeed's frame 0 is the rest T-pose; dab: 1.2 s of held T-pose at 30 fps, 0.3 s leaving it;
  // Angry_FW: already walking in frame 0 (its second of standing still at the end is motion).
  int checked = 0;
  for (const Case& c : {Case{"data/cmu/01_01.bvh", 1, 1}, Case{"data/animated-drawings/dab.bvh", 40, 50},
                        Case{"data/100style/Angry_FW.bvh", 0, 0}, Case{"data/cmu/131_01.bvh", 0, 0}}) {
    if (!have_shared(c.file)) continue;
    const ft::BvhFile bvh = ft::read_bvh(ft_test::shared_path(c.file));
    const ft::CalibrationTrim trim = ft::find_calibration_frames(bvh, skel, ft::choose_bone_map(bvh, skel));
    std::printf("[ trim ] %s: %d + %d frames (%.2f s + %.2f s)\n", c.file, trim.start, trim.end, trim.start_s, trim.end_s);
    EXPECT_GE(trim.start, c.min_start) << c.file;
    EXPECT_LE(trim.start, c.max_start) << c.file;
    EXPECT_EQ(trim.end, 0) << c.file;
    ++checked;
  }
  if (checked == 0) GTEST_SKIP() << "no ../shared/data";
}

TEST(BvhTrim, ConvertReportsTheTrimAndTrimNoneKeepsEveryFrame) {
  if (!have_shared("data/animated-drawings/dab.bvh")) GTEST_SKIP() << "no ../shared/data/animated-drawings";
  const fs::path scratch = ft_test::scratch_dir();
  const std::string file = ft_test::shared_path("data/animated-drawings/dab.bvh");
  ft::ConvertOptions options;
  options.output = (scratch / "auto").string();
  ft::BvhConvertOptions bvh;
  const ft::ConvertSummary trimmed = ft::convert_bvh({file}, bvh, options);
  EXPECT_NE(trimmed.text().find("dab: map animated_drawings, 24 SMPL-X joints mapped"), std::string::npos) << trimmed.text();
  EXPECT_NE(trimmed.text().find("; trimmed 45 + 0 frames (1.50 s + 0.00 s)"), std::string::npos) << trimmed.text();
  options.output = (scratch / "none").string();
  bvh.trim = "none";
  const ft::ConvertSummary whole = ft::convert_bvh({file}, bvh, options);
  EXPECT_NE(whole.text().find("trimmed 0 + 0 frames"), std::string::npos) << whole.text();
  ASSERT_EQ(trimmed.plausibility.size(), 1u);
  ASSERT_EQ(whole.plausibility.size(), 1u);
  // 339 frames at 30 fps → 226 frames at 20 fps, 225 rows; the trimmed take is 45 frames (30 rows) shorter.
  EXPECT_EQ(whole.plausibility[0].frames, 225);
  EXPECT_NEAR(whole.plausibility[0].frames - trimmed.plausibility[0].frames, 30, 1);
  bvh.trim = "sometimes";
  ft_test::expect_error([&] { ft::convert_bvh({file}, bvh, options); }, "'trim' must be auto or none");
}

}  // namespace
