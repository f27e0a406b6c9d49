#include "freetalker/choreo/recording_chain.h"

#include <algorithm>
#include <cmath>

#include "choreo_performance.h"

namespace ft {
namespace {

// A second-order Butterworth section (RBJ cookbook coefficients), run forwards once: a recording
// chain is causal too.
struct Biquad {
  double b0, b1, b2, a1, a2;
  static Biquad make(double cutoff_hz, int sample_rate, bool highpass) {
    const double w = 2 * choreo::kPi * cutoff_hz / sample_rate, alpha = std::sin(w) / std::sqrt(2.0), c = std::cos(w);
    const double a0 = 1 + alpha;
    const double b1 = highpass ? -(1 + c) : (1 - c), b0 = highpass ? (1 + c) / 2 : (1 - c) / 2;
    return {b0 / a0, b1 / a0, b0 / a0, -2 * c / a0, (1 - alpha) / a0};
  }
  void run(std::vector<double>& x) const {
    double x1 = 0, x2 = 0, y1 = 0, y2 = 0;
    for (double& v : x) {
      const double y = b0 * v + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
      x2 = x1; x1 = v; y2 = y1; y1 = y;
      v = y;
    }
  }
};

}  // namespace

RecordingChain RecordingChain::draw(std::uint64_t seed) {
  choreo::Rng rng(seed);
  RecordingChain c;
  c.gain_db = rng.uniform(-20, 6);
  c.noise_dbfs = rng.uniform(-70, -35);
  if (rng.chance(0.25)) c.highpass_hz = 300;
  if (rng.chance(0.35)) c.lowpass_hz = rng.uniform(3400, 6000);
  c.noise_seed = rng.engine();
  return c;
}

std::vector<float> RecordingChain::apply(const std::vector<float>& samples, int sample_rate) const {
  std::vector<double> x(samples.begin(), samples.end());
  const double gain = std::pow(10.0, gain_db / 20);
  for (double& v : x) v *= gain;
  // Noise before the filters: the floor is shaped by the same chain as the voice.
  choreo::Rng rng(noise_seed);
  const double noise_rms = std::pow(10.0, noise_dbfs / 20), noise_half_width = noise_rms * std::sqrt(3.0);
  for (double& v : x) v += rng.uniform(-noise_half_width, noise_half_width);
  if (highpass_hz > 0) Biquad::make(highpass_hz, sample_rate, true).run(x);
  if (lowpass_hz > 0 && lowpass_hz < sample_rate / 2.0) Biquad::make(lowpass_hz, sample_rate, false).run(x);
  double peak = 0;
  for (double v : x) peak = std::max(peak, std::abs(v));
  const double fit = peak > 0.99 ? 0.99 / peak : 1.0;
  std::vector<float> out(x.size());
  std::transform(x.begin(), x.end(), out.begin(), [fit](double v) { return static_cast<float>(v * fit); });
  return out;
}

nlohmann::json RecordingChain::to_json() const {
  return {{"gain_db", gain_db}, {"noise_dbfs", noise_dbfs}, {"highpass_hz", highpass_hz}, {"lowpass_hz", lowpass_hz}};
}

}  // namespace ft
