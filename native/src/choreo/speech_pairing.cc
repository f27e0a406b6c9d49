// `freetalker pair-speech`: synthetic speech placed on real gesture clips (speech_pairing.h).
#include "freetalker/choreo/speech_pairing.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>

#include "choreo/choreo_performance.h"
#include "choreo/speech_text.h"
#include "freetalker/base/error.h"
#include "freetalker/base/seeds.h"
#include "freetalker/choreo/espeak_speech.h"
#include "freetalker/choreo/recording_chain.h"
#include "freetalker/conditions/audio_features.h"
#include "freetalker/data/training_dataset.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/motion/skeleton.h"

namespace ft {
namespace {

namespace fs = std::filesystem;

constexpr int kFps = 20, kSampleRate = 16000, kHop = kSampleRate / kFps;
constexpr int kLeftWrist = 20, kRightWrist = 21;   // SMPL-X joint indices
constexpr std::uint64_t kTakeStream = 0x70616972ULL, kChainStream = 0x63686169ULL;

// FNV-1a: a clip id's seed stream, the same with every standard library (std::hash is not).
std::uint64_t id_hash(const std::string& id) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char ch : id) h = (h ^ ch) * 0x100000001b3ULL;
  return h;
}

// The frame where the wrists move fastest: both wrists' speeds summed, smoothed over 3 frames (0.15 s).
int stroke_frame(const Skeleton& skeleton, const MatrixF& motion) {
  const Matrix joints = decode_features(skeleton, motion.cast<double>(), kFps).positions;
  const Eigen::Index n = joints.rows();
  if (n < 3) return 0;
  std::vector<double> speed(static_cast<size_t>(n), 0.0);
  for (Eigen::Index k = 1; k < n; ++k)
    for (int j : {kLeftWrist, kRightWrist})
      speed[size_t(k)] += (joints.block<1, 3>(k, 3 * j) - joints.block<1, 3>(k - 1, 3 * j)).norm();
  int best = 0;
  double best_value = -1;
  for (Eigen::Index k = 1; k + 1 < n; ++k) {
    const double v = speed[size_t(k - 1)] + speed[size_t(k)] + speed[size_t(k + 1)];
    if (v > best_value) best_value = v, best = int(k);
  }
  return best;
}

// Local maxima of the energy column, loudest first.
std::vector<int> energy_peaks(const MatrixF& features) {
  std::vector<int> peaks;
  for (Eigen::Index k = 1; k + 1 < features.rows(); ++k) {
    const float e = features(k, kAudioEnergy);
    if (e > 0 && e >= features(k - 1, kAudioEnergy) && e > features(k + 1, kAudioEnergy)) peaks.push_back(int(k));
  }
  std::sort(peaks.begin(), peaks.end(),
            [&](int a, int b) { return features(a, kAudioEnergy) > features(b, kAudioEnergy); });
  return peaks;
}

struct Pair {
  MatrixF audio;
  int speech_start_row = 0;   // where the speech's first sample lands, in clip rows (may be negative)
};

Pair make_pair(const SpeechPairingConfig& c, const Skeleton& skeleton, const DatasetClip& clip, int take,
               const std::vector<std::string>& sentences, const std::vector<std::string>& voices) {
  const std::uint64_t seed = mix_seed(mix_seed(c.seed, id_hash(clip.id)), std::uint64_t(take));
  choreo::Rng rng(mix_seed(seed, kTakeStream));
  const SpeechVoice voice{voices[size_t(rng.below(int(voices.size())))], int(rng.uniform(130, 185)), int(rng.uniform(25, 75))};
  const int rows = int(clip.motion.rows());
  const double seconds = double(rows) / kFps;
  const DecodedAudio speech = speak(choreo::pick_text(sentences, rng, std::max(1.5, seconds * rng.uniform(0.8, 1.3)), voice.rate), voice);
  const MatrixF clean = compute_audio_features(speech.samples);
  const std::vector<int> peaks = energy_peaks(clean);
  const int stroke = stroke_frame(skeleton, clip.motion);
  const int peak = peaks.empty() ? int(clean.rows() / 2) : peaks[size_t(rng.below(int(std::min<size_t>(3, peaks.size()))))];
  const int lead_rows = int(std::lround(c.stroke_lead * kFps));
  Pair out;
  out.speech_start_row = stroke + lead_rows - peak;
  // The clip's soundtrack: silence, then the speech shifted by speech_start_row, cut to the clip.
  std::vector<float> track(size_t(rows) * kHop, 0.0f);
  const long long shift = static_cast<long long>(out.speech_start_row) * kHop;
  for (size_t i = 0; i < speech.samples.size(); ++i) {
    const long long at = shift + static_cast<long long>(i);
    if (at >= 0 && at < static_cast<long long>(track.size())) track[size_t(at)] = speech.samples[i];
  }
  if (c.recording_chains) track = RecordingChain::draw(mix_seed(seed, kChainStream)).apply(track);
  out.audio = compute_audio_features(track).topRows(rows);
  return out;
}

bool manifest_weights_sources(const std::string& dataset) {
  std::ifstream in(fs::path(dataset) / "dataset.json");
  const nlohmann::json manifest = nlohmann::json::parse(in, nullptr, false);
  return manifest.is_object() && manifest.contains("source_weights");
}

std::string target_of(const SpeechPairingConfig& c) { return c.target_source.empty() ? c.source + "_speech" : c.target_source; }

}  // namespace

void SpeechPairingConfig::validate() const {
  if (dataset.empty()) throw Error("pair-speech: 'dataset' is required");
  if (source.empty()) throw Error("pair-speech: 'source' is required");
  if (target_of(*this) == source) throw Error("pair-speech: 'target_source' must differ from 'source'");
  if (takes < 1 || takes > 16) throw Error("pair-speech: 'takes' must lie in [1, 16], got " + std::to_string(takes));
  if (!(stroke_lead >= -1 && stroke_lead <= 1)) throw Error("pair-speech: 'stroke_lead' must lie in [-1, 1] s");
}

SpeechPairingReport pair_speech(const SpeechPairingConfig& config, const SpeechPairingProgress& progress,
                                const std::atomic<bool>* cancel) {
  config.validate();
  if (!espeak_available()) throw Error("pair-speech: needs espeak-ng on PATH (setup.sh installs it)");
  TrainingDataset data = TrainingDataset::load(config.dataset, "all");
  const std::string target = target_of(config);
  const std::vector<std::string> sentences = load_sentences(config.sentences_file);
  const std::vector<std::string> voices = config.voices.empty() ? choreo::kDefaultVoices : config.voices;
  const Skeleton skeleton = Skeleton::smplx_neutral();
  if (data.audio_dim != kAudioFeatureDim)
    throw Error(config.dataset + ": audio_dim is " + std::to_string(data.audio_dim) + ", pair-speech writes " +
                std::to_string(kAudioFeatureDim));

  // Earlier pairs are replaced; the clips to pair are the source's, in manifest order.
  data.clips.erase(std::remove_if(data.clips.begin(), data.clips.end(), [&](const DatasetClip& c) { return c.source == target; }),
                   data.clips.end());
  std::vector<size_t> sources;
  for (size_t i = 0; i < data.clips.size(); ++i)
    if (data.clips[i].source == config.source) sources.push_back(i);
  if (sources.empty()) throw Error(config.dataset + ": no clips with source '" + config.source + "'");

  SpeechPairingReport report;
  report.source_clips = int(sources.size());
  std::vector<DatasetClip> added;
  for (size_t n = 0; n < sources.size(); ++n) {
    const DatasetClip& clip = data.clips[sources[n]];
    for (int take = 0; take < config.takes; ++take) {
      if (cancel && cancel->load()) throw Cancelled();
      DatasetClip pair;
      pair.id = clip.id + "_speech" + std::to_string(take);
      pair.source = target;
      pair.split = clip.split;
      pair.motion = clip.motion;
      pair.audio = make_pair(config, skeleton, clip, take, sentences, voices).audio;
      TrainingDataset::write_clip(config.dataset, pair);
      report.minutes += double(pair.motion.rows()) / kFps / 60.0;
      added.push_back(std::move(pair));
      ++report.pairs;
    }
    if (progress) progress(int(n + 1), int(sources.size()));
  }
  for (auto& pair : added) data.clips.push_back(std::move(pair));
  // load() fills equal weights when the manifest gives none; write them only where it gave some, and
  // then weight the new source too, with the paired source's share.
  if (!manifest_weights_sources(config.dataset)) {
    data.source_weights.clear();
  } else if (!data.source_weights.count(target)) {
    const auto found = data.source_weights.find(config.source);
    data.source_weights[target] = found != data.source_weights.end() ? found->second : 1.0;
  }
  data.compute_stats("train");
  data.write_stats(config.dataset);
  TrainingDataset::write_manifest(config.dataset, data);
  return report;
}

}  // namespace ft
