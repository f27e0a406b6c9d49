// The choreographer's speech-driven gestures (strokes on onsets, size from energy, rest in pauses) and
// `freetalker synth`'s dataset (TrainingDataset::load accepts it, labels sidecar, determinism per clip).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "freetalker/base/error.h"
#include "freetalker/choreo/choreographer.h"
#include "freetalker/choreo/espeak_speech.h"
#include "freetalker/choreo/synthetic_dataset.h"
#include "freetalker/conditions/audio_features.h"
#include "freetalker/data/training_dataset.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/motion_features.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;
using ft::Vec3;

const ft::Skeleton& skel() {
  static const ft::Skeleton s = ft::Skeleton::smplx_neutral();
  return s;
}

// 8 s of "speech": onsets every 0.3–0.7 s, loud, with a silent pause over [3.5, 5.0).
ft::SpeechCue synthetic_cue(std::uint64_t seed, double quiet_level = 1.0) {
  std::mt19937_64 rng(seed);
  ft::SpeechCue cue;
  cue.seconds = 8.0;
  for (double t = 0.4; t < 7.8; t += 0.3 + 0.4 * (rng() >> 11) * 0x1.0p-53)
    if (t < 3.4 || t >= 5.1) cue.onsets.push_back(t);
  for (int k = 0; k <= 160; ++k) {
    const double t = k / 20.0;
    cue.energy.push_back(t >= 3.4 && t < 5.1 ? 0.0 : t < 3.4 ? quiet_level : 1.0);
  }
  return cue;
}

struct Gesture {
  ft::ChoreoClip c;
  ft::Matrix pos;
  std::vector<int> wrists;
};

Gesture gesture(const ft::SpeechCue& cue, std::uint64_t seed) {
  ft::SpeechGestureOptions o;
  o.locomotion_probability = 0.0;
  Gesture g{ft::choreograph_speech(cue, seed, skel(), {}, o), {}, {}};
  g.pos = ft::forward_kinematics(skel(), g.c.clip);
  const std::string hand = g.c.params["gesture_hand"];
  if (hand != "right") g.wrists.push_back(20);
  if (hand != "left") g.wrists.push_back(21);
  return g;
}

// Wrist speed (m/s) relative to the chest (spine3), so body sway does not count.
std::vector<double> hand_speed(const Gesture& g, int wrist) {
  std::vector<double> v(g.pos.rows(), 0.0);
  for (int t = 1; t < g.pos.rows(); ++t) {
    const Vec3 a = ft::joint_at(g.pos, t - 1, wrist) - ft::joint_at(g.pos, t - 1, 9);
    const Vec3 b = ft::joint_at(g.pos, t, wrist) - ft::joint_at(g.pos, t, 9);
    v[t] = (b - a).norm() * 20.0;
  }
  return v;
}

// Peaks of hand speed (local maxima above 40 % of the clip's top speed), as times in seconds.
std::vector<double> speed_peaks(const std::vector<double>& v) {
  const double top = *std::max_element(v.begin(), v.end());
  std::vector<double> peaks;
  for (size_t t = 1; t + 1 < v.size(); ++t)
    if (v[t] > 0.4 * top && v[t] >= v[t - 1] && v[t] > v[t + 1]) peaks.push_back((t - 0.5) / 20.0);  // between frames
  return peaks;
}

double near_fraction(const std::vector<double>& times, const std::vector<double>& onsets, double window) {
  int hits = 0;
  for (double t : times)
    for (double o : onsets)
      if (std::abs(t - o) <= window) {
        ++hits;
        break;
      }
  return times.empty() ? 0.0 : double(hits) / times.size();
}

// Share of the clip's time within `window` of an onset: what a peak placed at random would hit.
double chance_fraction(const std::vector<double>& onsets, double seconds, double window) {
  std::vector<double> grid;
  for (double t = 0; t < seconds; t += 0.01) grid.push_back(t);
  return near_fraction(grid, onsets, window);
}

TEST(ChoreoSpeech, StrokesFallOnOnsetsMoreThanChance) {
  double hit = 0, chance = 0;
  int peaks = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const ft::SpeechCue cue = synthetic_cue(seed);
    const Gesture g = gesture(cue, seed);
    ASSERT_EQ(g.c.clip.frames(), 161);
    for (int w : g.wrists) {
      const auto p = speed_peaks(hand_speed(g, w));
      hit += near_fraction(p, cue.onsets, 0.1) * p.size();
      peaks += static_cast<int>(p.size());
      chance += chance_fraction(cue.onsets, cue.seconds, 0.1) * p.size();
    }
  }
  hit /= peaks, chance /= peaks;
  std::printf("[ choreo ] %d hand-speed peaks: %.0f %% within 0.1 s of an onset (chance %.0f %%)\n", peaks, 100 * hit, 100 * chance);
  EXPECT_GT(peaks, 20);
  EXPECT_GT(hit, 0.6);         // most speed peaks are strokes on onsets (the rest: raising and lowering the hands)
  EXPECT_GT(hit, 2 * chance);
}

TEST(ChoreoSpeech, HandsRestInPausesAndGrowWithEnergy) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const Gesture loud = gesture(synthetic_cue(seed, 1.0), seed);
    const Gesture soft = gesture(synthetic_cue(seed, 0.35), seed);
    for (int w : loud.wrists) {
      // Hand height relative to the pelvis while talking (1–3 s) vs in the middle of the pause (4.1–4.5 s).
      const auto height = [&](const Gesture& g, double a, double b) {
        double sum = 0;
        int n = 0;
        for (int t = int(a * 20); t < int(b * 20); ++t, ++n) sum += ft::joint_at(g.pos, t, w).y() - ft::joint_at(g.pos, t, 0).y();
        return sum / n;
      };
      EXPECT_GT(height(loud, 1.0, 3.0), height(loud, 4.1, 4.5) + 0.05) << seed;
      // The same onsets spoken softly (first part) make smaller strokes than the loud second part.
      const auto s = hand_speed(soft, w);
      const double early = *std::max_element(s.begin() + 20, s.begin() + 66);
      const double late = *std::max_element(s.begin() + 104, s.end());
      EXPECT_GT(late, 1.2 * early) << seed;
    }
  }
}

TEST(ChoreoSpeech, FeetPlantedDeterministicAndWalkingClipsGetCaptions) {
  const ft::SpeechCue cue = synthetic_cue(3);
  ft::SpeechGestureOptions walking;
  walking.locomotion_probability = 1.0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const ft::ChoreoClip a = ft::choreograph_speech(cue, seed, skel(), {}, walking);
    const ft::ChoreoClip b = ft::choreograph_speech(cue, seed, skel(), {}, walking);
    EXPECT_EQ(a.clip.rotations, b.clip.rotations);
    ASSERT_EQ(a.actions.size(), 2u);
    EXPECT_EQ(a.actions[0], "speech");
    EXPECT_EQ(a.captions.size(), 3u);
    const ft::Matrix pos = ft::forward_kinematics(skel(), a.clip);
    ASSERT_TRUE(pos.allFinite());
    double lowest = 1;
    for (int t = 0; t < pos.rows(); ++t)
      for (int j : {7, 8, 10, 11}) lowest = std::min(lowest, ft::joint_at(pos, t, j).y());
    EXPECT_GT(lowest, -1e-3);
  }
  EXPECT_TRUE(ft::choreograph_speech(cue, 1, skel(), {}, {}).clip.rotations.allFinite());
  ft::SpeechCue bad;
  EXPECT_THROW(ft::choreograph_speech(bad, 1, skel()), ft::Error);
}

TEST(ChoreoSpeech, RealEspeakSpeechLinesUpWithTheAudioFeatures) {
  if (!ft::espeak_available()) GTEST_SKIP() << "espeak-ng not installed";
  const ft::DecodedAudio audio = ft::speak("So getting a good rest is as important as completing an excellent job.", {"en-us", 165, 50});
  ASSERT_EQ(audio.sample_rate, 16000);
  const ft::MatrixF features = ft::compute_audio_features(audio.samples);
  ft::SpeechCue cue = ft::speech_cue(audio.samples, features);
  cue.frames = static_cast<int>(features.rows()) + 1;
  ASSERT_GT(cue.onsets.size(), 5u);
  const ft::ChoreoClip c = ft::choreograph_speech(cue, 5, skel());
  EXPECT_EQ(ft::encode_features(skel(), c.clip).rows(), features.rows());
  EXPECT_GT(c.params["strokes"].get<int>(), 3);
}

std::vector<char> bytes_of(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::vector<char>(std::istreambuf_iterator<char>(in), {});
}

TEST(ChoreoSynth, WritesADatasetTrainingDatasetLoadsWithLabels) {
  const fs::path dir = ft_test::scratch_dir();
  ft::SynthConfig cfg;
  cfg.out = (dir / "a").string();
  cfg.clips = 12;
  cfg.seed = 9;
  cfg.threads = 2;
  cfg.speech_fraction = ft::espeak_available() ? 0.25 : 0.0;
  cfg.write_positions = true;
  int calls = 0;
  const ft::SynthReport r = ft::synthesize_dataset(cfg, [&](int done, int total) {
    ++calls;
    EXPECT_LE(done, total);
  });
  EXPECT_EQ(calls, 12);
  EXPECT_EQ(r.text_clips + r.speech_clips, 12);
  if (cfg.speech_fraction > 0) EXPECT_GT(r.speech_clips, 0);
  const ft::TrainingDataset all = ft::TrainingDataset::load(cfg.out, "all");
  ASSERT_EQ(all.clips.size(), 12u);
  std::ifstream in(dir / "a" / "labels.json");
  const nlohmann::json labels = nlohmann::json::parse(in);
  ASSERT_EQ(labels["clips"].size(), 12u);
  for (size_t i = 0; i < all.clips.size(); ++i) {
    const auto& clip = all.clips[i];
    const auto& label = labels["clips"][i];
    EXPECT_EQ(label["id"], clip.id);
    EXPECT_NE(clip.id.find(label["action"].get<std::string>()), std::string::npos) << clip.id;
    EXPECT_EQ(clip.motion.cols(), 659);
    EXPECT_TRUE(fs::exists(dir / "a" / "positions" / (clip.id + ".npy")));
    if (clip.source == "synthetic_text") {
      EXPECT_EQ(clip.captions.size(), 3u) << clip.id;
      EXPECT_EQ(label["action"], ft::stage_action_names()[i % ft::kStageActionCount]);  // text clips cycle the vocabulary
    } else {
      EXPECT_EQ(clip.audio.rows(), clip.motion.rows()) << clip.id;
      EXPECT_TRUE(label.contains("speech"));
    }
  }
  // Clip i depends only on (seed, i): fewer clips on one thread give the same files.
  cfg.out = (dir / "b").string();
  cfg.clips = 7;
  cfg.threads = 1;
  cfg.write_positions = false;
  ft::synthesize_dataset(cfg);
  const ft::TrainingDataset fewer = ft::TrainingDataset::load(cfg.out, "all");
  for (size_t i = 0; i < fewer.clips.size(); ++i) {
    EXPECT_EQ(fewer.clips[i].id, all.clips[i].id);
    EXPECT_EQ(bytes_of(dir / "b" / fewer.clips[i].motion_file), bytes_of(dir / "a" / all.clips[i].motion_file)) << fewer.clips[i].id;
  }
  ft::SynthConfig bad = cfg;
  bad.actions = {"moonwalk"};
  ft_test::expect_error([&] { ft::synthesize_dataset(bad); }, "moonwalk");
  std::atomic<bool> cancel{true};
  EXPECT_THROW(ft::synthesize_dataset(cfg, {}, &cancel), ft::Cancelled);
}

}  // namespace
