// `freetalker synth`: choreographer clips → the training-dataset format, in parallel, deterministic per
// clip. Statistics are merged clip by clip in index order (Chan's parallel variance), so nothing but the
// manifest stays in memory and the numbers do not depend on the thread count.
#include "freetalker/choreo/synthetic_dataset.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>

#include "choreo/choreo_performance.h"
#include "choreo/speech_text.h"
#include "freetalker/base/error.h"
#include "freetalker/choreo/espeak_speech.h"
#include "freetalker/choreo/recording_chain.h"
#include "freetalker/conditions/audio_features.h"
#include "freetalker/data/training_dataset.h"
#include "freetalker/io/npy.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/motion_features.h"

namespace ft {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr std::uint64_t kKindStream = 0x6b696e64ULL, kSpeechStream = 0x73706368ULL, kChainStream = 0x63686169ULL;

struct RunningStats {
  double count = 0;
  Eigen::VectorXd mean, m2;
  void add(const RunningStats& b) {  // Chan et al.: exact merge of two partial mean/variance sums
    if (b.count == 0) return;
    if (count == 0) {
      *this = b;
      return;
    }
    const double n = count + b.count;
    const Eigen::VectorXd delta = b.mean - mean;
    mean += delta * (b.count / n);
    m2 += b.m2 + delta.cwiseProduct(delta) * (count * b.count / n);
    count = n;
  }
  static RunningStats of(const MatrixF& rows) {
    RunningStats s;
    const Eigen::MatrixXd m = rows.cast<double>();
    s.count = static_cast<double>(m.rows());
    s.mean = m.colwise().mean().transpose();
    s.m2 = (m.rowwise() - s.mean.transpose()).array().square().colwise().sum().transpose();
    return s;
  }
};

struct Outcome {
  DatasetClip meta;  // no arrays
  json label;
  RunningStats stats;  // train clips only
  double seconds = 0;
  bool speech = false;
};

std::string split_of(const SynthConfig& c, std::uint64_t seed) {
  const double u = static_cast<double>(seed >> 11) * 0x1.0p-53;
  return u < c.val_fraction ? "val" : u < c.val_fraction + c.test_fraction ? "test" : "train";
}

std::string pad(int i) {
  std::string s = std::to_string(i);
  return std::string(s.size() < 6 ? 6 - s.size() : 0, '0') + s;
}

Outcome make_clip(const SynthConfig& c, const Skeleton& skel, const std::vector<StageAction>& actions,
                  const std::vector<std::string>& sentences, const std::vector<std::string>& voices, int index) {
  const std::uint64_t seed = choreo_clip_seed(c.seed, static_cast<std::uint64_t>(index));
  const bool speech = static_cast<double>(choreo_clip_seed(seed, kKindStream) >> 11) * 0x1.0p-53 < c.speech_fraction;
  Outcome out;
  out.speech = speech;
  DatasetClip clip;
  clip.split = split_of(c, choreo_clip_seed(seed, 1));
  ChoreoClip made;
  json speech_info;
  if (!speech) {
    const StageAction action = actions[static_cast<size_t>(index) % actions.size()];
    made = choreograph(action, seed, skel, c.choreo);
    clip.source = "synthetic_text";
  } else {
    choreo::Rng rng(choreo_clip_seed(seed, kSpeechStream));
    SpeechVoice voice{voices[static_cast<size_t>(rng.below(static_cast<int>(voices.size())))],
                      static_cast<int>(rng.uniform(130, 185)), static_cast<int>(rng.uniform(25, 75))};
    const double want = rng.uniform(c.choreo.min_seconds + 0.5, std::max(c.choreo.min_seconds + 0.6, c.choreo.max_seconds));
    const std::string text = choreo::pick_text(sentences, rng, want, voice.rate);
    DecodedAudio audio = speak(text, voice);
    const size_t most = static_cast<size_t>(c.choreo.max_seconds * 16000);
    if (audio.samples.size() > most) audio.samples.resize(most);  // a long sentence is cut at the clip length
    const MatrixF features = compute_audio_features(audio.samples);
    SpeechCue cue = speech_cue(audio.samples, features);
    cue.frames = static_cast<int>(features.rows()) + 1;
    made = choreograph_speech(cue, seed, skel, c.choreo, c.speech);
    clip.audio = features;
    clip.source = "synthetic_speech";
    speech_info = {{"voice", voice.voice}, {"rate", voice.rate}, {"pitch", voice.pitch}, {"text", text},
                   {"onsets", cue.onsets.size()}};
    if (c.recording_chains) {
      const RecordingChain chain = RecordingChain::draw(choreo_clip_seed(seed, kChainStream));
      clip.audio = compute_audio_features(chain.apply(audio.samples));
      speech_info["recording_chain"] = chain.to_json();
    }
  }
  clip.id = "synth_" + pad(index) + "_" + (speech ? "speech" + (made.actions.size() > 1 ? "_" + made.actions[1] : std::string())
                                                  : made.action);
  clip.motion = encode_features(skel, made.clip).cast<float>();
  clip.captions = made.captions;
  clip.motion_file = "motion/" + clip.id + ".npy";
  if (speech) clip.audio_file = "audio/" + clip.id + ".npy";
  TrainingDataset::write_clip(c.out, clip);
  if (c.write_positions)
    write_npy((fs::path(c.out) / "positions" / (clip.id + ".npy")).string(),
              NpyArray::from_matrix(forward_kinematics(skel, made.clip), NpyDType::f32));
  if (clip.split == "train") out.stats = RunningStats::of(clip.motion);
  out.seconds = made.clip.duration();
  out.label = {{"id", clip.id}, {"source", clip.source}, {"split", clip.split}, {"action", made.action},
               {"actions", made.actions}, {"seed", seed}, {"params", made.params}};
  if (speech) out.label["speech"] = speech_info;
  clip.motion.resize(0, 0);
  clip.audio.resize(0, 0);
  out.meta = std::move(clip);
  return out;
}

}  // namespace

void SynthConfig::validate() const {
  if (out.empty()) throw Error("synth: 'out' (the dataset folder) is required");
  if (clips < 1 || clips > 10000000) throw Error("synth: 'clips' must lie in [1, 10000000], got " + std::to_string(clips));
  if (!(speech_fraction >= 0 && speech_fraction <= 1)) throw Error("synth: 'speech_fraction' must lie in [0, 1]");
  if (!(val_fraction >= 0 && test_fraction >= 0 && val_fraction + test_fraction < 1))
    throw Error("synth: 'val_fraction' + 'test_fraction' must lie in [0, 1)");
  if (threads < 0 || threads > 256) throw Error("synth: 'threads' must lie in [0, 256]");
  for (const auto& a : actions) stage_action_from_name(a);
  choreo.validate();
  speech.validate();
}

SynthReport synthesize_dataset(const SynthConfig& config, const SynthProgress& progress, const std::atomic<bool>* cancel) {
  config.validate();
  const auto started = std::chrono::steady_clock::now();
  const Skeleton skel = Skeleton::smplx_neutral();
  std::vector<StageAction> actions;
  for (const auto& a : config.actions) actions.push_back(stage_action_from_name(a));
  if (actions.empty())
    for (int i = 0; i < kStageActionCount; ++i) actions.push_back(static_cast<StageAction>(i));
  std::vector<std::string> sentences, voices = config.voices.empty() ? choreo::kDefaultVoices : config.voices;
  if (config.speech_fraction > 0) {
    sentences = load_sentences(config.sentences_file);
    if (!espeak_available()) throw Error("synth: speech clips need espeak-ng on PATH (setup.sh installs it), or use --speech-fraction 0");
  }
  fs::create_directories(config.out);
  if (config.write_positions) fs::create_directories(fs::path(config.out) / "positions");

  const int total = config.clips;
  const int workers = std::max(1, std::min(total, config.threads > 0 ? config.threads : static_cast<int>(std::thread::hardware_concurrency())));
  std::vector<std::unique_ptr<Outcome>> done(static_cast<size_t>(total));
  std::vector<DatasetClip> manifest;
  json labels = json::array();
  RunningStats stats;
  SynthReport report;
  std::mutex lock;
  std::atomic<int> next{0};
  std::atomic<bool> stop{false};
  std::exception_ptr failure;
  int merged = 0, finished = 0;
  const auto work = [&] {
    for (int i; !stop && (i = next++) < total;) {
      if (cancel && *cancel) {
        stop = true;
        break;
      }
      try {
        auto outcome = std::make_unique<Outcome>(make_clip(config, skel, actions, sentences, voices, i));
        std::lock_guard<std::mutex> guard(lock);
        done[static_cast<size_t>(i)] = std::move(outcome);
        for (; merged < total && done[static_cast<size_t>(merged)]; ++merged) {  // in index order
          Outcome& o = *done[static_cast<size_t>(merged)];
          stats.add(o.stats);
          (o.speech ? report.speech_clips : report.text_clips) += 1;
          report.motion_seconds += o.seconds;
          manifest.push_back(std::move(o.meta));
          labels.push_back(std::move(o.label));
          done[static_cast<size_t>(merged)].reset();
        }
        ++finished;
        if (progress) progress(finished, total);
      } catch (...) {
        std::lock_guard<std::mutex> guard(lock);
        if (!failure) failure = std::current_exception();
        stop = true;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  if (cancel && *cancel) throw Cancelled();
  if (stats.count == 0) throw Error("synth: no clip fell in the train split (use more clips)");

  TrainingDataset data;
  data.clips = std::move(manifest);
  data.mean.resize(FeatureLayout::kDim);
  data.std.resize(FeatureLayout::kDim);
  for (int d = 0; d < FeatureLayout::kDim; ++d) {
    data.mean[static_cast<size_t>(d)] = static_cast<float>(stats.mean[d]);
    data.std[static_cast<size_t>(d)] = static_cast<float>(std::max(1e-3, std::sqrt(stats.m2[d] / stats.count)));
  }
  data.write_stats(config.out);
  TrainingDataset::write_manifest(config.out, data);
  const json sidecar = {{"format", "freetalker-synthetic-labels"}, {"version", 1}, {"seed", config.seed},
                        {"speech_fraction", config.speech_fraction}, {"actions", stage_action_names()},
                        {"clips", std::move(labels)}};
  std::ofstream((fs::path(config.out) / "labels.json").string()) << sidecar.dump(1) << "\n";
  report.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return report;
}

}  // namespace ft
