#include "freetalker/engine/wavlm.h"

#include <torch/script.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "freetalker/base/error.h"

namespace ft {

struct WavlmModule::Impl {
  std::string path;
  mutable torch::jit::Module module;
};

WavlmModule::WavlmModule(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
WavlmModule::WavlmModule(WavlmModule&&) noexcept = default;
WavlmModule& WavlmModule::operator=(WavlmModule&&) noexcept = default;
WavlmModule::~WavlmModule() = default;
const std::string& WavlmModule::path() const { return impl_->path; }

WavlmModule WavlmModule::load(const std::string& path) {
  if (!std::filesystem::exists(path)) throw Error(path + ": WavLM TorchScript module not found");
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  try {
    impl->module = torch::jit::load(path, torch::kCPU);
  } catch (const c10::Error& e) {
    throw Error(path + ": not a TorchScript module: " + e.what_without_backtrace());
  }
  impl->module.eval();
  return WavlmModule(std::move(impl));
}

MatrixF WavlmModule::frames(const std::vector<float>& samples, const AudioProgress& progress,
                            const std::atomic<bool>* cancel, double chunk_seconds, double context_seconds) const {
  const long n = long(samples.size());
  const long total = (n + kStride - 1) / kStride;
  // Chunk and context lengths are whole frames so chunk boundaries fall on frame boundaries.
  const long chunk = std::max(1L, long(std::lround(chunk_seconds * kSampleRate / kStride))) * kStride;
  const long context = std::max(0L, long(std::lround(context_seconds * kSampleRate / kStride))) * kStride;
  MatrixF out;
  std::vector<char> valid(size_t(total), 0);
  torch::NoGradGuard no_grad;
  for (long start = 0; start < n; start += chunk) {
    if (cancel && cancel->load()) throw Cancelled();
    const long fed_from = std::max(0L, start - context), fed_to = std::min(n, start + chunk + context);
    const torch::Tensor wave =
        torch::from_blob(const_cast<float*>(samples.data()) + fed_from, {1, fed_to - fed_from}, torch::kFloat).clone();
    torch::Tensor y;
    try {
      y = impl_->module.forward({wave}).toTensor().to(torch::kFloat).contiguous();
    } catch (const c10::Error& e) {
      throw Error(impl_->path + ": forward(wave [1, N]) failed: " + e.what_without_backtrace());
    }
    if (y.dim() != 3 || y.size(0) != 1)
      throw Error(impl_->path + ": expected output [1, frames, dims], got " + c10::str(y.sizes()));
    const long expected = (fed_to - fed_from) / kStride;
    if (std::abs(y.size(1) - expected) > 4)
      throw Error(impl_->path + ": " + std::to_string(y.size(1)) + " frames for " + std::to_string(fed_to - fed_from) +
                  " samples; expected about " + std::to_string(expected) + " (one per 320 samples)");
    if (out.size() == 0) out = MatrixF::Zero(total, y.size(2));
    if (y.size(2) != out.cols()) throw Error(impl_->path + ": the output width changed between chunks");
    const float* data = y.data_ptr<float>();
    const long first = fed_from / kStride;
    for (long i = 0; i < y.size(1); ++i) {
      const long j = first + i;
      if (j * kStride < start || j * kStride >= start + chunk || j >= total) continue;  // context frames
      std::copy(data + i * out.cols(), data + (i + 1) * out.cols(), out.row(j).data());
      valid[size_t(j)] = 1;
    }
    if (progress) progress(double(std::min(n, start + chunk)) / double(n));
  }
  // A module that returns a frame or two fewer (WavLM's 400-sample receptive field) leaves the last
  // frames empty: repeat the last computed one rather than averaging zeros in.
  for (long j = 1; j < total; ++j)
    if (!valid[size_t(j)] && valid[size_t(j - 1)]) {
      out.row(j) = out.row(j - 1);
      valid[size_t(j)] = 1;
    }
  return out;
}

MatrixF wavlm_to_feature_rate(const MatrixF& frames50, int rows, int hop) {
  MatrixF out = MatrixF::Zero(rows, frames50.cols());
  const long stride = WavlmModule::kStride;
  for (int k = 0; k < rows; ++k) {
    const long a = long(k) * hop - hop / 2, b = a + hop;
    const long j0 = std::max(0L, a >= 0 ? a / stride : -((-a + stride - 1) / stride));
    double weight = 0;
    Eigen::RowVectorXd sum = Eigen::RowVectorXd::Zero(frames50.cols());
    for (long j = j0; j < long(frames50.rows()) && j * stride < b; ++j) {
      const long overlap = std::min(b, (j + 1) * stride) - std::max(a, j * stride);
      if (overlap <= 0) continue;
      sum += double(overlap) * frames50.row(j).cast<double>();
      weight += double(overlap);
    }
    if (weight > 0) out.row(k) = (sum / weight).cast<float>();
  }
  return out;
}

void WavlmModule::fill(MatrixF& features, const std::vector<float>& samples, int hop, const AudioProgress& progress,
                       const std::atomic<bool>* cancel) const {
  if (features.cols() != kAudioFeatureDim)
    throw Error("WavLM fill: features have " + std::to_string(features.cols()) + " columns, expected 1133");
  const MatrixF f50 = frames(samples, progress, cancel);
  if (f50.rows() == 0) return;
  if (f50.cols() != kAudioWavlmCount)
    throw Error(impl_->path + ": gives " + std::to_string(f50.cols()) + " values per frame; the feature layout needs " +
                std::to_string(kAudioWavlmCount) + " (WavLM-Large's last layer)");
  features.block(0, kAudioWavlm, features.rows(), kAudioWavlmCount) = wavlm_to_feature_rate(f50, int(features.rows()), hop);
}

MatrixF speech_features_from_file(const std::string& path, const AudioFeatureConfig& config, const std::string& base_dir,
                                  const AudioDecodeOptions& decode, const AudioProgress& progress,
                                  const std::atomic<bool>* cancel) {
  config.validate();
  const bool with_wavlm = !config.wavlm_module.empty();
  if (with_wavlm && config.sample_rate != WavlmModule::kSampleRate)
    throw Error("AudioFeatureConfig.sample_rate must be 16000 when a WavLM module is configured");
  // Load the module first: a wrong path fails before minutes of decoding.
  std::unique_ptr<WavlmModule> wavlm;
  if (with_wavlm) {
    std::filesystem::path module(config.wavlm_module);
    if (module.is_relative() && !base_dir.empty()) module = std::filesystem::path(base_dir) / module;
    wavlm = std::make_unique<WavlmModule>(WavlmModule::load(module.string()));
  }
  const auto report = [&](double from, double span) {
    return [=, &progress](double p) { if (progress) progress(from + span * p); };
  };
  AudioDecodeOptions options = decode;
  options.target_rate = config.sample_rate;
  const DecodedAudio audio = decode_audio(path, options, report(0.0, 0.2), cancel);
  MatrixF features = compute_audio_features(audio.samples, config, report(0.2, with_wavlm ? 0.3 : 0.8), cancel);
  if (wavlm) wavlm->fill(features, audio.samples, config.hop, report(0.5, 0.5), cancel);
  if (progress) progress(1.0);
  return features;
}

}  // namespace ft
