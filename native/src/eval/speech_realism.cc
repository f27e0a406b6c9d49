// `freetalker eval --speech DIR`: unseen speech → motion, measured against real motion on its speech.
#include "freetalker/eval/speech_realism.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>

#include "eval/evaluation_internal.h"
#include "freetalker/base/error.h"
#include "freetalker/conditions/audio_decode.h"
#include "freetalker/conditions/audio_features.h"
#include "freetalker/eval/motion_metrics.h"
#include "freetalker/motion/skeleton.h"

namespace ft {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kFps = 20.0;
constexpr int kBodyJoints = 22, kFirstHandJoint = 25, kLastHandJoint = 54, kJoints = 55;
constexpr double kFastSpeed = 5.0;        // m/s: faster than any joint of a person talking
constexpr int kFollowWindow = 20;         // frames (1 s) of the energy-follow averages
// Issue 16's bars, relative to the reference.
constexpr double kSpeedRatioLow = 0.5, kSpeedRatioHigh = 2.0, kJerkRatioMax = 2.0, kFastFramesMax = 0.01,
                 kBeatMargin = 0.02;

double joint_speed(const Matrix& p, Eigen::Index t, int j) {
  return (p.block<1, 3>(t + 1, 3 * j) - p.block<1, 3>(t, 3 * j)).norm() * kFps;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + long(mid), v.end());
  return v[mid];
}

std::vector<double> moving_average(const std::vector<double>& x, int window) {
  std::vector<double> out(x.size(), 0.0);
  double sum = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    sum += x[i];
    if (i >= size_t(window)) sum -= x[i - size_t(window)];
    out[i] = sum / double(std::min(i + 1, size_t(window)));
  }
  return out;
}

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const size_t n = std::min(a.size(), b.size());
  if (n < 3) return 0;
  const double ma = std::accumulate(a.begin(), a.begin() + long(n), 0.0) / double(n);
  const double mb = std::accumulate(b.begin(), b.begin() + long(n), 0.0) / double(n);
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < n; ++i) sab += (a[i] - ma) * (b[i] - mb), saa += (a[i] - ma) * (a[i] - ma), sbb += (b[i] - mb) * (b[i] - mb);
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0.0;
}

// Mean of |k-th difference| · fps^k over the body joints' samples.
double body_difference(const Matrix& p, int order) {
  static const double kBinomial[4][4] = {{1, 0, 0, 0}, {1, -1, 0, 0}, {1, -2, 1, 0}, {1, -3, 3, -1}};
  double sum = 0;
  long count = 0;
  for (Eigen::Index t = 0; t + order < p.rows(); ++t)
    for (int j = 0; j < kBodyJoints; ++j) {
      Eigen::RowVector3d d = Eigen::RowVector3d::Zero();
      for (int k = 0; k <= order; ++k) d += kBinomial[order][k] * p.block<1, 3>(t + order - k, 3 * j);
      sum += d.norm() * std::pow(kFps, order);
      ++count;
    }
  return count ? sum / double(count) : 0.0;
}

json mean_of(const std::vector<SpeechMotionMetrics>& all) {
  SpeechMotionMetrics m;
  for (const auto& x : all) {
    m.body_speed += x.body_speed, m.hand_speed += x.hand_speed, m.body_acceleration += x.body_acceleration;
    m.body_jerk += x.body_jerk, m.fast_frames += x.fast_frames, m.beat_consistency += x.beat_consistency;
    m.beat_alignment += x.beat_alignment, m.energy_follow += x.energy_follow;
  }
  const double n = std::max<size_t>(1, all.size());
  for (double* v : {&m.body_speed, &m.hand_speed, &m.body_acceleration, &m.body_jerk, &m.fast_frames, &m.beat_consistency,
                    &m.beat_alignment, &m.energy_follow})
    *v /= n;
  return m.to_json();
}

json ratios_and_targets(const json& mean, const json& reference) {
  const auto ratio = [&](const char* key) {
    const double r = reference.at(key).get<double>();
    return r > 0 ? mean.at(key).get<double>() / r : 0.0;
  };
  const json ratios = {{"body_speed", ratio("body_speed")}, {"hand_speed", ratio("hand_speed")},
                       {"body_acceleration", ratio("body_acceleration")}, {"body_jerk", ratio("body_jerk")}};
  const auto within = [](double r) { return r >= kSpeedRatioLow && r <= kSpeedRatioHigh; };
  const json targets = {
      {"body_speed_within_0.5_2x", within(ratios["body_speed"])},
      {"hand_speed_within_0.5_2x", within(ratios["hand_speed"])},
      {"body_jerk_at_most_2x", ratios["body_jerk"].get<double>() <= kJerkRatioMax},
      {"fast_frames_at_most_1pc", mean["fast_frames"].get<double>() <= kFastFramesMax},
      {"beat_consistency_at_least_reference_minus_0.02",
       mean["beat_consistency"].get<double>() >= reference["beat_consistency"].get<double>() - kBeatMargin},
      {"beat_alignment_at_least_reference_minus_0.02",
       mean["beat_alignment"].get<double>() >= reference["beat_alignment"].get<double>() - kBeatMargin}};
  return {{"ratio_to_reference", ratios}, {"targets", targets}};
}

std::vector<fs::path> wav_files(const std::string& dir) {
  std::error_code error;
  if (!fs::is_directory(dir, error)) throw Error("eval --speech: " + dir + " is not a folder");
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (entry.is_regular_file() && ext == ".wav") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw Error("eval --speech: no .wav files in " + dir);
  return files;
}

// A speech file's first max_seconds as the measures read it: its features and onsets.
struct SpeechFile {
  fs::path path;
  double seconds = 0;
  MatrixF features;
  std::vector<double> onsets;
};

std::vector<SpeechFile> read_speech(const std::vector<fs::path>& files, double max_seconds) {
  std::vector<SpeechFile> out;
  for (const auto& file : files) {
    const DecodedAudio audio = decode_audio(file.string());
    SpeechFile heard;
    heard.path = file;
    heard.seconds = std::min(max_seconds, double(audio.samples.size()) / audio.sample_rate);
    const std::vector<float> used(audio.samples.begin(), audio.samples.begin() + long(heard.seconds * audio.sample_rate));
    heard.features = compute_audio_features(used);
    heard.onsets = onsets_from_audio_features(heard.features, kFps);   // as the reference's
    out.push_back(std::move(heard));
  }
  return out;
}

// Real motion on its own speech: the reference source's clips, decoded (their positions kept in `real`).
json reference_metrics(const SpeechRealismConfig& config, const TrainingDataset& data, std::vector<SpeechMotionMetrics>& out,
                       std::vector<Matrix>& real) {
  const Skeleton skeleton = Skeleton::smplx_neutral();
  json files = json::array();
  for (const auto& clip : data.clips) {
    if (clip.source != config.reference_source || clip.audio.rows() == 0) continue;
    real.push_back(eval_internal::decode_positions(skeleton, clip.motion.cast<double>()));
    out.push_back(measure_speech_motion(real.back(), clip.audio, onsets_from_audio_features(clip.audio, kFps)));
    files.push_back({{"clip", clip.id}, {"metrics", out.back().to_json()}});
  }
  if (out.empty())
    throw Error("eval --speech: the dataset has no '" + config.reference_source + "' clips with audio to compare with");
  return files;
}

// The reference's real motion against the onsets of speech it has nothing to do with: each unseen
// file's, over the frames both have. Speech onsets are dense, so beat consistency is high by chance
// (BeatConfig's note), and how high depends on the speech: this is that level on the very speech the
// subjects hear, the floor to read their scores against (issue 16's bar compares with real motion on
// its OWN speech, a different recording). Its beat alignment is the same check for that measure: ≈ 0.
json beat_chance(const std::vector<Matrix>& real, const std::vector<SpeechFile>& speech) {
  json files = json::array();
  double sum = 0, alignment_sum = 0;
  for (const SpeechFile& heard : speech)
    for (const Matrix& positions : real) {
      const Eigen::Index frames = std::min<Eigen::Index>(positions.rows(), Eigen::Index(heard.seconds * kFps));
      if (frames < 4) continue;
      std::vector<double> onsets;
      for (const double t : heard.onsets)
        if (t * kFps < double(frames)) onsets.push_back(t);
      const BeatAlignment beats = beat_alignment(positions.topRows(frames), kFps, onsets);
      files.push_back({{"file", heard.path.filename().string()}, {"beat_consistency", beats.score},
                       {"beat_alignment", beats.alignment}});
      sum += beats.score, alignment_sum += beats.alignment;
    }
  const double n = double(std::max<size_t>(1, files.size()));
  return {{"files", files}, {"mean", sum / n}, {"alignment_mean", alignment_sum / n}};
}

}  // namespace

void SpeechRealismConfig::validate() const {
  if (speech_dir.empty()) throw Error("eval --speech: the speech folder is required");
  if (!(max_seconds >= 1 && max_seconds <= 600)) throw Error("eval --speech: max_seconds must lie in [1, 600]");
  if (seeds.empty()) throw Error("eval --speech: at least one seed is required");
}

json SpeechMotionMetrics::to_json() const {
  return {{"body_speed", body_speed},       {"hand_speed", hand_speed},   {"body_acceleration", body_acceleration},
          {"body_jerk", body_jerk},         {"fast_frames", fast_frames}, {"beat_consistency", beat_consistency},
          {"beat_alignment", beat_alignment},       {"energy_follow", energy_follow}};
}

SpeechMotionMetrics measure_speech_motion(const Matrix& p, const MatrixF& speech, const std::vector<double>& onsets) {
  if (p.cols() != 3 * kJoints || p.rows() < 4) throw Error("measure_speech_motion: positions must be ≥ 4 frames × 165");
  SpeechMotionMetrics m;
  std::vector<double> body, hands, motion_energy;
  long fast = 0;
  for (Eigen::Index t = 0; t + 1 < p.rows(); ++t) {
    double frame_sum = 0, fastest = 0;
    for (int j = 0; j < kJoints; ++j) {
      const double v = joint_speed(p, t, j);
      fastest = std::max(fastest, v);
      if (j < kBodyJoints) body.push_back(v), frame_sum += v;
      if (j >= kFirstHandJoint && j <= kLastHandJoint) hands.push_back(v), frame_sum += v;
    }
    fast += fastest > kFastSpeed;
    motion_energy.push_back(frame_sum / (kBodyJoints + kLastHandJoint - kFirstHandJoint + 1));
  }
  m.body_speed = median(body);
  m.hand_speed = median(hands);
  m.body_acceleration = body_difference(p, 2);
  m.body_jerk = body_difference(p, 3);
  m.fast_frames = double(fast) / double(p.rows() - 1);
  const BeatAlignment beats = beat_alignment(p, kFps, onsets);
  m.beat_consistency = beats.score;
  m.beat_alignment = beats.alignment;
  std::vector<double> voice;
  for (Eigen::Index t = 0; t < std::min<Eigen::Index>(speech.rows(), Eigen::Index(motion_energy.size())); ++t)
    voice.push_back(speech(t, kAudioEnergy));
  m.energy_follow = pearson(moving_average(voice, kFollowWindow), moving_average(motion_energy, kFollowWindow));
  return m;
}

json speech_realism(const SpeechRealismConfig& config, const TrainingDataset& reference, const std::vector<EvalSubject>& subjects,
                    const std::function<void(const EvalProgress&)>& progress, const std::atomic<bool>* cancel) {
  config.validate();
  const std::vector<fs::path> files = wav_files(config.speech_dir);
  std::vector<SpeechMotionMetrics> real;
  std::vector<Matrix> real_positions;
  json report = {{"speech_dir", config.speech_dir}, {"max_seconds", config.max_seconds}, {"seeds", config.seeds}};
  report["reference"] = {{"source", config.reference_source},
                         {"clips", reference_metrics(config, reference, real, real_positions)}};
  report["reference"]["mean"] = mean_of(real);
  report["subjects"] = json::object();
  const double total = double(subjects.size() * files.size() * config.seeds.size());
  double done = 0;
  const std::vector<SpeechFile> speech = read_speech(files, config.max_seconds);   // once, for every subject
  report["reference"]["beat_chance"] = beat_chance(real_positions, speech);
  for (const auto& subject : subjects) {
    if (!subject.generate_timeline) continue;
    std::vector<SpeechMotionMetrics> all;
    json per_file = json::array();
    for (const SpeechFile& heard : speech) {
      const fs::path& file = heard.path;
      const double seconds = heard.seconds;
      for (std::uint64_t seed : config.seeds) {
        if (cancel && cancel->load()) throw Cancelled();
        if (progress) progress({subject.name + ": speech " + file.filename().string(), done / total});
        Timeline timeline;
        timeline.fps = kFps;
        timeline.seed = seed;
        timeline.source = file.string();
        TimelineSegment segment;
        segment.end = seconds;
        segment.audio = fs::absolute(file).string();
        segment.gamma = 0.0;
        timeline.segments.push_back(segment);
        const GeneratedMotion motion = subject.generate_timeline(timeline, true);
        all.push_back(measure_speech_motion(motion.positions, heard.features, heard.onsets));
        per_file.push_back({{"file", file.filename().string()}, {"seed", seed}, {"seconds", seconds},
                            {"metrics", all.back().to_json()}});
        done += 1;
      }
    }
    json entry = {{"files", per_file}, {"mean", mean_of(all)}};
    entry.update(ratios_and_targets(entry["mean"], report["reference"]["mean"]));
    report["subjects"][subject.name] = entry;
  }
  return report;
}

}  // namespace ft
