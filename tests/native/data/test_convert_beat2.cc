// `freetalker convert beat2` in the core: the real BEAT2 recording in ../shared/data/beat2 becomes a
// loadable training clip with aligned audio; bad files are skipped and listed; splits are fixed.
#include "freetalker/data/convert_beat2.h"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>

#include "freetalker/io/smplx_npz.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/motion_features.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;

// BEAT2's release layout: smplxflame_30/, wave16k/, textgrid/ — plus one corrupt npz.
fs::path beat2_release_layout(const fs::path& dir) {
  const std::string src = ft_test::shared_path("data/beat2/2_scott_0_1_1");
  fs::create_directories(dir / "smplxflame_30");
  fs::create_directories(dir / "wave16k");
  fs::create_directories(dir / "textgrid");
  fs::copy_file(src + ".npz", dir / "smplxflame_30/2_scott_0_1_1.npz");
  fs::copy_file(src + ".wav", dir / "wave16k/2_scott_0_1_1.wav");
  fs::copy_file(src + ".TextGrid", dir / "textgrid/2_scott_0_1_1.TextGrid");
  std::ofstream(dir / "smplxflame_30/9_broken_0_1_1.npz") << "this is not a zip archive";
  return dir;
}

TEST(ConvertBeat2, RealRecordingBecomesOneAlignedClipAndBadFilesAreListed) {
  const fs::path scratch = ft_test::scratch_dir();
  const fs::path input = beat2_release_layout(scratch / "BEAT2");
  ft::ConvertOptions options;
  options.output = (scratch / "data").string();
  std::vector<ft::ConvertProgress> progress;
  options.progress = [&](const ft::ConvertProgress& p) { progress.push_back(p); };
  const ft::ConvertSummary summary = ft::convert_beat2(input.string(), options);

  EXPECT_EQ(summary.clips, 1);
  EXPECT_EQ(summary.clips_with_audio, 1);
  ASSERT_EQ(summary.skipped.size(), 1u);
  EXPECT_NE(summary.skipped[0].file.find("9_broken_0_1_1.npz"), std::string::npos);
  EXPECT_NE(summary.text().find("9_broken_0_1_1.npz"), std::string::npos) << summary.text();
  EXPECT_NEAR(summary.minutes, 63.5 / 60.0, 0.02);  // 1906 frames at 30 fps
  ASSERT_GE(progress.size(), 3u);
  EXPECT_EQ(progress.back().done, progress.back().total);

  // A single recording is always train (it carries the statistics).
  const ft::TrainingDataset data = ft::TrainingDataset::load(options.output, "train");
  ASSERT_EQ(data.clips.size(), 1u);
  const ft::DatasetClip& clip = data.clips[0];
  EXPECT_EQ(clip.id, "2_scott_0_1_1");
  EXPECT_EQ(clip.source, "beat2");
  EXPECT_TRUE(clip.captions.empty());  // speech clips train with ∅ unless a caption is given
  EXPECT_EQ(clip.motion.cols(), 659);
  EXPECT_EQ(clip.audio.cols(), 1133);
  EXPECT_EQ(clip.audio.rows(), clip.motion.rows());
  EXPECT_NEAR(clip.motion.rows(), 1270, 2);  // 63.5 s at 20 fps, T − 1 rows
  // Speech is present: the energy channel is non-zero over a good share of the talk.
  int voiced = 0;
  for (int r = 0; r < clip.audio.rows(); ++r) voiced += clip.audio(r, ft::kAudioEnergy) > 0;
  EXPECT_GT(voiced, clip.audio.rows() / 3);
  EXPECT_EQ(data.mean.size(), 659u);

  // The features are the ones the encoder gives for the npz at 20 fps: decoding them puts the speaker
  // upright with the head ~1.5 m above the floor (a Z-up mix-up or a wrong rate would not).
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  const ft::DecodedMotion decoded = ft::decode_features(skel, clip.motion.cast<double>());
  const ft::Vec3 head = ft::joint_at(decoded.positions, 100, 15);
  EXPECT_GT(head.y(), 1.3);
  EXPECT_LT(head.y(), 1.8);

  // Transcript from the TextGrid words tier.
  std::ifstream transcript(fs::path(options.output) / "transcripts/2_scott_0_1_1.txt");
  std::string first;
  transcript >> first;
  EXPECT_EQ(first, "the");
  EXPECT_FALSE(fs::exists(fs::path(options.output) / ".convert-staging"));
}

TEST(ConvertBeat2, FlatFolderWithoutAudioOptionAndExistingDatasetNeedsAppend) {
  const fs::path scratch = ft_test::scratch_dir();
  ft::ConvertOptions options;
  options.output = (scratch / "data").string();
  options.audio = false;
  options.default_captions = {"a person talks and gestures"};
  const std::string flat = ft_test::shared_path("data/beat2");
  const ft::ConvertSummary summary = ft::convert_beat2(flat, options);
  EXPECT_EQ(summary.clips, 1);
  EXPECT_EQ(summary.clips_with_audio, 0);
  const ft::TrainingDataset data = ft::TrainingDataset::load(options.output, "all");
  ASSERT_EQ(data.clips.size(), 1u);
  EXPECT_EQ(data.clips[0].audio.size(), 0);
  EXPECT_EQ(data.clips[0].captions, options.default_captions);

  ft_test::expect_error([&] { ft::convert_beat2(flat, options); }, "--append");
  options.append = true;
  options.source = "beat2_again";
  const ft::ConvertSummary again = ft::convert_beat2(flat, options);
  EXPECT_EQ(again.previous_clips, 0);  // same id: replaced, not duplicated
  EXPECT_EQ(ft::TrainingDataset::load(options.output, "all").clips.at(0).source, "beat2_again");
}

TEST(ConvertBeat2, EveryFileBadIsAnErrorListingThem) {
  const fs::path scratch = ft_test::scratch_dir();
  std::ofstream(scratch / "a.npz") << "junk";
  ft::ConvertOptions options;
  options.output = (scratch / "data").string();
  ft_test::expect_error([&] { ft::convert_beat2(scratch.string(), options); }, "a.npz");
  EXPECT_FALSE(fs::exists(scratch / "data/dataset.json"));
  ft_test::expect_error([&] { ft::convert_beat2((scratch / "missing").string(), options); }, "missing");
}

TEST(ConvertBeat2, CancelLeavesTheOutputUntouched) {
  const fs::path scratch = ft_test::scratch_dir();
  std::atomic<bool> cancel{true};
  ft::ConvertOptions options;
  options.output = (scratch / "data").string();
  options.cancel = &cancel;
  EXPECT_THROW(ft::convert_beat2(ft_test::shared_path("data/beat2"), options), ft::Cancelled);
  EXPECT_FALSE(fs::exists(scratch / "data/dataset.json"));
  EXPECT_FALSE(fs::exists(scratch / "data/.convert-staging"));
}

TEST(ConvertSplits, EightOneOneByRecordingAndReproducible) {
  std::vector<std::string> ids;
  for (int i = 0; i < 50; ++i) ids.push_back("rec" + std::to_string(i));
  const auto a = ft::assign_splits(ids, 10);
  std::vector<std::string> reversed(ids.rbegin(), ids.rend());
  EXPECT_EQ(a, ft::assign_splits(reversed, 10));  // input order does not matter
  EXPECT_NE(a, ft::assign_splits(ids, 11));       // the seed does
  std::map<std::string, int> count;
  for (const auto& [id, split] : a) count[split]++;
  EXPECT_EQ(count["train"], 40);
  EXPECT_EQ(count["val"], 5);
  EXPECT_EQ(count["test"], 5);
  EXPECT_EQ(ft::assign_splits({"only"}, 10).at("only"), "train");
  EXPECT_EQ(ft::dataset_clip_id("KIT/3/walk 01"), "KIT_3_walk_01");
}

// The writer's clip-by-clip statistics equal TrainingDataset::compute_stats over the train split, and
// val/test clips do not leak into them.
TEST(ConvertSplits, WriterStatisticsAreThoseOfTheTrainSplit) {
  const fs::path scratch = ft_test::scratch_dir();
  std::vector<std::string> recordings;
  for (int i = 0; i < 10; ++i) recordings.push_back("rec" + std::to_string(i));
  ft::ConvertOptions options;
  options.output = (scratch / "data").string();
  ft::ConvertSummary summary;
  {
    ft::DatasetWriter writer(options, "test", recordings);
    for (int i = 0; i < 10; ++i) {
      ft::DatasetClip clip;
      clip.id = recordings[i];
      clip.motion = ft::MatrixF::Random(30 + i, 659) * static_cast<float>(1 + i);
      if (writer.split_of(recordings[i]) != "train") clip.motion.array() += 100.0f;  // would show in the mean
      writer.add(recordings[i], std::move(clip));
    }
    summary = writer.finish();
  }
  EXPECT_EQ(summary.clips_per_split["train"], 8);
  EXPECT_EQ(summary.clips_per_split["val"], 1);
  EXPECT_EQ(summary.clips_per_split["test"], 1);
  ft::TrainingDataset data = ft::TrainingDataset::load(options.output, "all");
  const std::vector<float> mean = data.mean, std = data.std;
  data.compute_stats("train");
  for (int d = 0; d < 659; ++d) {
    EXPECT_NEAR(mean[d], data.mean[d], 1e-4) << d;
    EXPECT_NEAR(std[d], data.std[d], 1e-4) << d;
  }
}

}  // namespace
