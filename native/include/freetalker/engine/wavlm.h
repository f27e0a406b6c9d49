// The optional WavLM slots [108, 1132) of the audio features (DESIGN §6), from a user-supplied
// TorchScript module, and speech features with them filled in.
//
//   ft::WavlmModule wavlm = ft::WavlmModule::load("wavlm_large.pt");
//   ft::MatrixF f = ft::compute_audio_features(samples16k, cfg);
//   wavlm.fill(f, samples16k);                                    // slots [108, 1132) overwritten
//   ft::MatrixF g = ft::speech_features_from_file("talk.wav", cfg, "models/");  // does both when
//                                                                 // cfg.wavlm_module is set
//
// Module contract: forward(wave float32 [1, N] at 16 kHz) → float32 [1, F, 1024] with one frame per 320
// samples (50 fps; F within a few frames of N / 320). Frame j is taken to cover samples [320 j, 320 j + 320).
// Long audio runs in chunks (20 s + 1 s of context each side, context frames dropped) so memory stays
// bounded. Each 20 fps feature frame k, which covers samples [800 k − 400, 800 k + 400), gets the
// overlap-weighted mean of the WavLM frames it overlaps: exact sample arithmetic, so there is no drift
// (the official pipeline stretches 6-s padded chunks and drifts ~4 s over a minute; DESIGN notes §3.3).
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "freetalker/base/types.h"
#include "freetalker/conditions/audio_features.h"

namespace ft {

class WavlmModule {
 public:
  static constexpr int kStride = 320;       // samples per WavLM frame at 16 kHz
  static constexpr int kSampleRate = 16000;

  static WavlmModule load(const std::string& path);  // ft::Error naming the file if it is not a module
  WavlmModule(WavlmModule&&) noexcept;
  WavlmModule& operator=(WavlmModule&&) noexcept;
  ~WavlmModule();

  // [F, 1024] at 50 fps for 16 kHz mono samples. chunk_seconds / context_seconds are exposed for tests.
  MatrixF frames(const std::vector<float>& samples, const AudioProgress& progress = {},
                 const std::atomic<bool>* cancel = nullptr, double chunk_seconds = 20.0,
                 double context_seconds = 1.0) const;
  // Writes the 20 fps averages into features[:, 108:1132]; features has one row per `hop` samples.
  void fill(MatrixF& features, const std::vector<float>& samples, int hop = 800, const AudioProgress& progress = {},
            const std::atomic<bool>* cancel = nullptr) const;
  const std::string& path() const;

 private:
  struct Impl;
  explicit WavlmModule(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// 50 fps frames → one row per `hop` samples (frame k centred on sample k·hop) by overlap-weighted means.
MatrixF wavlm_to_feature_rate(const MatrixF& frames50, int rows, int hop);

// decode + compute_audio_features + (if config.wavlm_module is set) WavLM, whose path resolves against
// base_dir when relative. What generation and the converters call.
MatrixF speech_features_from_file(const std::string& path, const AudioFeatureConfig& config,
                                  const std::string& base_dir = "", const AudioDecodeOptions& decode = {},
                                  const AudioProgress& progress = {}, const std::atomic<bool>* cancel = nullptr);

}  // namespace ft
