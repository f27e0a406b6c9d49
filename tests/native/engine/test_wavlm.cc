// The WavLM slots: plumbing through a TorchScript module the test builds itself (no WavLM download).
#include "freetalker/engine/wavlm.h"

#include <gtest/gtest.h>
#include <torch/script.h>

#include <cmath>

#include "freetalker/base/error.h"
#include "freetalker/conditions/audio_features.h"
#include "test_support.h"

namespace {

// A stand-in with WavLM's interface: [1, N] → [1, N // 320, 1024], frame j = mean of samples
// [320 j, 320 j + 320) in every channel (plus the channel index / 1000 so channels differ).
std::string write_stub_module(const std::filesystem::path& dir, int width = 1024) {
  torch::jit::Module m("WavlmStub");
  m.register_buffer("channel", torch::arange(width, torch::kFloat) / 1000.0);
  m.define(R"(
def forward(self, wave):
    n = wave.size(1) // 320
    frames = wave[:, : n * 320].reshape(1, n, 320).mean(dim=2, keepdim=True)
    return frames + self.channel.view(1, 1, -1)
)");
  const std::string path = (dir / ("wavlm_stub_" + std::to_string(width) + ".pt")).string();
  m.save(path);
  return path;
}

// Sample i holds floor(i / 320): WavLM frame j of the stub is exactly j.
std::vector<float> frame_index_ramp(double seconds) {
  std::vector<float> x(size_t(std::llround(seconds * 16000)));
  for (size_t i = 0; i < x.size(); ++i) x[i] = float(i / 320);
  return x;
}

// What frame k of 20 fps must hold: the overlap-weighted mean of floor(u) over u ∈ [2.5k − 1.25, 2.5k + 1.25).
double expected_row(int k) {
  const double a = 2.5 * k - 1.25, b = 2.5 * k + 1.25;
  double sum = 0, weight = 0;
  for (long j = std::max(0L, long(std::floor(a))); j < b; ++j) {
    const double overlap = std::min(b, j + 1.0) - std::max(a, double(j));
    if (overlap > 0) sum += overlap * j, weight += overlap;
  }
  return sum / weight;
}

}  // namespace

TEST(Wavlm, StubFramesAreAveragedOntoTwentyFpsWithoutDrift) {
  const auto dir = ft_test::scratch_dir();
  const ft::WavlmModule wavlm = ft::WavlmModule::load(write_stub_module(dir));
  const std::vector<float> x = frame_index_ramp(65.0);  // > 3 chunks of 20 s: chunk seams are crossed
  ft::MatrixF features = ft::compute_audio_features(x);
  ASSERT_EQ(features.rows(), 1300);
  wavlm.fill(features, x);
  for (int k : {0, 1, 7, 399, 400, 401, 799, 800, 1000, 1299}) {
    EXPECT_NEAR(features(k, ft::kAudioWavlm), expected_row(k), 1e-3 * std::max(1.0, expected_row(k))) << "row " << k;
    EXPECT_NEAR(features(k, ft::kAudioWavlm + 500) - features(k, ft::kAudioWavlm), 0.5, 1e-3);
  }
  // After 65 s the content is where the clock says: row 1299 ↔ WavLM frame ≈ 3247.5 (no stretch).
  EXPECT_NEAR(features(1299, ft::kAudioWavlm), 2.5 * 1299 - 0.5, 0.6);
  // Chunking changes nothing: one 65-s chunk gives the same frames as 20-s chunks with context.
  const ft::MatrixF chunked = wavlm.frames(x), whole = wavlm.frames(x, {}, nullptr, 100.0, 0.0);
  EXPECT_LT((chunked - whole).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(Wavlm, SpeechFeaturesUseTheConfiguredModuleRelativeToTheModel) {
  const auto dir = ft_test::scratch_dir();
  write_stub_module(dir);
  ft::AudioFeatureConfig config;
  config.wavlm_module = "wavlm_stub_1024.pt";  // relative: resolved against the model's folder
  const std::string wav = ft_test::shared_path("data/beat/wav/4_lawrence_0_19_19.wav");
  const ft::MatrixF with = ft::speech_features_from_file(wav, config, dir.string());
  const ft::MatrixF without = ft::speech_features_from_file(wav, ft::AudioFeatureConfig{});
  ASSERT_EQ(with.rows(), without.rows());
  EXPECT_GT(with.block(0, ft::kAudioWavlm, with.rows(), ft::kAudioWavlmCount).cwiseAbs().maxCoeff(), 0.1f);
  EXPECT_EQ(without.block(0, ft::kAudioWavlm, with.rows(), ft::kAudioWavlmCount).cwiseAbs().maxCoeff(), 0.0f);
  // The other columns do not depend on WavLM.
  EXPECT_EQ((with.leftCols(ft::kAudioWavlm) - without.leftCols(ft::kAudioWavlm)).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_EQ((with.col(ft::kAudioOnset) - without.col(ft::kAudioOnset)).cwiseAbs().maxCoeff(), 0.0f);
}

TEST(Wavlm, BadModulesGiveClearErrors) {
  const auto dir = ft_test::scratch_dir();
  ft_test::expect_error([&] { ft::WavlmModule::load((dir / "none.pt").string()); }, "none.pt: WavLM TorchScript module not found");
  std::ofstream((dir / "junk.pt").string()) << "not a module";
  ft_test::expect_error([&] { ft::WavlmModule::load((dir / "junk.pt").string()); }, "junk.pt: not a TorchScript module");
  const ft::WavlmModule narrow = ft::WavlmModule::load(write_stub_module(dir, 768));
  ft::MatrixF features = ft::compute_audio_features(frame_index_ramp(1.0));
  ft_test::expect_error([&] { narrow.fill(features, frame_index_ramp(1.0)); }, "gives 768 values per frame");
  ft::AudioFeatureConfig config;
  config.wavlm_module = (dir / "missing.pt").string();
  ft_test::expect_error(
      [&] { ft::speech_features_from_file(ft_test::shared_path("data/beat/wav/4_lawrence_0_19_19.wav"), config); },
      "missing.pt");
}
