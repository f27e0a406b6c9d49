// `convert asf` on real HDM05 clips of ../shared/data/hdm05: the actor's ASF found in ../asf/, 120 fps
// from the name, retargeted to SMPL-X at 20 fps and captioned from the class; the result stands as a
// human (head well above the feet, hands below the head, feet on the floor, no NaN).
#include "freetalker/data/convert_asf.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "freetalker/data/training_dataset.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/motion_features.h"
#include "data/standing_human.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;

TEST(ConvertAsf, Hdm05ClipsBecomeStandingCaptionedHumans) {
  const fs::path amc = ft_test::shared_path("data/hdm05/amc");
  const fs::path deposit = amc / "HDM_bd_depositFloorR_001_120.amc", squat = amc / "HDM_tr_squat1Reps_041_120.amc";
  if (!fs::exists(deposit) || !fs::exists(squat)) GTEST_SKIP() << "no HDM05 data";
  const fs::path scratch = ft_test::scratch_dir();
  ft::ConvertOptions options;
  options.output = (scratch / "data").string();
  options.source = "hdm05";
  ft::AsfConvertOptions asf;
  asf.positions = true;
  const ft::ConvertSummary summary = ft::convert_asf({deposit.string(), squat.string()}, asf, options);
  EXPECT_EQ(summary.clips, 2);
  EXPECT_TRUE(summary.skipped.empty());
  EXPECT_NE(summary.text().find("HDM_bd.asf: map asf, 21 SMPL-X joints mapped, +Y up"), std::string::npos) << summary.text();
  EXPECT_NE(summary.text().find("HDM_tr.asf: map asf"), std::string::npos) << summary.text();
  EXPECT_NE(summary.text().find("120 fps"), std::string::npos) << summary.text();

  const ft::TrainingDataset data = ft::TrainingDataset::load(options.output, "all");
  ASSERT_EQ(data.clips.size(), 2u);
  EXPECT_EQ(data.clips[0].id, "HDM_bd_depositFloorR_001_120");
  EXPECT_EQ(data.clips[0].source, "hdm05");
  EXPECT_EQ(data.clips[0].motion.rows(), 50);  // 301 frames at 120 fps (2.5 s) → 51 at 20 fps → 50 rows
  EXPECT_EQ(data.clips[0].captions,
            std::vector<std::string>{"a person bends down and puts something on the floor with the right hand"});
  EXPECT_EQ(data.clips[1].captions, std::vector<std::string>{"a person does one squat"});
  for (const auto& clip : data.clips) ft_test::expect_standing_human(clip);

  const nlohmann::json labels = nlohmann::json::parse(std::ifstream(fs::path(options.output) / "labels.json"));
  EXPECT_EQ(labels["clips"][1]["action"], "squat1Reps");
  EXPECT_TRUE(fs::exists(fs::path(options.output) / "positions" / "HDM_tr_squat1Reps_041_120.npy"));
}

TEST(ConvertAsf, SkeletonIsPickedByNameAndMissingOnesAreReported) {
  const fs::path amc = ft_test::shared_path("data/hdm05/amc/HDM_bd_squat1Reps_001_120.amc");
  const fs::path wrong = ft_test::shared_path("data/hdm05/asf/HDM_tr.asf"), right = ft_test::shared_path("data/hdm05/asf/HDM_bd.asf");
  if (!fs::exists(amc)) GTEST_SKIP() << "no HDM05 data";
  const fs::path scratch = ft_test::scratch_dir();
  ft::ConvertOptions options;
  options.output = (scratch / "data").string();
  ft::AsfConvertOptions asf;
  asf.skeletons = {wrong.string(), right.string()};
  const ft::ConvertSummary summary = ft::convert_asf({amc.string()}, asf, options);
  EXPECT_NE(summary.text().find("HDM_bd.asf: map asf"), std::string::npos) << summary.text();
  // A CMU-style name with two skeletons to choose from and neither named like it is skipped.
  fs::copy_file(amc, scratch / "07_01.amc");
  options.output = (scratch / "data2").string();
  ft_test::expect_error([&] { ft::convert_asf({(scratch / "07_01.amc").string()}, asf, options); }, "no .asf skeleton named like this motion");
}

}  // namespace
