#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "audio_test_signals.h"
#include "freetalker/conditions/audio_decode.h"
#include "freetalker/conditions/audio_features.h"
#include "test_support.h"

using namespace ft_test;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v[v.size() / 2];
}

// Praat's pitch track (To Pitch, 10 ms, 75–600 Hz: its defaults) as (time, Hz or 0 when unvoiced).
std::vector<std::pair<double, double>> praat_pitch(const std::string& wav, const std::filesystem::path& dir) {
  const std::string script = (dir / "pitch.praat").string(), out = (dir / "pitch.txt").string();
  std::ofstream(script) << "form Pitch\n  sentence wav\n  sentence out\nendform\n"
                           "s = Read from file: wav$\np = To Pitch: 0.01, 75, 600\nn = Get number of frames\n"
                           "for i to n\n  t = Get time from frame number: i\n  f = Get value in frame: i, \"Hertz\"\n"
                           "  appendFileLine: out$, fixed$(t, 4), \" \", fixed$(f, 3)\nendfor\n";
  std::remove(out.c_str());
  const std::string command = "praat --run '" + script + "' '" + wav + "' '" + out + "' > /dev/null 2>&1";
  if (std::system(command.c_str()) != 0) return {};
  std::vector<std::pair<double, double>> track;
  std::ifstream in(out);
  std::string t, f;
  while (in >> t >> f) track.emplace_back(std::stod(t), f.find("undefined") != std::string::npos ? 0.0 : std::stod(f));
  return track;
}

}  // namespace

TEST(AudioFeatures, LayoutAndFrameCount) {
  EXPECT_EQ(ft::kAudioWavlm + ft::kAudioWavlmCount, ft::kAudioOnset);
  EXPECT_EQ(ft::kAudioOnset + 1, ft::kAudioFeatureDim);
  EXPECT_EQ(ft::audio_frame_count(0, 800), 0);
  EXPECT_EQ(ft::audio_frame_count(1, 800), 1);
  EXPECT_EQ(ft::audio_frame_count(64000, 800), 80);  // 4.0 s → 80 frames at 20 fps
  EXPECT_EQ(ft::audio_frame_count(64001, 800), 81);
  const ft::MatrixF f = ft::compute_audio_features(sine(200, 4.0, 16000));
  EXPECT_EQ(f.rows(), 80);
  EXPECT_EQ(f.cols(), 1133);
  EXPECT_TRUE(f.allFinite());
  // Without a WavLM module its slots are zeros.
  EXPECT_EQ(f.block(0, ft::kAudioWavlm, 80, ft::kAudioWavlmCount).cwiseAbs().maxCoeff(), 0.0f);
}

TEST(AudioFeatures, PureTonePitchWithinTwoPercent) {
  for (double hz : {90.0, 147.0, 220.0, 440.0}) {
    const ft::PitchTrack track = ft::track_pitch(sine(hz, 2.0, 16000));
    std::vector<double> errors;
    for (size_t i = 5; i + 5 < track.f0_hz.size(); ++i) {
      ASSERT_GT(track.f0_hz[i], 0) << hz << " Hz step " << i;
      errors.push_back(std::abs(track.f0_hz[i] - hz) / hz);
    }
    EXPECT_LT(*std::max_element(errors.begin(), errors.end()), 0.02) << hz;
    const ft::MatrixF f = ft::compute_audio_features(sine(hz, 2.0, 16000));
    EXPECT_NEAR(f(20, ft::kAudioPitch), std::log(hz + 1) - 4, 0.02) << hz;
    EXPECT_NEAR(f(20, ft::kAudioDeltaPitch), 0.0, 1e-4);
    EXPECT_GT(f(20, ft::kAudioEnergy), 0.5);  // 0.5 amplitude ≈ 88 dB → ln 88 − 3 ≈ 1.5
  }
}

TEST(AudioFeatures, ClickTrackOnsetsLandOnTheClicks) {
  const std::vector<double> times = {0.5, 1.05, 1.6, 2.33, 3.0, 3.41, 4.2};
  const ft::MatrixF f = ft::compute_audio_features(clicks(times, 5.0, 16000));
  std::vector<int> onset_frames;
  for (int k = 0; k < f.rows(); ++k)
    if (f(k, ft::kAudioOnset) > 0) onset_frames.push_back(k);
  ASSERT_EQ(onset_frames.size(), times.size()) << "onsets at frames: " << ::testing::PrintToString(onset_frames);
  for (size_t i = 0; i < times.size(); ++i) EXPECT_NEAR(onset_frames[i], times[i] * 20, 1.0) << times[i];
}

TEST(AudioFeatures, SilenceGivesZeroProsodyAndOnsets) {
  const ft::MatrixF f = ft::compute_audio_features(std::vector<float>(16000 * 3, 0.0f));
  ASSERT_EQ(f.rows(), 60);
  for (int col : {ft::kAudioEnergy, ft::kAudioDeltaEnergy, ft::kAudioPitch, ft::kAudioDeltaPitch, ft::kAudioOnset})
    EXPECT_EQ(f.col(col).cwiseAbs().maxCoeff(), 0.0f) << col;
  EXPECT_NEAR(f(10, ft::kAudioLogMel), std::log(1e-10), 1e-4);
  // A tone that starts after one second of silence: prosody switches on where the tone does.
  std::vector<float> x(16000, 0.0f);
  const auto tone = sine(200, 1.0, 16000);
  x.insert(x.end(), tone.begin(), tone.end());
  const ft::MatrixF g = ft::compute_audio_features(x);
  EXPECT_EQ(g(10, ft::kAudioEnergy), 0.0f);
  EXPECT_EQ(g(10, ft::kAudioPitch), 0.0f);
  EXPECT_GT(g(30, ft::kAudioEnergy), 0.5f);
  EXPECT_GT(g(30, ft::kAudioPitch), 0.5f);
}

TEST(AudioFeatures, FeaturesOfASliceMatchTheWholeFile) {
  // No whole-file normalisation: a timeline segment that starts inside a file sees the same features.
  const ft::DecodedAudio a = ft::decode_audio(shared_path("data/beat/wav/2_scott_0_14_14.wav"));
  const size_t from = 800 * 200, to = 800 * 400;  // 10 s → 20 s
  const std::vector<float> slice(a.samples.begin() + long(from), a.samples.begin() + long(to));
  const ft::MatrixF whole = ft::compute_audio_features(a.samples);
  const ft::MatrixF part = ft::compute_audio_features(slice);
  ASSERT_EQ(part.rows(), 200);
  // Away from the slice edges (spectra see ±1024 samples, pitch ±512, onsets a little more).
  const ft::MatrixF inner_whole = whole.block(210, 0, 180, 108), inner_part = part.block(10, 0, 180, 108);
  EXPECT_LT((inner_whole - inner_part).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(AudioFeatures, PitchAgreesWithPraatOnRealSpeech) {
  for (const char* name : {"2_scott_0_14_14.wav", "4_lawrence_0_19_19.wav"}) {
    const std::string wav = shared_path(std::string("data/beat/wav/") + name);
    const auto reference = praat_pitch(wav, scratch_dir());
    ASSERT_GT(reference.size(), 1000u) << "praat (Debian package 'praat', installed by setup.sh) did not run";
    const ft::DecodedAudio audio = ft::decode_audio(wav);
    const ft::PitchTrack ours = ft::track_pitch(audio.samples);
    std::vector<double> errors;
    int both = 0, praat_voiced = 0, ours_voiced_of_praat = 0;
    for (const auto& [t, hz] : reference) {
      const long i = std::lround(t / ours.hop_seconds);
      if (i < 0 || i >= long(ours.f0_hz.size())) continue;
      if (hz > 0) ++praat_voiced;
      if (hz > 0 && ours.f0_hz[size_t(i)] > 0) {
        ++both;
        ++ours_voiced_of_praat;
        errors.push_back(std::abs(ours.f0_hz[size_t(i)] - hz) / hz);
      }
    }
    const double med = median(errors);
    int within_5 = 0;
    for (double e : errors) within_5 += e < 0.05;
    std::printf("[ pitch vs Praat ] %s: %d voiced frames in both, median relative error %.4f, %.1f%% within 5%%, "
                "%.1f%% of Praat's voiced frames voiced here\n",
                name, both, med, 100.0 * within_5 / std::max(1, both), 100.0 * ours_voiced_of_praat / praat_voiced);
    EXPECT_GT(both, 1000);
    EXPECT_LT(med, 0.02) << name;
    EXPECT_GT(double(within_5) / both, 0.85) << name;
    EXPECT_GT(double(ours_voiced_of_praat) / praat_voiced, 0.6) << name;
  }
}

TEST(AudioFeatures, RealSpeechHasOnsetsEnergyAndVoicing) {
  const ft::MatrixF f = ft::audio_features_from_file(shared_path("data/beat/wav/4_lawrence_0_19_19.wav"));
  EXPECT_NEAR(f.rows(), 82 * 20, 40);
  EXPECT_TRUE(f.allFinite());
  int onsets = 0, voiced = 0, loud = 0;
  for (int k = 0; k < f.rows(); ++k) {
    onsets += f(k, ft::kAudioOnset) > 0;
    voiced += f(k, ft::kAudioPitch) > 0;
    loud += f(k, ft::kAudioEnergy) > 0.5;
  }
  const double seconds = f.rows() / 20.0;
  EXPECT_GT(onsets / seconds, 1.0);   // syllable-ish rate: a few per second
  EXPECT_LT(onsets / seconds, 10.0);
  EXPECT_GT(voiced, f.rows() / 4);
  EXPECT_GT(loud, f.rows() / 3);
}

TEST(AudioFeatures, ConfigValidatesAndRoundTrips) {
  ft::AudioFeatureConfig c;
  c.pitch_method = "yinfft";
  c.wavlm_module = "wavlm.pt";
  const ft::AudioFeatureConfig back = ft::AudioFeatureConfig::from_json(c.to_json());
  EXPECT_EQ(back.to_json(), c.to_json());
  expect_error([] { ft::AudioFeatureConfig::from_json({{"hopp", 800}}); }, "unknown key 'hopp'");
  expect_error([] { ft::AudioFeatureConfig::from_json({{"hop", "800"}}); }, "'hop' has the wrong type");
  ft::AudioFeatureConfig bad;
  bad.prosody_hop = 300;
  expect_error([&] { bad.validate(); }, "prosody_hop");
  bad = {};
  bad.pitch_method = "crepe";
  expect_error([&] { ft::compute_audio_features(sine(100, 1, 16000), bad); }, "pitch_method");
}

TEST(AudioFeatures, ProgressAndCancel) {
  const auto x = sine(200, 20.0, 16000);
  std::vector<double> seen;
  ft::compute_audio_features(x, {}, [&](double p) { seen.push_back(p); });
  ASSERT_GE(seen.size(), 3u);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_DOUBLE_EQ(seen.back(), 1.0);
  std::atomic<bool> cancel{true};
  EXPECT_THROW(ft::compute_audio_features(x, {}, {}, &cancel), ft::Cancelled);
}

// The model's view of speech (AudioFeatureConfig::normalization "span"): the same words recorded 20 dB
// quieter look the same to the model, though the features as computed differ by ln(100) per mel band.
TEST(SpeechStandardisation, TheSameSpeechTwentyDecibelsQuieterLooksTheSame) {
  const ft::DecodedAudio speech = ft::decode_audio(shared_path("data/beat2/2_scott_0_1_1.wav"));
  std::vector<float> loud(speech.samples.begin(), speech.samples.begin() + 10 * 16000), quiet = loud;
  for (float& s : quiet) s *= 0.1f;
  const ft::MatrixF a = ft::compute_audio_features(loud), b = ft::compute_audio_features(quiet);
  ft::AudioFeatureConfig model;
  model.normalization = "span";
  const ft::MatrixF sa = ft::speech_as_model_sees(a, model), sb = ft::speech_as_model_sees(b, model);
  const auto spectral = [](const ft::MatrixF& m) { return m.leftCols(ft::kAudioMfccCount + ft::kAudioMelCount); };
  EXPECT_GT((spectral(a) - spectral(b)).cwiseAbs().mean(), 1.0);
  EXPECT_LT((spectral(sa) - spectral(sb)).cwiseAbs().mean(), 0.02);
  // Each standardised column has mean 0 and std 1 over the span; WavLM slots and onsets are untouched.
  for (int c : {0, 7, ft::kAudioLogMel + 20, ft::kAudioEnergy, ft::kAudioPitch}) {
    EXPECT_NEAR(sa.col(c).mean(), 0.0, 1e-4) << c;
    EXPECT_NEAR(std::sqrt((sa.col(c).array() - sa.col(c).mean()).square().mean()), 1.0, 1e-3) << c;
  }
  EXPECT_EQ(sa.col(ft::kAudioOnset), a.col(ft::kAudioOnset));
  // "none" (older models) and silence stay as they are.
  EXPECT_EQ(ft::speech_as_model_sees(a, ft::AudioFeatureConfig{}), a);
  const ft::MatrixF silence = ft::MatrixF::Zero(40, ft::kAudioFeatureDim);
  EXPECT_EQ(ft::speech_as_model_sees(silence, model), silence);
  model.normalization = "cmvn";
  expect_error([&] { model.validate(); }, "normalization");
}
