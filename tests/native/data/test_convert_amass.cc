// `convert amass`: Z-up SMPL-X npz (made from the BEAT2 clip turned to Z-up) cut and captioned by the
// real HumanML3D index.csv, with HumanML3D's head trims, tagged-caption sub-clips and file-name mapping.
#include "freetalker/data/convert_amass.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "freetalker/io/npy.h"
#include "freetalker/io/smplx_npz.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/motion/world_frame.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;

// 20 s of the BEAT2 talk at its 30 fps, turned so +Y becomes +Z (AMASS's frame).
ft::SmplxMotion z_up_motion(ft::MotionClip* y_up_at_20fps) {
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  ft::SmplxMotion m = ft::read_smplx_npz(ft_test::shared_path("data/beat2/2_scott_0_1_1.npz"));
  ft::MotionClip clip(600, 55, m.clip.fps);
  clip.rotations = m.clip.rotations.topRows(600);
  clip.translation = m.clip.translation.topRows(600);
  *y_up_at_20fps = ft::resample(clip, 20.0);
  m.clip = ft::transform_world(skel, clip, ft::Quat(Eigen::AngleAxisd(M_PI / 2, ft::Vec3::UnitX())), ft::Vec3::Zero());
  return m;
}

ft::MotionClip frames(const ft::MotionClip& c, int first, int last) {
  ft::MotionClip out(last - first, c.joints(), c.fps);
  out.rotations = c.rotations.middleRows(first, last - first);
  out.translation = c.translation.middleRows(first, last - first);
  return out;
}

TEST(ConvertAmass, HumanML3DIndexRangesTrimsAndCaptions) {
  const fs::path scratch = ft_test::scratch_dir();
  const fs::path amass = scratch / "AMASS";
  ft::MotionClip y_up;
  const ft::SmplxMotion motion = z_up_motion(&y_up);
  fs::create_directories(amass / "KIT/3");
  fs::create_directories(amass / "KIT/572");
  fs::create_directories(amass / "Eyes_Japan_Dataset/aita");
  ft::write_smplx_npz((amass / "KIT/3/kick_high_left02_stageii.npz").string(), motion);
  // index.csv names "turn-03-look at-aita_poses.npy"; the SMPL-X release writes spaces as '_'.
  ft::write_smplx_npz((amass / "Eyes_Japan_Dataset/aita/turn-03-look_at-aita_stageii.npz").string(), motion);
  std::ofstream(amass / "KIT/572/kick_high_left02_stageii.npz") << "not an npz";
  fs::create_directories(scratch / "texts");
  std::ofstream(scratch / "texts/000000.txt") << "a person kicks with the left leg#a/DET person/NOUN#0.0#0.0\n"
                                                 "a person raises a leg#a/DET person/NOUN#1.0#3.0\n";

  ft::ConvertOptions options;
  options.output = (scratch / "data").string();
  ft::AmassConvertOptions index;
  index.index_csv = ft_test::shared_path("data/humanml3d/index.csv");
  index.texts_dir = (scratch / "texts").string();
  const ft::ConvertSummary summary = ft::convert_amass(amass.string(), index, options);

  // Index rows present: 000000 (KIT/3, 0..117), 004821 (KIT/572: corrupt), 000033 and 001469 (Eyes_Japan).
  EXPECT_EQ(summary.clips, 4) << summary.text();
  ASSERT_EQ(summary.skipped.size(), 1u) << summary.text();
  EXPECT_NE(summary.skipped[0].file.find("KIT/572"), std::string::npos);
  EXPECT_NE(summary.text().find("1191 humanact12"), std::string::npos) << summary.text();

  const ft::TrainingDataset data = ft::TrainingDataset::load(options.output, "all");
  std::map<std::string, const ft::DatasetClip*> by_id;
  for (const auto& clip : data.clips) by_id[clip.id] = &clip;
  ASSERT_EQ(by_id.size(), 4u);
  const ft::DatasetClip& kick = *by_id.at("000000");
  EXPECT_EQ(kick.source, "amass");
  EXPECT_EQ(kick.motion.rows(), 116);
  EXPECT_EQ(kick.captions, std::vector<std::string>{"a person kicks with the left leg"});
  const ft::DatasetClip& raise = *by_id.at("000000_0");
  EXPECT_EQ(raise.motion.rows(), 39);  // [1 s, 3 s) of the range at 20 fps, T − 1 rows
  EXPECT_EQ(raise.captions, std::vector<std::string>{"a person raises a leg"});
  EXPECT_EQ(raise.split, kick.split);  // split by AMASS file
  EXPECT_EQ(by_id.at("000033")->split, by_id.at("001469")->split);

  // 000033 = Eyes_Japan [5, 205) after HumanML3D's 3 s head trim: exactly the Y-up motion's frames
  // [65, 265) at 20 fps (a missing trim, a wrong up axis or integer decimation would differ).
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::Matrix want = ft::encode_features(skel, frames(y_up, 65, 265));
  const ft::MatrixF& got = by_id.at("000033")->motion;
  ASSERT_EQ(got.rows(), want.rows());
  EXPECT_LT((got.cast<double>() - want).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(ConvertAmass, WithoutAnIndexEveryNpzIsOneClip) {
  const fs::path scratch = ft_test::scratch_dir();
  ft::MotionClip y_up;
  fs::create_directories(scratch / "AMASS/CMU/01");
  ft::write_smplx_npz((scratch / "AMASS/CMU/01/01_01_stageii.npz").string(), z_up_motion(&y_up));
  ft::ConvertOptions options;
  options.output = (scratch / "data").string();
  const ft::ConvertSummary summary = ft::convert_amass((scratch / "AMASS").string(), {}, options);
  EXPECT_EQ(summary.clips, 1);
  const ft::TrainingDataset data = ft::TrainingDataset::load(options.output, "all");
  ASSERT_EQ(data.clips.size(), 1u);
  EXPECT_EQ(data.clips[0].id, "CMU_01_01_01_stageii");
  EXPECT_EQ(data.clips[0].motion.rows(), y_up.frames() - 1);
  ft_test::expect_error([&] { ft::convert_amass((scratch / "nothing").string(), {}, options); }, "nothing");
}

// AMASS's SMPL+H files hold 52 joints (T×156): the hands must land on SMPL-X's hand joints 25..54,
// not on jaw/eyes/index (SMPL-X has jaw and eyes at 22..24).
TEST(ConvertAmass, SmplhPosesPutTheHandsOnSmplxHands) {
  const fs::path scratch = ft_test::scratch_dir();
  ft::MotionClip y_up;
  const ft::SmplxMotion motion = z_up_motion(&y_up);
  fs::create_directories(scratch / "AMASS/X");
  ft::write_smplx_npz((scratch / "AMASS/X/smplx.npz").string(), motion);
  ft::NpzFile members = ft::smplx_npz_members(motion, "smplh.npz");
  const ft::Matrix poses = members.at("poses").matrix();
  ft::Matrix smplh(poses.rows(), 156);
  smplh << poses.leftCols(66), poses.rightCols(90);
  members["poses"] = ft::NpyArray::from_matrix(smplh);
  ft::write_npz((scratch / "AMASS/X/smplh.npz").string(), members);
  ft::ConvertOptions options;
  options.output = (scratch / "data").string();
  EXPECT_EQ(ft::convert_amass((scratch / "AMASS").string(), {}, options).clips, 2);
  const ft::TrainingDataset data = ft::TrainingDataset::load(options.output, "all");
  ASSERT_EQ(data.clips.size(), 2u);
  const ft::MatrixF& a = data.clips[0].motion;
  const ft::MatrixF& b = data.clips[1].motion;
  const int hands = ft::FeatureLayout::kRotations + 6 * 24;  // 6D of joints 25..54
  EXPECT_LT((a.middleCols(hands, 6 * 30) - b.middleCols(hands, 6 * 30)).cwiseAbs().maxCoeff(), 1e-5);
}

}  // namespace
