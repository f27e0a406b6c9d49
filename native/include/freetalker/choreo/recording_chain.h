// A random recording chain applied to synthetic speech, so that a model trained on espeak-ng cannot
// tell synthetic voices from real recordings by level, noise floor or bandwidth (docs/MODEL.md,
// diagnosis remedy 3).
//
//   ft::RecordingChain chain = ft::RecordingChain::draw(seed);   // gain, noise, band limits
//   std::vector<float> heard = chain.apply(samples);             // 16 kHz mono in and out
//   chain.to_json();                                              // what was drawn, for labels.json
//
// The draw is a function of the seed alone (the choreographer's raw-engine draws), so a corpus is
// the same on every platform.
#pragma once

#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

namespace ft {

struct RecordingChain {
  double gain_db = 0;          // level change; the result is scaled down again if it would clip
  double noise_dbfs = -120;    // rms of the added white noise floor
  double highpass_hz = 0;      // 0 = none (a telephone-like chain cuts the lows)
  double lowpass_hz = 0;       // 0 = none (narrow-band recordings, phone or old video)
  std::uint64_t noise_seed = 0;

  // Gain uniform in [−20, +6] dB, noise floor in [−70, −35] dBFS, a 300 Hz high-pass with p = 0.25,
  // a low-pass at 3.4–6 kHz with p = 0.35.
  static RecordingChain draw(std::uint64_t seed);
  std::vector<float> apply(const std::vector<float>& samples, int sample_rate = 16000) const;
  nlohmann::json to_json() const;
};

}  // namespace ft
