// DatasetWriter: the part every converter shares — split by recording, staged writes, streaming
// train-split statistics, the manifest and the summary (dataset_writer.h).
#include "freetalker/data/dataset_writer.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "freetalker/base/error.h"
#include "freetalker/base/file_checks.h"
#include "freetalker/base/seeds.h"
#include "freetalker/motion/motion_features.h"

namespace ft {
namespace fs = std::filesystem;

namespace {

constexpr double kStdFloor = 1e-3;  // as TrainingDataset::compute_stats
constexpr const char* kStaging = ".convert-staging";
// Up to this many clips, the summary shows every clip's gate numbers (a handful of BVH files is
// checked by reading them); a larger run (AMASS: thousands) lists only the clips that failed.
constexpr std::size_t kGateLinesForEveryClip = 20;

// Per-dimension running mean and sum of squared deviations, merged clip by clip (Chan et al.), in
// double so near-constant dimensions keep their small variances.
struct RunningStats {
  double rows = 0;
  Eigen::VectorXd mean, m2;
  void add(const MatrixF& motion) {
    if (motion.rows() == 0) return;
    const Eigen::MatrixXd x = motion.cast<double>();
    const double n = static_cast<double>(x.rows());
    const Eigen::VectorXd clip_mean = x.colwise().mean().transpose();
    const Eigen::VectorXd clip_m2 = (x.rowwise() - clip_mean.transpose()).array().square().colwise().sum().transpose();
    if (rows == 0) {
      rows = n, mean = clip_mean, m2 = clip_m2;
      return;
    }
    const Eigen::VectorXd delta = clip_mean - mean;
    const double total = rows + n;
    mean += delta * (n / total);
    m2 += clip_m2 + delta.cwiseProduct(delta) * (rows * n / total);
    rows = total;
  }
};

std::string fixed(double value, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, value);
  return buffer;
}

}  // namespace

void ConvertOptions::validate() const {
  if (output.empty()) throw Error("convert: 'output' (the dataset folder) is empty");
  if (!(train_fraction > 0 && train_fraction <= 1)) throw Error("convert: 'train_fraction' must lie in (0, 1]");
  if (!(val_fraction >= 0 && train_fraction + val_fraction <= 1 + 1e-12))
    throw Error("convert: 'val_fraction' must be ≥ 0 and train_fraction + val_fraction ≤ 1");
  if (min_frames < 1) throw Error("convert: 'min_frames' must be at least 1");
  if (append && overwrite) throw Error("convert: 'append' and 'overwrite' exclude each other");
  audio_features.validate();
  plausibility.validate();
}

std::map<std::string, std::string> assign_splits(std::vector<std::string> recordings, std::uint64_t seed,
                                                 double train_fraction, double val_fraction) {
  std::sort(recordings.begin(), recordings.end());
  recordings.erase(std::unique(recordings.begin(), recordings.end()), recordings.end());
  const std::size_t n = recordings.size();
  for (std::size_t i = n; i > 1; --i) {
    // splitmix64 draws are reproducible everywhere; the modulo bias is < 2⁻⁴⁰ for any real n.
    const std::size_t j = static_cast<std::size_t>(mix_seed(seed, i) % i);
    std::swap(recordings[i - 1], recordings[j]);
  }
  std::size_t train = static_cast<std::size_t>(std::llround(train_fraction * static_cast<double>(n)));
  std::size_t val = static_cast<std::size_t>(std::llround(val_fraction * static_cast<double>(n)));
  train = std::max<std::size_t>(std::min(train, n), n > 0 ? 1 : 0);
  val = std::min(val, n - train);
  std::map<std::string, std::string> split;
  for (std::size_t i = 0; i < n; ++i) split[recordings[i]] = i < train ? "train" : i < train + val ? "val" : "test";
  return split;
}

std::string dataset_clip_id(const std::string& name) {
  std::string id;
  for (char c : name) id += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.' || c == '_') ? c : '_';
  while (!id.empty() && id.front() == '.') id.erase(id.begin());  // no hidden files
  return id.empty() ? "clip" : id;
}

MatrixF dataset_audio_features(const std::string& path, const ConvertOptions& options) {
  try {
    return audio_features_from_file(path, options.audio_features, {}, {}, options.cancel);
  } catch (const Cancelled&) {
    throw;
  } catch (const Error& e) {
    throw Error(std::string("audio: ") + e.what());
  }
}

MatrixF dataset_motion_features(const Skeleton& skeleton, const MotionClip& clip_20fps) {
  return encode_features(skeleton, clip_20fps).cast<float>();
}

struct DatasetWriter::State {
  ConvertOptions options;
  Skeleton skeleton = Skeleton::smplx_neutral();  // what the gate decodes the features onto
  std::string default_source;
  std::map<std::string, std::string> splits;
  TrainingDataset manifest;          // previous clips (append) + this run's, arrays dropped after writing
  std::set<std::string> new_ids;
  std::set<std::string> converted_recordings;
  std::vector<std::string> stale_files;  // files of an overwritten dataset that this run does not rewrite
  RunningStats stats;
  ConvertSummary summary;
  fs::path staging;
  int done = 0, total = 0;
  bool started = false, finished = false;
  bool created_output = false;  // the folder did not exist before this run
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
};

DatasetWriter::DatasetWriter(ConvertOptions options, const std::string& default_source,
                             const std::vector<std::string>& recordings)
    : state_(std::make_unique<State>()) {
  options.validate();
  State& s = *state_;
  s.options = std::move(options);
  s.default_source = s.options.source.empty() ? default_source : s.options.source;
  s.splits = assign_splits(recordings, s.options.split_seed, s.options.train_fraction, s.options.val_fraction);
  s.total = static_cast<int>(recordings.size());
  s.summary.output = s.options.output;
  s.manifest.audio_features = s.options.audio_features;
  const fs::path out(s.options.output);
  const fs::path manifest_file = out / "dataset.json";
  if (fs::exists(manifest_file)) {
    if (s.options.append) {
      TrainingDataset old = TrainingDataset::load(out.string(), "all");
      if (old.audio_features.to_json() != s.options.audio_features.to_json())
        throw Error(manifest_file.string() + ": its audio_features settings differ from this run's; append needs the same");
      s.manifest.source_weights.clear();
      std::ifstream in(manifest_file);
      const nlohmann::json j = nlohmann::json::parse(in);
      if (j.contains("source_weights")) s.manifest.source_weights = j["source_weights"].get<std::map<std::string, double>>();
      s.manifest.clips = std::move(old.clips);
    } else if (s.options.overwrite) {
      std::ifstream in(manifest_file);
      const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
      if (j.is_object() && j.contains("clips") && j["clips"].is_array())
        for (const auto& clip : j["clips"])
          for (const char* key : {"motion", "audio", "text"})
            if (clip.contains(key) && clip[key].is_string()) s.stale_files.push_back(clip[key].get<std::string>());
    } else {
      throw Error(manifest_file.string() + ": a dataset exists here; pass --append to add to it or --overwrite to replace it");
    }
  }
  s.created_output = !fs::exists(out);
  s.staging = out / kStaging;
  fs::remove_all(s.staging);  // a crashed earlier run's leftovers
  fs::create_directories(s.staging);
}

DatasetWriter::~DatasetWriter() {
  std::error_code ignored;
  if (!state_ || state_->finished) return;
  fs::remove_all(state_->staging, ignored);
  if (state_->created_output && fs::is_empty(state_->options.output, ignored)) fs::remove(state_->options.output, ignored);
}

const ConvertOptions& DatasetWriter::options() const { return state_->options; }

const std::string& DatasetWriter::split_of(const std::string& recording) const {
  const auto found = state_->splits.find(recording);
  if (found == state_->splits.end()) throw Error("convert: recording '" + recording + "' was not announced to the writer");
  return found->second;
}

void DatasetWriter::check_cancel() const {
  if (state_->options.cancel && state_->options.cancel->load()) throw Cancelled();
}

void DatasetWriter::begin(const std::string& item) {
  State& s = *state_;
  check_cancel();
  if (s.started) ++s.done;
  s.started = true;
  if (s.options.progress) s.options.progress({s.done, s.total, item});
}

bool DatasetWriter::attempt(const std::string& item, const std::function<void()>& work) {
  try {
    work();
    return true;
  } catch (const Cancelled&) {
    throw;
  } catch (const Error& e) {
    skip(item, e.what());
    return false;
  }
}

void DatasetWriter::skip(const std::string& file, const std::string& reason) {
  // Readers' messages start with the file name; the summary line already shows it.
  std::string text = reason;
  if (text.rfind(file + ": ", 0) == 0) text = text.substr(file.size() + 2);
  else if (text.rfind(file + ":", 0) == 0 && text.size() > file.size() + 1 && std::isdigit(static_cast<unsigned char>(text[file.size() + 1])))
    text = "line " + text.substr(file.size() + 1);
  state_->summary.skipped.push_back({file, text});
}

void DatasetWriter::note(const std::string& remark) { state_->summary.notes.push_back(remark); }

void DatasetWriter::write_side_file(const std::string& relative_path, const std::string& text) {
  const fs::path path = state_->staging / relative_path;
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out || !(out << text).flush()) throw Error(path.string() + ": cannot write (" + os_error_text(errno) + ")");
}

void DatasetWriter::add(const std::string& recording, DatasetClip clip) {
  State& s = *state_;
  check_cancel();
  clip.id = dataset_clip_id(clip.id);
  if (clip.motion.rows() < s.options.min_frames)
    throw Error("clip '" + clip.id + "': " + std::to_string(clip.motion.rows()) + " feature rows, fewer than min_frames (" +
                std::to_string(s.options.min_frames) + ")");
  if (clip.motion.cols() != s.manifest.motion_dim)
    throw Error("clip '" + clip.id + "': motion has " + std::to_string(clip.motion.cols()) + " columns, not " +
                std::to_string(s.manifest.motion_dim));
  // The gate comes before anything is written or recorded, so a refused clip leaves no trace.
  PlausibilityReport gate = check_feature_plausibility(s.skeleton, clip.motion, s.manifest.fps, s.options.plausibility);
  gate.clip = clip.id;
  if (!gate.passed() && s.options.strict) throw Error("implausible motion, refused (--strict): " + gate.text());
  if (!s.new_ids.insert(clip.id).second) throw Error("clip '" + clip.id + "': two clips of this run share the id");
  if (clip.audio.size() > 0) {
    if (clip.audio.cols() != s.manifest.audio_dim)
      throw Error("clip '" + clip.id + "': audio has " + std::to_string(clip.audio.cols()) + " columns, not " +
                  std::to_string(s.manifest.audio_dim));
    const Eigen::Index rows = std::min(clip.motion.rows(), clip.audio.rows());
    if (std::abs(clip.motion.rows() - clip.audio.rows()) > 20)
      note(clip.id + ": motion has " + std::to_string(clip.motion.rows()) + " rows, audio " +
           std::to_string(clip.audio.rows()) + "; both cut to " + std::to_string(rows));
    clip.motion.conservativeResize(rows, Eigen::NoChange);
    clip.audio.conservativeResize(rows, Eigen::NoChange);
  }
  clip.split = split_of(recording);
  s.converted_recordings.insert(recording);
  if (clip.source.empty()) clip.source = s.default_source;
  if (clip.captions.empty()) clip.captions = s.options.default_captions;
  clip.motion_file = clip.audio_file = clip.text_file = "";
  TrainingDataset::write_clip(s.staging.string(), clip);
  const double minutes = static_cast<double>(clip.motion.rows()) / s.manifest.fps / 60.0;
  if (clip.split == "train") s.stats.add(clip.motion);
  s.summary.clips++;
  s.summary.clips_per_split[clip.split]++;
  s.summary.minutes_per_split[clip.split] += minutes;
  s.summary.minutes += minutes;
  if (clip.audio.size() > 0) s.summary.clips_with_audio++;
  s.summary.plausibility.push_back(std::move(gate));
  // Keep only what the manifest needs; the arrays are on disk.
  clip.motion_file = "motion/" + clip.id + ".npy";
  if (clip.audio.size() > 0) clip.audio_file = "audio/" + clip.id + ".npy";
  if (clip.text.size() > 0) clip.text_file = "text/" + clip.id + ".npy";
  clip.motion.resize(0, 0), clip.audio.resize(0, 0), clip.text.resize(0, 0);
  // A clip replacing an earlier one of the same id (append) takes its place.
  auto& clips = s.manifest.clips;
  clips.erase(std::remove_if(clips.begin(), clips.end(), [&](const DatasetClip& c) { return c.id == clip.id; }), clips.end());
  clips.push_back(std::move(clip));
}

ConvertSummary DatasetWriter::finish() {
  State& s = *state_;
  check_cancel();
  if (s.started) ++s.done;
  s.summary.recordings = static_cast<int>(s.converted_recordings.size());
  if (s.summary.clips == 0) {
    std::string reasons;
    for (const auto& skipped : s.summary.skipped) reasons += "\n  " + skipped.file + ": " + skipped.reason;
    throw Error("convert: nothing converted into " + s.options.output +
                (reasons.empty() ? std::string(" (no input files found)") : ":" + reasons));
  }
  // Earlier clips (append) count towards the train statistics too; their arrays are read one clip at a time.
  for (auto& clip : s.manifest.clips) {
    if (s.new_ids.count(clip.id)) continue;
    s.summary.previous_clips++;
    if (clip.split == "train") s.stats.add(clip.motion);
    clip.motion.resize(0, 0), clip.audio.resize(0, 0), clip.text.resize(0, 0);
  }
  if (s.stats.rows == 0)
    throw Error("convert: no clip landed in the train split, so no statistics can be computed (more recordings, or a "
                "larger train_fraction)");
  const fs::path out(s.options.output);
  for (const char* folder : {"motion", "audio", "text", "transcripts"}) {
    const fs::path from = s.staging / folder;
    if (!fs::exists(from)) continue;
    fs::create_directories(out / folder);
    for (const auto& entry : fs::directory_iterator(from)) fs::rename(entry.path(), out / folder / entry.path().filename());
  }
  std::set<std::string> kept;
  for (const auto& clip : s.manifest.clips)
    for (const auto* file : {&clip.motion_file, &clip.audio_file, &clip.text_file})
      if (!file->empty()) kept.insert(*file);
  for (const auto& stale : s.stale_files)
    if (!kept.count(stale) && stale.find("..") == std::string::npos) fs::remove(out / stale);
  s.manifest.mean.assign(s.manifest.motion_dim, 0.0f);
  s.manifest.std.assign(s.manifest.motion_dim, 0.0f);
  for (int d = 0; d < s.manifest.motion_dim; ++d) {
    s.manifest.mean[d] = static_cast<float>(s.stats.mean[d]);
    s.manifest.std[d] = static_cast<float>(std::max(kStdFloor, std::sqrt(s.stats.m2[d] / s.stats.rows)));
  }
  s.manifest.write_stats(out.string());
  TrainingDataset::write_manifest(out.string(), s.manifest);
  fs::remove_all(s.staging);
  s.finished = true;
  s.summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - s.start).count();
  if (s.options.progress) s.options.progress({s.total, s.total, ""});
  return s.summary;
}

std::string ConvertSummary::text() const {
  std::ostringstream out;
  out << "converted " << clips << " clip" << (clips == 1 ? "" : "s") << " (" << fixed(minutes, 2) << " min, "
      << clips_with_audio << " with audio) into " << output << " in " << fixed(seconds, 1) << " s\n";
  for (const char* split : {"train", "val", "test"}) {
    const auto n = clips_per_split.find(split);
    const auto m = minutes_per_split.find(split);
    out << "  " << split << ": " << (n == clips_per_split.end() ? 0 : n->second) << " clips, "
        << fixed(m == minutes_per_split.end() ? 0.0 : m->second, 2) << " min\n";
  }
  if (previous_clips > 0) out << "  kept " << previous_clips << " clips already in the dataset\n";
  for (const auto& remark : notes) out << "  note: " << remark << "\n";
  const auto failed = std::count_if(plausibility.begin(), plausibility.end(), [](const PlausibilityReport& r) { return !r.passed(); });
  out << "plausibility gate: " << plausibility.size() - failed << " passed, " << failed
      << " failed and kept (--strict refuses them; refused clips are among the skipped)\n";
  for (const auto& r : plausibility)
    if (!r.passed() || plausibility.size() <= kGateLinesForEveryClip)
      out << "  " << (r.passed() ? "pass" : "WARN") << " " << r.clip << ": " << r.text() << "\n";
  out << "skipped " << skipped.size() << " file" << (skipped.size() == 1 ? "" : "s") << (skipped.empty() ? "" : ":") << "\n";
  for (const auto& s : skipped) out << "  " << s.file << ": " << s.reason << "\n";
  return out.str();
}

}  // namespace ft
