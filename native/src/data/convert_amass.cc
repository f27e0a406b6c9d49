// AMASS SMPL-X (+ HumanML3D index.csv ranges and texts/ captions) → training dataset (dataset_convert.h).
#include "freetalker/data/convert_amass.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>

#include "freetalker/base/constants.h"
#include "freetalker/base/error.h"
#include "freetalker/data/convert_bvh.h"
#include "freetalker/io/npy.h"
#include "freetalker/io/motion_input.h"
#include "freetalker/io/smplx_npz.h"

namespace ft {
namespace fs = std::filesystem;

namespace {

struct IndexRow {
  int start = 0, end = 0;
  std::string name;  // new_name without .npy
};

struct Caption {
  std::string text;
  double from = 0, to = 0;  // seconds; both 0 = the whole clip
};

// HumanML3D's trims in seconds, keyed by the set folder of its source_path.
double head_trim_seconds(const std::string& set) {
  if (set == "Eyes_Japan_Dataset" || set == "MPI_HDM05") return 3.0;
  if (set == "TotalCapture" || set == "MPI_Limits") return 1.0;
  if (set == "Transitions_mocap") return 0.5;
  return 0.0;
}

// ./pose_data/KIT/3/walk_poses.npy → candidate SMPL-X files under dir.
fs::path find_amass_file(const fs::path& dir, const std::string& source_path) {
  std::string rel = source_path;
  for (const char* prefix : {"./pose_data/", "pose_data/", "./"})
    if (rel.rfind(prefix, 0) == 0) rel = rel.substr(std::string(prefix).size());
  if (rel.size() > 4 && rel.substr(rel.size() - 4) == ".npy") rel.resize(rel.size() - 4);
  std::string stem = rel;
  if (stem.size() > 6 && stem.substr(stem.size() - 6) == "_poses") stem.resize(stem.size() - 6);
  const auto slash = rel.find('/');
  const std::string set = rel.substr(0, slash), rest_stem = slash == std::string::npos ? "" : stem.substr(slash);
  static const std::map<std::string, std::string> kSmplxSetNames = {
      {"BioMotionLab_NTroje", "BMLrub"}, {"MPI_HDM05", "HDM05"},       {"MPI_mosh", "MoSh"},
      {"SSM_synced", "SSM"},             {"Transitions_mocap", "Transitions"}, {"MPI_Limits", "PosePrior"},
      {"DFaust_67", "DFaust"}};
  std::vector<std::string> sets = {set};
  if (kSmplxSetNames.count(set)) sets.push_back(kSmplxSetNames.at(set));
  for (const auto& s : sets)
    for (bool underscores : {false, true}) {
      std::string base = s + rest_stem;
      if (underscores) std::replace(base.begin(), base.end(), ' ', '_');
      for (const char* suffix : {"_stageii.npz", "_poses.npz", ".npz"}) {
        const fs::path candidate = dir / (base + suffix);
        if (fs::is_regular_file(candidate)) return candidate;
      }
    }
  return {};
}

std::vector<Caption> read_captions(const fs::path& file) {
  std::vector<Caption> captions;
  std::ifstream in(file);
  if (!in) return captions;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::vector<std::string> parts(1);
    for (char c : line) {
      if (c == '#') parts.emplace_back();
      else parts.back().push_back(c);
    }
    if (parts[0].find_first_not_of(" \t") == std::string::npos) continue;
    Caption caption{parts[0]};
    const auto number = [](const std::string& s) {
      try {
        const double v = std::stod(s);
        return std::isfinite(v) ? v : 0.0;
      } catch (...) {
        return 0.0;  // HumanML3D writes "nan" or nothing for untagged lines
      }
    };
    if (parts.size() >= 4) caption.from = number(parts[2]), caption.to = number(parts[3]);
    captions.push_back(caption);
  }
  return captions;
}

// Python's data[start:end] on `frames` frames (end −1 = all but the last, as HumanML3D's humanact12 rows).
std::pair<int, int> python_slice(int frames, int start, int end) {
  const auto fix = [&](int i) { return std::clamp(i < 0 ? frames + i : i, 0, frames); };
  const int a = fix(start), b = fix(end);
  return {a, std::max(a, b)};
}

// AMASS's SMPL+H release stores 52 joints (156 columns): body 0..21, then the two hands. SMPL-X puts
// jaw and eyes at 22..24 before the hands, so the hands move up by 3 joints and jaw/eyes stay at rest.
SmplxMotion read_amass_npz(const std::string& path) {
  NpzFile file = read_npz(path);
  const auto poses = file.find("poses");
  if (poses != file.end() && poses->second.shape.size() == 2 && poses->second.shape[1] == 156) {
    const std::size_t frames = poses->second.shape[0];
    std::vector<double> values(frames * 165, 0.0);
    for (std::size_t t = 0; t < frames; ++t) {
      const double* in = poses->second.values.data() + t * 156;
      std::copy(in, in + 66, values.begin() + t * 165);
      std::copy(in + 66, in + 156, values.begin() + t * 165 + 75);
    }
    poses->second = NpyArray::from_values({frames, 165}, std::move(values));
  }
  return smplx_motion_from_npz(file, path);
}

MotionClip frames_of(const MotionClip& clip, int first, int last) {
  MotionClip out(last - first, clip.joints(), clip.fps);
  out.rotations = clip.rotations.middleRows(first, last - first);
  out.translation = clip.translation.middleRows(first, last - first);
  return out;
}

// What to convert: each source file's index rows (one whole-file row without an index) and AMASS set,
// and what the index names that is not converted.
struct AmassWork {
  std::map<fs::path, std::vector<IndexRow>> rows;
  std::map<fs::path, std::string> set_of;
  std::vector<std::string> missing;  // index source paths with no file under the folder
  int humanact = 0;                  // humanact12 index rows: not AMASS, skipped
};

// HumanML3D's index.csv: a row per range of an AMASS recording.
AmassWork work_from_index(const fs::path& root, const std::string& index_csv) {
  AmassWork work;
  for (const auto& row : read_csv(index_csv)) {
    const auto get = [&](const char* key) -> const std::string& {
      const auto found = row.find(key);
      if (found == row.end()) throw Error(index_csv + ": no '" + key + "' column (expected HumanML3D's index.csv)");
      return found->second;
    };
    const std::string& source = get("source_path");
    if (source.find("humanact12") != std::string::npos) {
      ++work.humanact;
      continue;
    }
    const fs::path file = find_amass_file(root, source);
    if (file.empty()) {
      work.missing.push_back(source);
      continue;
    }
    IndexRow r;
    try {
      r.start = std::stoi(get("start_frame")), r.end = std::stoi(get("end_frame"));
    } catch (const std::logic_error&) {
      throw Error(index_csv + ": row '" + get("new_name") + "' has a non-integer start or end frame");
    }
    r.name = fs::path(get("new_name")).stem().string();
    std::string rel = source.substr(source.find("pose_data/") == std::string::npos ? 0 : source.find("pose_data/") + 10);
    work.set_of[file] = rel.substr(0, rel.find('/'));
    work.rows[file].push_back(r);
  }
  return work;
}

// Without an index: every .npz under the folder, whole, named by its path.
AmassWork work_from_folder(const fs::path& root) {
  AmassWork work;
  for (const auto& entry : fs::recursive_directory_iterator(root))
    if (entry.is_regular_file() && entry.path().extension() == ".npz") {
      const fs::path rel = fs::relative(entry.path(), root);
      IndexRow r{0, std::numeric_limits<int>::max(), rel.parent_path().empty() ? rel.stem().string() : (rel.parent_path() / rel.stem()).string()};
      work.set_of[entry.path()] = rel.begin()->string();
      work.rows[entry.path()].push_back(r);
    }
  return work;
}

// A recording Y up at the model's rate, less HumanML3D's head trim of its set when asked for (the trims
// apply to index rows only).
MotionClip read_recording(const fs::path& file, const std::string& set, const Skeleton& skeleton,
                          const AmassConvertOptions& amass) {
  const SmplxMotion motion = read_amass_npz(file.string());
  MotionClip clip = model_frame_motion(skeleton, motion.clip, file.string());
  if (amass.humanml3d_trims && !amass.index_csv.empty()) {
    const int trim = static_cast<int>(head_trim_seconds(set) * kModelFps);
    if (trim >= clip.frames()) throw Error("shorter than HumanML3D's " + std::to_string(trim / double(kModelFps)) + " s head trim");
    clip = frames_of(clip, trim, clip.frames());
  }
  return clip;
}

// One index row of a recording: its range as a clip with the captions of the whole range, and every
// caption of a span as a clip of its own (a span that fails is skipped alone).
void add_index_row(DatasetWriter& writer, const Skeleton& skeleton, const fs::path& file, const std::string& recording,
                   const MotionClip& clip, const IndexRow& row, const AmassConvertOptions& amass) {
  const auto [first, last] = python_slice(clip.frames(), row.start, row.end);
  if (last - first < 2) throw Error("index range [" + std::to_string(row.start) + ", " + std::to_string(row.end) +
                                    ") leaves " + std::to_string(last - first) + " frames");
  const MotionClip range = frames_of(clip, first, last);
  std::vector<Caption> captions;
  if (!amass.texts_dir.empty()) captions = read_captions(fs::path(amass.texts_dir) / (row.name + ".txt"));
  DatasetClip whole;
  whole.id = row.name;
  whole.motion = dataset_motion_features(skeleton, range);
  int part = 0;
  for (const Caption& caption : captions) {
    if (caption.from == 0 && caption.to == 0) {
      whole.captions.push_back(caption.text);
      continue;
    }
    // A caption of a span: HumanML3D's motion[int(from·20):int(to·20)] as its own clip.
    const std::pair<int, int> slice =
        python_slice(range.frames(), static_cast<int>(caption.from * kModelFps), static_cast<int>(caption.to * kModelFps));
    const int a = slice.first, b = slice.second;  // plain ints: a lambda below captures them
    DatasetClip span;
    span.id = row.name + "_" + std::to_string(part++);
    span.captions = {caption.text};
    writer.attempt(file.string() + " [" + span.id + "]", [&] {
      if (b - a < 2) throw Error("tagged span leaves fewer than 2 frames");
      span.motion = dataset_motion_features(skeleton, frames_of(range, a, b));
      writer.add(recording, std::move(span));
    });
  }
  writer.add(recording, std::move(whole));
}

}  // namespace

ConvertSummary convert_amass(const std::string& dir, const AmassConvertOptions& amass, const ConvertOptions& options) {
  const fs::path root(dir);
  if (!fs::is_directory(root)) throw Error(dir + ": not a folder (expected AMASS SMPL-X sets, e.g. KIT/3/*_stageii.npz)");
  const AmassWork work = amass.index_csv.empty() ? work_from_folder(root) : work_from_index(root, amass.index_csv);
  std::vector<std::string> recordings;
  for (const auto& [file, rows] : work.rows) recordings.push_back(fs::relative(file, root).string());
  if (recordings.empty())
    throw Error(dir + ": no AMASS SMPL-X npz found" +
                (work.missing.empty() ? std::string() : " for any of the " + std::to_string(work.missing.size()) + " index rows (first: " + work.missing[0] + ")"));
  DatasetWriter writer(options, "amass", recordings);
  if (work.humanact > 0) writer.note(std::to_string(work.humanact) + " humanact12 index rows skipped (not AMASS)");
  if (!work.missing.empty())
    writer.note(std::to_string(work.missing.size()) + " index rows name AMASS files not under " + dir + " (first: " + work.missing[0] + ")");
  const Skeleton skeleton = Skeleton::smplx_neutral();
  for (const auto& item : work.rows) {
    const fs::path& file = item.first;  // not a structured binding: the lambdas below capture it
    const std::vector<IndexRow>& rows = item.second;
    const std::string recording = fs::relative(file, root).string();
    writer.begin(file.string());
    MotionClip clip;
    const bool read = writer.attempt(file.string(), [&] { clip = read_recording(file, work.set_of.at(file), skeleton, amass); });
    if (!read) continue;
    for (const IndexRow& row : rows)
      writer.attempt(file.string() + " [" + row.name + "]",
                     [&] { add_index_row(writer, skeleton, file, recording, clip, row, amass); });
  }
  return writer.finish();
}

}  // namespace ft
