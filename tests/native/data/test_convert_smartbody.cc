// `convert smartbody` on real clips of ../shared/data/smartbody: an ICT clip (.sk skeleton found in
// ../skeletons/) and a PNGestures clip (BVH skeleton), retargeted to SMPL-X at 20 fps, come out as a
// standing human: head well above the feet, hands below the head, feet on the floor, no NaN.
#include "freetalker/data/convert_smartbody.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "freetalker/data/training_dataset.h"
#include "freetalker/io/npy.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/motion_features.h"
#include "data/standing_human.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;

TEST(ConvertSmartBody, IctAndPerceptionNeuronClipsBecomeStandingCaptionedHumans) {
  const fs::path root = ft_test::shared_path("data/smartbody");
  const fs::path ict = root / "Gestures/motions/ChrBrad@Idle01_IndicateLeftLf01.skm";
  const fs::path pn = root / "PNGestures/motions/pointleft2.skm";
  if (!fs::exists(ict) || !fs::exists(pn)) GTEST_SKIP() << "no SmartBody data";
  const fs::path scratch = ft_test::scratch_dir();
  ft::ConvertOptions options;
  options.output = (scratch / "data").string();
  ft::SmartBodyConvertOptions sb;
  sb.positions = true;
  const ft::ConvertSummary summary = ft::convert_smartbody({ict.string(), pn.string()}, sb, options);
  EXPECT_EQ(summary.clips, 2);
  EXPECT_TRUE(summary.skipped.empty());
  // 86 frames at 30 fps (2.83 s) and 89 at 24 fps (3.67 s), each resampled to 20 fps.
  EXPECT_NEAR(summary.minutes, (85 / 30.0 + 88 / 24.0) / 60, 0.01);
  EXPECT_NE(summary.text().find("ChrBrad.sk: map smartbody, 55 SMPL-X joints mapped, units m"), std::string::npos) << summary.text();
  EXPECT_NE(summary.text().find("pnskeleton.bvh: map "), std::string::npos) << summary.text();

  const ft::TrainingDataset data = ft::TrainingDataset::load(options.output, "all");
  ASSERT_EQ(data.clips.size(), 2u);
  const ft::DatasetClip& brad = data.clips[0];
  EXPECT_EQ(brad.id, "Gestures_ChrBrad_Idle01_IndicateLeftLf01");
  EXPECT_EQ(brad.source, "smartbody");
  EXPECT_EQ(brad.motion.rows(), 56);  // 2.83 s at 20 fps = 57 frames → 56 rows
  EXPECT_EQ(brad.captions, std::vector<std::string>{"a person points to the left with the left hand"});
  EXPECT_EQ(data.clips[1].captions, std::vector<std::string>{"a person points to the left with the right hand"});
  for (const auto& clip : data.clips) ft_test::expect_standing_human(clip);

  // The raw names stay beside the dataset, with the decoded joints for contact sheets.
  const nlohmann::json labels = nlohmann::json::parse(std::ifstream(fs::path(options.output) / "labels.json"));
  EXPECT_EQ(labels["clips"][0]["action"], "ChrBrad@Idle01_IndicateLeftLf01");
  const ft::NpyArray joints = ft::read_npy((fs::path(options.output) / "positions" / (brad.id + ".npy")).string());
  EXPECT_EQ(joints.shape, (std::vector<std::size_t>{56, 165}));
}

TEST(ConvertSmartBody, MotionWithoutSkeletonIsSkippedWithTheReason) {
  const fs::path root = ft_test::shared_path("data/smartbody");
  const fs::path ict = root / "Gestures/motions/ChrBrad@Idle01_IndicateLeftLf01.skm";
  if (!fs::exists(ict)) GTEST_SKIP() << "no SmartBody data";
  const fs::path scratch = ft_test::scratch_dir();
  fs::create_directories(scratch / "alone");
  fs::copy_file(ict, scratch / "alone" / "lonely.skm");
  ft::ConvertOptions options;
  options.output = (scratch / "data").string();
  const ft::ConvertSummary summary = ft::convert_smartbody({ict.string(), (scratch / "alone").string()}, {}, options);
  EXPECT_EQ(summary.clips, 1);
  ASSERT_EQ(summary.skipped.size(), 1u);
  EXPECT_NE(summary.skipped[0].file.find("lonely.skm"), std::string::npos);
  EXPECT_NE(summary.skipped[0].reason.find("no skeleton"), std::string::npos) << summary.skipped[0].reason;
}

}  // namespace
