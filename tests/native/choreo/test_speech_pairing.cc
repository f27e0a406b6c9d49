// `freetalker pair-speech` (speech_pairing.h) and the recording chains `synth --recording-chains` uses.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "freetalker/choreo/espeak_speech.h"
#include "freetalker/choreo/recording_chain.h"
#include "freetalker/choreo/speech_pairing.h"
#include "freetalker/choreo/synthetic_dataset.h"
#include "freetalker/conditions/audio_features.h"
#include "freetalker/data/training_dataset.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/motion/skeleton.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;

double rms_db(const std::vector<float>& x) {
  double sum = 0;
  for (float v : x) sum += double(v) * v;
  return 10 * std::log10(sum / double(x.size()));
}

TEST(RecordingChain, ChangesLevelAndNoiseFloorDeterministically) {
  std::vector<float> tone(16000);
  for (size_t i = 0; i < tone.size(); ++i) tone[i] = float(0.3 * std::sin(2 * 3.14159265358979 * 220 * double(i) / 16000));
  std::vector<float> silence(16000, 0.0f);
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const ft::RecordingChain chain = ft::RecordingChain::draw(seed);
    EXPECT_GE(chain.gain_db, -20);
    EXPECT_LE(chain.gain_db, 6);
    EXPECT_EQ(chain.apply(tone), ft::RecordingChain::draw(seed).apply(tone));
    // A quiet chain lowers the level by its gain (filters aside: 220 Hz passes both band limits' passbands
    // only roughly, so without a high-pass).
    if (chain.highpass_hz == 0 && chain.gain_db < -3) EXPECT_NEAR(rms_db(chain.apply(tone)) - rms_db(tone), chain.gain_db, 1.5) << seed;
    // Silence comes out at the noise floor (filtered noise is at most as loud).
    EXPECT_LT(rms_db(chain.apply(silence)), chain.noise_dbfs + 0.5) << seed;
    EXPECT_GT(rms_db(chain.apply(silence)), chain.noise_dbfs - 12) << seed;
  }
}

// Real gestures get speech whose stressed syllable is at the stroke: the new clips have audio row for
// row, keep the split, have no caption, and running it again replaces them with the same bytes.
TEST(SpeechPairing, PutsTheLoudSyllableOnTheStrokeAndReplacesEarlierPairs) {
  if (!ft::espeak_available()) GTEST_SKIP() << "espeak-ng not installed";
  const fs::path dir = ft_test::scratch_dir();
  ft::SynthConfig synth;
  synth.out = (dir / "data").string();
  synth.clips = 6;
  synth.seed = 4;
  synth.actions = {"wave_right", "point_left", "clap"};
  ft::synthesize_dataset(synth);
  ft::SpeechPairingConfig cfg;
  cfg.dataset = synth.out;
  cfg.source = "synthetic_text";
  cfg.takes = 2;
  cfg.recording_chains = false;   // clean speech: its energy peaks are the ones the pairing placed
  const ft::SpeechPairingReport r = ft::pair_speech(cfg);
  EXPECT_EQ(r.source_clips, 6);
  EXPECT_EQ(r.pairs, 12);
  const ft::TrainingDataset data = ft::TrainingDataset::load(synth.out, "all");
  ASSERT_EQ(data.clips.size(), 18u);
  const ft::Skeleton skel = ft::Skeleton::smplx_neutral();
  int loud_at_stroke = 0;
  for (const auto& clip : data.clips) {
    if (clip.source != "synthetic_text_speech") continue;
    const auto original = std::find_if(data.clips.begin(), data.clips.end(),
                                       [&](const ft::DatasetClip& c) { return clip.id.rfind(c.id + "_speech", 0) == 0; });
    ASSERT_NE(original, data.clips.end()) << clip.id;
    EXPECT_EQ(clip.split, original->split);
    EXPECT_EQ(clip.motion, original->motion);
    EXPECT_TRUE(clip.captions.empty());
    ASSERT_EQ(clip.audio.rows(), clip.motion.rows());
    // The stroke as the pairing defines it (both wrists' speed, summed over 3 frames); 0.1 s after it
    // the voice peaks: one of the three loudest energy peaks of the clip lies within a frame of there.
    const ft::Matrix joints = ft::decode_features(skel, clip.motion.cast<double>(), 20.0).positions;
    std::vector<double> speed(size_t(joints.rows()), 0.0);
    for (Eigen::Index k = 1; k < joints.rows(); ++k)
      for (int j : {20, 21}) speed[size_t(k)] += (joints.block<1, 3>(k, 3 * j) - joints.block<1, 3>(k - 1, 3 * j)).norm();
    int stroke = 0;
    double fastest = -1;
    for (size_t k = 1; k + 1 < speed.size(); ++k)
      if (speed[k - 1] + speed[k] + speed[k + 1] > fastest) fastest = speed[k - 1] + speed[k] + speed[k + 1], stroke = int(k);
    std::vector<int> peaks;
    for (Eigen::Index k = 1; k + 1 < clip.audio.rows(); ++k) {
      const float e = clip.audio(k, ft::kAudioEnergy);
      if (e > 0 && e >= clip.audio(k - 1, ft::kAudioEnergy) && e > clip.audio(k + 1, ft::kAudioEnergy)) peaks.push_back(int(k));
    }
    std::sort(peaks.begin(), peaks.end(), [&](int x, int y) { return clip.audio(x, ft::kAudioEnergy) > clip.audio(y, ft::kAudioEnergy); });
    bool hit = false;
    for (size_t i = 0; i < std::min<size_t>(3, peaks.size()); ++i) hit = hit || std::abs(peaks[i] - (stroke + 2)) <= 1;
    loud_at_stroke += hit;
  }
  EXPECT_GE(loud_at_stroke, 11) << "of 12 pairs";
  // Again: the same 12 pairs, byte for byte, not 24.
  std::ifstream before(fs::path(synth.out) / "audio" / (data.clips.back().id + ".npy"), std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(before)), {});
  ft::pair_speech(cfg);
  EXPECT_EQ(ft::TrainingDataset::load(synth.out, "all").clips.size(), 18u);
  std::ifstream after(fs::path(synth.out) / "audio" / (data.clips.back().id + ".npy"), std::ios::binary);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(after)), {}), bytes);
  cfg.source = "nobody";
  ft_test::expect_error([&] { ft::pair_speech(cfg); }, "nobody");
}

}  // namespace
