// The training-dataset reader (DESIGN §10): round trip, validation messages, window sampling.
#include "freetalker/data/training_dataset.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "freetalker/base/error.h"
#include "freetalker/io/npy.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Small dims keep the files tiny; the format does not care about the model's 659/1133/512.
constexpr int kMotionDim = 6, kAudioDim = 3, kTextDim = 4;

ft::MatrixF ramp(int rows, int cols, float offset) {
  ft::MatrixF m(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) m(r, c) = offset + 0.1f * r + 0.01f * c;
  return m;
}

ft::DatasetClip make_clip(const std::string& id, const std::string& source, const std::string& split, int rows,
                          bool audio, int captions) {
  ft::DatasetClip clip;
  clip.id = id;
  clip.source = source;
  clip.split = split;
  clip.motion = ramp(rows, kMotionDim, static_cast<float>(id.size()));
  if (audio) clip.audio = ramp(rows, kAudioDim, 1.0f);
  if (captions > 0) {
    clip.text = ramp(captions, kTextDim, 2.0f);
    for (int k = 0; k < captions; ++k) clip.captions.push_back("caption " + std::to_string(k));
  }
  return clip;
}

// speech: 2 train clips with audio (one of them short), 1 val; text: 1 train clip with 3 captions, 1 test.
fs::path write_dataset(const fs::path& dir, const std::map<std::string, double>& weights = {}) {
  ft::TrainingDataset data;
  data.motion_dim = kMotionDim;
  data.audio_dim = kAudioDim;
  data.text_dim = kTextDim;
  data.clips = {make_clip("talk_a", "speech", "train", 50, true, 0), make_clip("talk_b", "speech", "train", 8, true, 0),
                make_clip("talk_c", "speech", "val", 30, true, 0), make_clip("wave", "text", "train", 40, false, 3),
                make_clip("bow", "text", "test", 20, false, 1)};
  data.source_weights = weights;
  for (const auto& clip : data.clips) ft::TrainingDataset::write_clip(dir.string(), clip);
  data.compute_stats("train");
  data.write_stats(dir.string());
  ft::TrainingDataset::write_manifest(dir.string(), data);
  return dir;
}

json read_json(const fs::path& file) {
  std::ifstream in(file);
  return json::parse(in);
}

void write_json(const fs::path& file, const json& value) { std::ofstream(file) << value.dump(1); }

template <class Body>
std::string error_of(Body&& body) {
  try {
    body();
  } catch (const ft::Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(TrainingDataset, RoundTripKeepsClipsOfTheSplit) {
  const fs::path dir = write_dataset(ft_test::scratch_dir());
  EXPECT_FALSE(fs::exists(dir / "dataset.json.tmp"));
  const ft::TrainingDataset train = ft::TrainingDataset::load(dir.string());
  ASSERT_EQ(train.clips.size(), 3u);
  EXPECT_EQ(train.motion_dim, kMotionDim);
  EXPECT_EQ(train.fps, 20);
  const ft::DatasetClip& talk = train.clips[0];
  EXPECT_EQ(talk.id, "talk_a");
  EXPECT_EQ(talk.motion_file, "motion/talk_a.npy");
  EXPECT_EQ(talk.audio_file, "audio/talk_a.npy");
  EXPECT_TRUE(talk.text_file.empty());
  EXPECT_EQ(talk.motion.rows(), 50);
  EXPECT_FLOAT_EQ(talk.motion(3, 2), 6.0f + 0.3f + 0.02f);
  EXPECT_EQ(talk.audio.rows(), 50);
  const ft::DatasetClip& wave = train.clips[2];
  EXPECT_EQ(wave.text.rows(), 3);
  EXPECT_EQ(wave.captions.size(), 3u);
  EXPECT_EQ(wave.audio.size(), 0);
  EXPECT_DOUBLE_EQ(train.source_weights.at("speech"), 0.5);  // default: equal per source present
  EXPECT_DOUBLE_EQ(train.source_weights.at("text"), 0.5);
  EXPECT_NEAR(train.total_minutes(), (50 + 8 + 40) / 20.0 / 60.0, 1e-12);
  ASSERT_EQ(train.mean.size(), static_cast<std::size_t>(kMotionDim));
  for (float s : train.std) EXPECT_GE(s, 1e-3f);

  EXPECT_EQ(ft::TrainingDataset::load(dir.string(), "val").clips.size(), 1u);
  const ft::TrainingDataset test = ft::TrainingDataset::load(dir.string(), "test");
  ASSERT_EQ(test.clips.size(), 1u);
  EXPECT_EQ(test.source_weights.size(), 1u);  // only the sources present in the split
  EXPECT_EQ(ft::TrainingDataset::load(dir.string(), "all").clips.size(), 5u);
  EXPECT_EQ(train.audio_features.to_json(), ft::AudioFeatureConfig{}.to_json());
  EXPECT_NE(error_of([&] { ft::TrainingDataset::load(dir.string(), "holdout"); }).find("holdout"), std::string::npos);
}

TEST(TrainingDataset, ComputeStatsIsMeanAndFlooredStd) {
  ft::TrainingDataset data;
  data.motion_dim = 2;
  ft::DatasetClip a, b;
  a.split = b.split = "train";
  a.motion = ft::MatrixF(2, 2);
  a.motion << 1, 5, 3, 5;
  b.motion = ft::MatrixF(1, 2);
  b.motion << 2, 5;
  data.clips = {a, b};
  data.compute_stats();
  EXPECT_FLOAT_EQ(data.mean[0], 2.0f);
  EXPECT_FLOAT_EQ(data.std[0], std::sqrt(2.0f / 3.0f));
  EXPECT_FLOAT_EQ(data.mean[1], 5.0f);
  EXPECT_FLOAT_EQ(data.std[1], 1e-3f);  // constant dimension: floored
}

// A short "real" clip drawn for half of the windows against one long "synthetic" clip (990 rows): the
// row-weighted mean barely sees it; the window-weighted mean sits halfway, as the training windows see it.
TEST(TrainingDataset, WindowStatsWeighRowsAsTrainingWindowsSeeThem) {
  ft::TrainingDataset data;
  data.motion_dim = 1;
  ft::DatasetClip synthetic, real;
  synthetic.source = "synthetic";
  real.source = "real";
  synthetic.split = real.split = "train";
  synthetic.motion = ft::MatrixF::Constant(990, 1, 0.0f);
  real.motion = ft::MatrixF::Constant(10, 1, 10.0f);
  data.clips = {synthetic, real};
  data.source_weights = {{"synthetic", 0.5}, {"real", 0.5}};
  data.compute_stats();
  EXPECT_NEAR(data.mean[0], 0.1f, 1e-6);  // 100 / 1000 rows
  // Windows of 10 rows, half from each clip: as many real rows are seen as synthetic ones.
  std::vector<float> mean, std;
  data.compute_window_stats(10, mean, std);
  EXPECT_NEAR(mean[0], 5.0f, 1e-4);
  EXPECT_NEAR(std[0], 5.0f, 1e-4);
  EXPECT_NEAR(data.mean[0], 0.1f, 1e-6);  // the dataset's own stats are left as stored
  data.source_weights = {{"synthetic", 1.0}, {"real", 0.0}};  // a source left out counts for nothing
  data.compute_window_stats(10, mean, std);
  EXPECT_NEAR(mean[0], 0.0f, 1e-6);
  ft_test::expect_error([&] { data.compute_window_stats(0, mean, std); }, "at least 1 frame");
}

TEST(TrainingDataset, ValidationErrorsNameTheFileAndClip) {
  const fs::path dir = write_dataset(ft_test::scratch_dir());
  const fs::path manifest_file = dir / "dataset.json";
  const json good = read_json(manifest_file);
  const auto load_error = [&](const json& manifest) {
    write_json(manifest_file, manifest);
    return error_of([&] { ft::TrainingDataset::load(dir.string()); });
  };
  const auto expect_mentions = [](const std::string& message, std::initializer_list<const char*> parts) {
    for (const char* part : parts) EXPECT_NE(message.find(part), std::string::npos) << message << "\nlacks: " << part;
  };

  json m = good;
  m["clips"][1]["motion"] = "motion/nowhere.npy";
  expect_mentions(load_error(m), {"dataset.json", "talk_b", "motion/nowhere.npy", "does not exist"});

  m = good;
  m["motion_dim"] = kMotionDim + 1;
  expect_mentions(load_error(m), {"talk_a", "motion/talk_a.npy", "shape 50×6", "rows × 7"});

  m = good;
  m["colour"] = "blue";
  expect_mentions(load_error(m), {"dataset.json", "unknown key", "'colour'"});

  m = good;
  m["clips"][3]["caption"] = "typo";
  expect_mentions(load_error(m), {"clip 'wave'", "unknown key", "'caption'"});

  m = good;
  m["version"] = 2;
  expect_mentions(load_error(m), {"version 2", "newer"});

  m = good;
  m["clips"][0]["split"] = "training";
  expect_mentions(load_error(m), {"talk_a", "training"});

  m = good;
  m["clips"][1]["id"] = "talk_a";
  expect_mentions(load_error(m), {"talk_a", "duplicate"});

  m = good;
  m["clips"][0]["motion"] = "../elsewhere.npy";
  expect_mentions(load_error(m), {"talk_a", "must not leave"});

  m = good;
  m["clips"][3]["captions"].push_back("one too many");
  expect_mentions(load_error(m), {"wave", "4 captions", "3 text embeddings"});

  m = good;
  m["source_weights"] = {{"speech", 1.0}, {"mocap", 1.0}};
  expect_mentions(load_error(m), {"source_weights", "'mocap'", "no clip"});

  m = good;
  m["source_weights"] = {{"speech", 1.0}};
  expect_mentions(load_error(m), {"source_weights", "no weight for source 'text'"});

  m = good;
  m["clips"][0]["audio"] = "audio/talk_b.npy";  // 8 rows against 50 motion rows
  expect_mentions(load_error(m), {"talk_a", "audio has 8 rows", "motion has 50"});
  write_json(manifest_file, good);

  ft::MatrixF bad = ramp(40, kMotionDim, 0.0f);
  bad(7, 2) = std::numeric_limits<float>::quiet_NaN();
  ft::write_npy((dir / "motion/wave.npy").string(),
                ft::NpyArray::from_values({40, kMotionDim}, std::vector<double>(bad.data(), bad.data() + bad.size()),
                                          ft::NpyDType::f32));
  expect_mentions(error_of([&] { ft::TrainingDataset::load(dir.string()); }),
                  {"clip 'wave'", "motion/wave.npy", "NaN", "row 7, column 2"});
  // A broken clip of another split is not read: val loads fine.
  EXPECT_NO_THROW(ft::TrainingDataset::load(dir.string(), "val"));

  ft::write_npy((dir / "stats/std.npy").string(), ft::NpyArray::from_values({kMotionDim}, std::vector<double>(kMotionDim, 0.0)));
  expect_mentions(error_of([&] { ft::TrainingDataset::load(dir.string(), "val"); }), {"std.npy", "positive"});
  fs::remove(dir / "stats/std.npy");
  expect_mentions(error_of([&] { ft::TrainingDataset::load(dir.string(), "val"); }), {"std.npy", "missing"});
  expect_mentions(error_of([&] { ft::TrainingDataset::load((dir / "nothing").string()); }), {"dataset.json", "cannot open"});
}

TEST(TrainingDataset, WindowsFollowSourceWeightsAndClipLengths) {
  const fs::path dir = write_dataset(ft_test::scratch_dir(), {{"speech", 3.0}, {"text", 1.0}});
  const ft::TrainingDataset data = ft::TrainingDataset::load(dir.string());
  EXPECT_DOUBLE_EQ(data.source_weights.at("speech"), 0.75);
  std::mt19937_64 rng(7);
  constexpr int kDraws = 8000;
  int speech = 0, short_clip = 0, dropped = 0, captioned = 0;
  std::vector<int> caption_counts(3, 0);
  for (int i = 0; i < kDraws; ++i) {
    const ft::TrainingWindow w = data.sample_window(rng, 20, 0.25);
    const ft::DatasetClip& clip = data.clips[static_cast<std::size_t>(w.clip)];
    ASSERT_EQ(w.length, std::min<int>(20, static_cast<int>(clip.motion.rows())));
    ASSERT_GE(w.start, 0);
    ASSERT_LE(w.start + w.length, clip.motion.rows());
    if (clip.source == "speech") {
      ++speech;
      ASSERT_EQ(w.caption, -1);  // no text: always ∅
      if (clip.id == "talk_b") ++short_clip;
    } else {
      ++captioned;
      if (w.caption < 0) ++dropped;
      else ++caption_counts[static_cast<std::size_t>(w.caption)];
    }
  }
  EXPECT_NEAR(speech / double(kDraws), 0.75, 0.03);
  EXPECT_NEAR(short_clip / double(speech), 0.5, 0.04);  // uniform clip within the source
  EXPECT_NEAR(dropped / double(captioned), 0.25, 0.04);
  for (int count : caption_counts) EXPECT_NEAR(count / double(captioned - dropped), 1.0 / 3.0, 0.05);

  std::mt19937_64 first(42), second(42);
  for (int i = 0; i < 50; ++i) {
    const ft::TrainingWindow a = data.sample_window(first, 30, 0.1), b = data.sample_window(second, 30, 0.1);
    ASSERT_EQ(a.clip, b.clip);
    ASSERT_EQ(a.start, b.start);
    ASSERT_EQ(a.caption, b.caption);
  }
  EXPECT_THROW(data.sample_window(rng, 0, 0.1), ft::Error);
  EXPECT_THROW(data.sample_window(rng, 20, 1.5), ft::Error);
}

TEST(TrainingDataset, StartsCoverTheWholeClip) {
  const fs::path dir = write_dataset(ft_test::scratch_dir(), {{"speech", 1.0}, {"text", 0.0}});
  ft::TrainingDataset data = ft::TrainingDataset::load(dir.string());
  data.clips.resize(1);  // talk_a only: 50 rows, windows of 45 start at 0..5
  std::mt19937_64 rng(3);
  std::vector<int> starts(6, 0);
  for (int i = 0; i < 600; ++i) ++starts.at(static_cast<std::size_t>(data.sample_window(rng, 45, 0.0).start));
  for (int count : starts) EXPECT_GT(count, 60);
}

}  // namespace
