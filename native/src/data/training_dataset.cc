// The training-dataset format (DESIGN §10): dataset.json + per-clip .npy arrays + normalisation stats.
//
// A dataset is user-made input that a long training run depends on, so load() checks everything up
// front (a typo found after an hour of training loses the hour) and names the file and clip at fault.
#include "freetalker/data/training_dataset.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "base/json_checks.h"
#include "freetalker/base/error.h"
#include "freetalker/base/file_checks.h"
#include "freetalker/io/npy.h"
#include "io/npy_internal.h"

namespace ft {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kFormatName = "freetalker-dataset";
constexpr int kFormatVersion = 1;
constexpr double kStdFloor = 1e-3;
const std::set<std::string> kSplits = {"train", "val", "test"};

[[noreturn]] void fail(const std::string& where, const std::string& why) { throw Error(where + ": " + why); }

using json_checks::joined;
using json_checks::reject_unknown_keys;

const json& require_key(const json& object, const std::string& key, const std::string& where) {
  const auto found = object.find(key);
  if (found == object.end()) fail(where, "missing key '" + key + "'");
  return *found;
}

int require_positive_int(const json& object, const std::string& key, const std::string& where) {
  const json& value = require_key(object, key, where);
  if (!value.is_number_integer() || value.get<int64_t>() < 1 || value.get<int64_t>() > (1 << 20))
    fail(where, "'" + key + "' must be a positive integer, got " + value.dump());
  return value.get<int>();
}

std::string require_string(const json& object, const std::string& key, const std::string& where) {
  const json& value = require_key(object, key, where);
  if (!value.is_string() || value.get<std::string>().empty())
    fail(where, "'" + key + "' must be a non-empty string, got " + value.dump());
  return value.get<std::string>();
}

// Dataset paths stay inside the dataset directory so a dataset can be moved or copied as one folder.
std::string require_relative_path(const json& object, const std::string& key, const std::string& where) {
  const std::string text = require_string(object, key, where);
  const fs::path path(text);
  if (path.is_absolute()) fail(where, "'" + key + "' = \"" + text + "\" must be relative to the dataset folder");
  for (const auto& part : path)
    if (part == "..") fail(where, "'" + key + "' = \"" + text + "\" must not leave the dataset folder");
  return text;
}

// A rows × cols float matrix from an .npy file; `what` names the array in messages.
MatrixF read_matrix(const fs::path& file, int cols, const std::string& what, const std::string& where) {
  NpyArray array;
  try {
    array = read_npy(file.string());
  } catch (const Error& e) {
    fail(where, e.what());
  }
  const std::string label = file.string();
  if (array.is_text() || array.dtype == NpyDType::boolean) fail(where, label + ": " + what + " must hold numbers");
  if (array.shape.size() != 2 || array.shape[1] != static_cast<std::size_t>(cols)) {
    fail(where, label + ": " + what + " has shape " + describe_shape(array.shape) + ", expected rows × " +
                    std::to_string(cols));
  }
  if (array.shape[0] == 0) fail(where, label + ": " + what + " has no rows");
  MatrixF matrix(static_cast<Eigen::Index>(array.shape[0]), cols);
  float* out = matrix.data();
  for (std::size_t i = 0; i < array.values.size(); ++i) {
    out[i] = static_cast<float>(array.values[i]);
    if (!std::isfinite(out[i]))
      fail(where, label + ": " + what + " holds " + (std::isnan(array.values[i]) ? "NaN" : "a non-finite value") +
                      " at row " + std::to_string(i / cols) + ", column " + std::to_string(i % cols));
  }
  return matrix;
}

std::vector<float> read_stats(const fs::path& file, int motion_dim, bool positive) {
  const std::string label = file.string();
  if (!fs::is_regular_file(file)) fail(label, "missing (every dataset needs stats/mean.npy and stats/std.npy)");
  const NpyArray array = read_npy(label);
  if (array.is_text() || array.shape != std::vector<std::size_t>{static_cast<std::size_t>(motion_dim)})
    fail(label, "expected " + std::to_string(motion_dim) + " numbers (motion_dim), got an array of " +
                    std::to_string(array.size()));
  std::vector<float> values(array.values.begin(), array.values.end());
  for (std::size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]) || (positive && !(values[i] > 0)))
      fail(label, "value " + std::to_string(array.values[i]) + " at index " + std::to_string(i) + " is " +
                      (positive ? "not a positive finite number" : "not finite"));
  return values;
}

// Our own uniform draws from the engine's raw output: std::uniform_*_distribution differ between
// standard libraries, and a seed must give the same windows everywhere.
std::uint64_t uniform_below(std::mt19937_64& rng, std::uint64_t n) {
  const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % n;
  std::uint64_t draw;
  do draw = rng(); while (draw >= limit);
  return draw % n;
}

double uniform_unit(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

std::string default_file(const std::string& folder, const DatasetClip& clip) { return folder + "/" + clip.id + ".npy"; }

NpyArray to_npy(const MatrixF& matrix) {
  return NpyArray::from_values({static_cast<std::size_t>(matrix.rows()), static_cast<std::size_t>(matrix.cols())},
                               std::vector<double>(matrix.data(), matrix.data() + matrix.size()), NpyDType::f32);
}

// dataset.json parsed, with no unknown keys, and of a format and version this build reads.
json read_manifest(const fs::path& root, const std::string& dir, const std::string& manifest_label) {
  std::ifstream in(root / "dataset.json");
  if (!in) fail(manifest_label, "cannot open (" + os_error_text(errno) + "; is '" + dir + "' a FreeTalker dataset folder?)");
  json manifest;
  try {
    manifest = json::parse(in);
  } catch (const json::exception& e) {
    fail(manifest_label, std::string("not valid JSON (") + e.what() + ")");
  }
  if (!manifest.is_object()) fail(manifest_label, "expected a JSON object");
  reject_unknown_keys(manifest, {"format", "version", "description", "fps", "motion_dim", "audio_dim", "text_dim",
                                 "source_weights", "clips", "audio_features"},
                      manifest_label);
  if (require_key(manifest, "format", manifest_label) != kFormatName)
    fail(manifest_label, "'format' must be \"" + std::string(kFormatName) + "\"");
  const json& version = require_key(manifest, "version", manifest_label);
  if (!version.is_number_integer() || version.get<int64_t>() < 1)
    fail(manifest_label, "'version' must be a positive integer");
  if (version.get<int64_t>() > kFormatVersion)
    fail(manifest_label, "version " + version.dump() + " is newer than this freetalker reads (" +
                             std::to_string(kFormatVersion) + ")");
  return manifest;
}

// The frame rate, feature widths and audio settings every clip is read against.
void read_dimensions(const json& manifest, const std::string& manifest_label, TrainingDataset& data) {
  data.fps = require_positive_int(manifest, "fps", manifest_label);
  data.motion_dim = require_positive_int(manifest, "motion_dim", manifest_label);
  data.audio_dim = require_positive_int(manifest, "audio_dim", manifest_label);
  data.text_dim = require_positive_int(manifest, "text_dim", manifest_label);
  if (manifest.contains("audio_features")) {
    try {
      data.audio_features = AudioFeatureConfig::from_json(manifest["audio_features"]);
    } catch (const Error& e) {
      fail(manifest_label, e.what());
    }
  }
}

std::string clip_where(const std::string& manifest_label, const std::string& id) {
  return manifest_label + ": clip '" + id + "'";
}

// Entry i of 'clips': its keys checked and its files found, whatever its split; no arrays read yet.
// `ids` holds the ids seen before it (an id must be unique).
DatasetClip read_clip_entry(const json& entry, std::size_t i, const std::string& manifest_label, const fs::path& root,
                            std::set<std::string>& ids) {
  std::string where = manifest_label + ": clip #" + std::to_string(i);
  if (!entry.is_object()) fail(where, "expected a JSON object");
  DatasetClip clip;
  clip.id = require_string(entry, "id", where);
  where = clip_where(manifest_label, clip.id);
  if (!ids.insert(clip.id).second) fail(where, "duplicate id");
  reject_unknown_keys(entry, {"id", "source", "split", "motion", "audio", "text", "captions"}, where);
  clip.source = require_string(entry, "source", where);
  clip.split = require_string(entry, "split", where);
  if (!kSplits.count(clip.split)) fail(where, "'split' = \"" + clip.split + "\" is not one of train, val, test");
  clip.motion_file = require_relative_path(entry, "motion", where);
  if (entry.contains("audio")) clip.audio_file = require_relative_path(entry, "audio", where);
  if (entry.contains("text")) clip.text_file = require_relative_path(entry, "text", where);
  for (const std::string* file : {&clip.motion_file, &clip.audio_file, &clip.text_file})
    if (!file->empty() && !fs::is_regular_file(root / *file)) fail(where, (root / *file).string() + " does not exist");
  if (entry.contains("captions")) {
    const json& captions = entry["captions"];
    if (!captions.is_array()) fail(where, "'captions' must be an array of strings");
    for (const json& caption : captions) {
      if (!caption.is_string()) fail(where, "'captions' must be an array of strings, found " + caption.dump());
      clip.captions.push_back(caption.get<std::string>());
    }
  }
  return clip;
}

// A clip's arrays: motion, and audio and text where the entry names them, frame-aligned with the
// motion and one text row per caption.
void read_clip_arrays(const fs::path& root, const TrainingDataset& data, const std::string& where, DatasetClip& clip) {
  clip.motion = read_matrix(root / clip.motion_file, data.motion_dim, "motion", where);
  if (!clip.audio_file.empty()) {
    clip.audio = read_matrix(root / clip.audio_file, data.audio_dim, "audio", where);
    if (clip.audio.rows() != clip.motion.rows())
      fail(where, "audio has " + std::to_string(clip.audio.rows()) + " rows but motion has " +
                      std::to_string(clip.motion.rows()) + " (they must be frame-aligned)");
  }
  if (!clip.text_file.empty()) {
    clip.text = read_matrix(root / clip.text_file, data.text_dim, "text", where);
    if (!clip.captions.empty() && clip.captions.size() != static_cast<std::size_t>(clip.text.rows()))
      fail(where, std::to_string(clip.captions.size()) + " captions but " + std::to_string(clip.text.rows()) +
                      " text embeddings (one per caption)");
  }
}

// Sampling weights of the sources in the loaded split, normalised to sum 1: equal unless the manifest
// gives 'source_weights', which may name only sources some clip has (all_sources, of every split) and
// must name every source of the split.
void assign_source_weights(const json& manifest, const std::string& manifest_label, const std::set<std::string>& all_sources,
                           const std::string& split, TrainingDataset& data) {
  std::set<std::string> present;
  for (const auto& clip : data.clips) present.insert(clip.source);
  std::map<std::string, double> given;
  if (manifest.contains("source_weights")) {
    const json& weights = manifest["source_weights"];
    if (!weights.is_object()) fail(manifest_label, "'source_weights' must be an object {source: weight}");
    for (const auto& [source, weight] : weights.items()) {
      if (!all_sources.count(source))
        fail(manifest_label, "'source_weights' names source '" + source + "' that no clip has (sources: " +
                                 joined(std::vector<std::string>(all_sources.begin(), all_sources.end())) + ")");
      if (!weight.is_number() || !std::isfinite(weight.get<double>()) || weight.get<double>() < 0)
        fail(manifest_label, "'source_weights' for '" + source + "' must be a non-negative number");
      given[source] = weight.get<double>();
    }
  }
  double total = 0;
  for (const auto& source : present) {
    if (!given.empty() && !given.count(source))
      fail(manifest_label, "'source_weights' has no weight for source '" + source + "' (use 0 to leave it out)");
    const double weight = given.empty() ? 1.0 : given[source];
    data.source_weights[source] = weight;
    total += weight;
  }
  if (!(total > 0)) fail(manifest_label, "'source_weights' are all 0 for the sources in split '" + split + "'");
  for (auto& [source, weight] : data.source_weights) weight /= total;
}

}  // namespace

TrainingDataset TrainingDataset::load(const std::string& dir, const std::string& split) {
  if (split != "all" && !kSplits.count(split))
    throw Error("dataset split '" + split + "' is not one of train, val, test, all");
  const fs::path root(dir);
  const std::string manifest_label = (root / "dataset.json").string();
  const json manifest = read_manifest(root, dir, manifest_label);
  TrainingDataset data;
  data.root = dir;
  read_dimensions(manifest, manifest_label, data);

  const json& clips = require_key(manifest, "clips", manifest_label);
  if (!clips.is_array()) fail(manifest_label, "'clips' must be an array");
  std::set<std::string> ids, all_sources;
  for (std::size_t i = 0; i < clips.size(); ++i) {
    DatasetClip clip = read_clip_entry(clips[i], i, manifest_label, root, ids);
    all_sources.insert(clip.source);
    if (split != "all" && clip.split != split) continue;
    // Only the requested split's arrays are read; the other splits' files were checked to exist.
    read_clip_arrays(root, data, clip_where(manifest_label, clip.id), clip);
    data.clips.push_back(std::move(clip));
  }
  if (data.clips.empty()) fail(manifest_label, "no clips in split '" + split + "'");

  assign_source_weights(manifest, manifest_label, all_sources, split, data);
  data.mean = read_stats(root / "stats" / "mean.npy", data.motion_dim, false);
  data.std = read_stats(root / "stats" / "std.npy", data.motion_dim, true);
  return data;
}

void TrainingDataset::write_manifest(const std::string& dir, const TrainingDataset& data) {
  json clips = json::array();
  for (const auto& clip : data.clips) {
    json entry = {{"id", clip.id}, {"source", clip.source}, {"split", clip.split},
                  {"motion", clip.motion_file.empty() ? default_file("motion", clip) : clip.motion_file}};
    if (!clip.audio_file.empty() || clip.audio.size() > 0)
      entry["audio"] = clip.audio_file.empty() ? default_file("audio", clip) : clip.audio_file;
    if (!clip.text_file.empty() || clip.text.size() > 0)
      entry["text"] = clip.text_file.empty() ? default_file("text", clip) : clip.text_file;
    if (!clip.captions.empty()) entry["captions"] = clip.captions;
    clips.push_back(std::move(entry));
  }
  json manifest = {{"format", kFormatName},          {"version", kFormatVersion},     {"fps", data.fps},
                   {"motion_dim", data.motion_dim}, {"audio_dim", data.audio_dim}, {"text_dim", data.text_dim},
                   {"clips", std::move(clips)}};
  if (!data.source_weights.empty()) manifest["source_weights"] = data.source_weights;
  manifest["audio_features"] = data.audio_features.to_json();
  fs::create_directories(dir);
  const std::string text = manifest.dump(1) + "\n";
  write_file_atomically((fs::path(dir) / "dataset.json").string(), [&](const std::string& temporary) {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out || !(out << text).flush()) throw Error(temporary + ": cannot write (" + os_error_text(errno) + ")");
  });
}

void TrainingDataset::write_clip(const std::string& dir, const DatasetClip& clip) {
  const auto write = [&](const std::string& file, const std::string& folder, const MatrixF& matrix) {
    const fs::path path = fs::path(dir) / (file.empty() ? default_file(folder, clip) : file);
    fs::create_directories(path.parent_path());
    write_npy(path.string(), to_npy(matrix));
  };
  write(clip.motion_file, "motion", clip.motion);
  if (clip.audio.size() > 0) write(clip.audio_file, "audio", clip.audio);
  if (clip.text.size() > 0) write(clip.text_file, "text", clip.text);
}

void TrainingDataset::write_stats(const std::string& dir) const {
  if (mean.size() != static_cast<std::size_t>(motion_dim) || std.size() != static_cast<std::size_t>(motion_dim))
    throw Error(dir + ": stats must hold motion_dim (" + std::to_string(motion_dim) + ") values each");
  const fs::path folder = fs::path(dir) / "stats";
  fs::create_directories(folder);
  const auto as_npy = [](const std::vector<float>& values) {
    return NpyArray::from_values({values.size()}, std::vector<double>(values.begin(), values.end()), NpyDType::f32);
  };
  write_npy((folder / "mean.npy").string(), as_npy(mean));
  write_npy((folder / "std.npy").string(), as_npy(std));
}

namespace {

// Weighted mean and std per column, two passes in double: the single-pass E[x²] − E[x]² loses the small
// variances of near-constant dims.
void weighted_stats(const std::vector<std::pair<const MatrixF*, double>>& rows_with_weight, int dim, std::vector<float>& mean,
                    std::vector<float>& std) {
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(dim), squares = Eigen::VectorXd::Zero(dim);
  double total = 0;
  for (const auto& [motion, weight] : rows_with_weight) {
    sum += weight * motion->cast<double>().colwise().sum().transpose();
    total += weight * static_cast<double>(motion->rows());
  }
  const Eigen::VectorXd average = sum / total;
  for (const auto& [motion, weight] : rows_with_weight)
    squares += weight * (motion->cast<double>().rowwise() - average.transpose()).array().square().matrix().colwise().sum().transpose();
  mean.assign(dim, 0.0f);
  std.assign(dim, 0.0f);
  for (int d = 0; d < dim; ++d) {
    mean[d] = static_cast<float>(average[d]);
    std[d] = static_cast<float>(std::max(kStdFloor, std::sqrt(squares[d] / total)));
  }
}

}  // namespace

void TrainingDataset::compute_stats(const std::string& split) {
  std::vector<std::pair<const MatrixF*, double>> chosen;
  Eigen::Index rows = 0;
  for (const auto& clip : clips) {
    if (split != "all" && clip.split != split) continue;
    if (clip.motion.cols() != motion_dim) throw Error("clip '" + clip.id + "': motion does not have motion_dim columns");
    chosen.emplace_back(&clip.motion, 1.0);
    rows += clip.motion.rows();
  }
  if (rows == 0) throw Error("cannot compute stats: no motion rows in split '" + split + "'");
  weighted_stats(chosen, motion_dim, mean, std);
}

void TrainingDataset::compute_window_stats(int window, std::vector<float>& out_mean, std::vector<float>& out_std) const {
  if (window < 1) throw Error("training window must be at least 1 frame, got " + std::to_string(window));
  std::map<std::string, int> clips_per_source;
  for (const auto& clip : clips) ++clips_per_source[clip.source];
  std::vector<std::pair<const MatrixF*, double>> chosen;
  for (const auto& clip : clips) {
    const auto weight = source_weights.find(clip.source);
    if (weight == source_weights.end() || !(weight->second > 0) || clip.motion.rows() == 0) continue;
    if (clip.motion.cols() != motion_dim) throw Error("clip '" + clip.id + "': motion does not have motion_dim columns");
    const double rows = static_cast<double>(clip.motion.rows());
    chosen.emplace_back(&clip.motion, weight->second / clips_per_source[clip.source] * std::min(rows, double(window)) / rows);
  }
  if (chosen.empty()) throw Error("dataset '" + root + "': no clip of a source with a positive weight to compute stats from");
  weighted_stats(chosen, motion_dim, out_mean, out_std);
}

TrainingWindow TrainingDataset::sample_window(std::mt19937_64& rng, int window, double text_drop) const {
  if (window < 1) throw Error("training window must be at least 1 frame, got " + std::to_string(window));
  if (!(text_drop >= 0.0 && text_drop <= 1.0))
    throw Error("text_drop must lie in [0, 1], got " + std::to_string(text_drop));
  // Clip counts per source are recomputed each call (cheap next to a training step) so the dataset
  // stays a plain struct that callers may edit.
  std::map<std::string, std::vector<int>> by_source;
  for (std::size_t i = 0; i < clips.size(); ++i) by_source[clips[i].source].push_back(static_cast<int>(i));
  double total = 0;
  for (const auto& [source, weight] : source_weights)
    if (by_source.count(source) && weight > 0) total += weight;
  if (!(total > 0)) throw Error("dataset '" + root + "': no source with clips and a positive weight to sample from");

  const double pick = uniform_unit(rng) * total;
  const std::vector<int>* members = nullptr;
  double cumulative = 0;
  for (const auto& [source, weight] : source_weights) {
    if (!by_source.count(source) || !(weight > 0)) continue;
    members = &by_source[source];
    cumulative += weight;
    if (pick < cumulative) break;  // rounding can leave pick ≥ the final sum: the last source then wins
  }
  TrainingWindow w;
  w.clip = (*members)[uniform_below(rng, members->size())];
  const DatasetClip& clip = clips[static_cast<std::size_t>(w.clip)];
  const auto rows = static_cast<int>(clip.motion.rows());
  w.length = std::min(rows, window);
  w.start = static_cast<int>(uniform_below(rng, static_cast<std::uint64_t>(rows - w.length) + 1));
  // Text rows and captions are one per caption when both exist (load checks it).
  const auto captions = clip.text.rows() > 0 ? static_cast<std::uint64_t>(clip.text.rows()) : clip.captions.size();
  if (captions > 0) {
    w.caption = static_cast<int>(uniform_below(rng, captions));
    if (uniform_unit(rng) < text_drop) w.caption = -1;
  }
  return w;
}

double TrainingDataset::total_minutes() const {
  double rows = 0;
  for (const auto& clip : clips) rows += static_cast<double>(clip.motion.rows());
  return rows / fps / 60.0;
}

}  // namespace ft
