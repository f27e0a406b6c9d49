// BVH files (any humanoid rig) → SMPL-X by retargeting → training dataset (dataset_convert.h).
#include "freetalker/data/convert_bvh.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "freetalker/base/error.h"
#include "freetalker/base/file_checks.h"
#include "freetalker/data/bvh_trim.h"
#include "freetalker/data/source_labels.h"
#include "freetalker/io/bvh.h"
#include "freetalker/io/npy.h"
#include "freetalker/motion/motion_features.h"

namespace ft {
namespace fs = std::filesystem;

namespace {

std::vector<std::string> split_csv_line(const std::string& line, const std::string& label) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') fields.back() += '"', ++i;
      else if (c == '"') quoted = false;
      else fields.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else if (c != '\r') {
      fields.back() += c;
    }
  }
  if (quoted) throw Error(label + ": unterminated quoted field");
  return fields;
}

// The per-clip note: what the retargeter chose and what the trim cut.
std::string retarget_note(const std::string& stem, const RetargetResult& r, const CalibrationTrim& trim) {
  char remark[320];
  std::snprintf(remark, sizeof remark,
                "%s: map %s, %d SMPL-X joints mapped, units %s, %s up, pelvis %.2f m high, root scale %.3f; trimmed %d + %d "
                "frames (%.2f s + %.2f s) of held T-pose/rest pose",
                stem.c_str(), r.bone_map.c_str(), r.mapped_joints, r.units.c_str(), r.source_up.c_str(), r.source_height_m,
                r.root_scale, trim.start, trim.end, trim.start_s, trim.end_s);
  std::string note = remark;
  for (const auto& problem : r.map_problems) note += "; map problem: " + problem;
  return note;
}

}  // namespace

std::vector<std::map<std::string, std::string>> read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open CSV file (" + os_error_text(errno) + ")");
  std::string line;
  if (!std::getline(in, line)) throw Error(path + ": empty CSV file (expected a header line)");
  const std::vector<std::string> header = split_csv_line(line, path + ":1");
  std::vector<std::map<std::string, std::string>> rows;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<std::string> fields = split_csv_line(line, path + ":" + std::to_string(number));
    if (fields.size() != header.size())
      throw Error(path + ":" + std::to_string(number) + ": " + std::to_string(fields.size()) + " fields, header has " +
                  std::to_string(header.size()));
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < header.size(); ++k) row[header[k]] = fields[k];
    rows.push_back(std::move(row));
  }
  return rows;
}

ConvertSummary convert_bvh(const std::vector<std::string>& files, const BvhConvertOptions& bvh_options,
                           const ConvertOptions& options) {
  bvh_options.retarget.validate();
  if (bvh_options.trim != "auto" && bvh_options.trim != "none")
    throw Error("convert bvh: 'trim' must be auto or none, got '" + bvh_options.trim + "'");
  if (files.empty()) throw Error("convert bvh: no input files");
  const Skeleton skeleton = Skeleton::smplx_neutral();
  BoneMap fixed_map;
  const bool automatic = bvh_options.bone_map == "auto";
  if (!automatic) {
    const auto names = BoneMap::builtin_names();
    fixed_map = std::find(names.begin(), names.end(), bvh_options.bone_map) != names.end()
                    ? BoneMap::builtin(bvh_options.bone_map, skeleton)
                    : BoneMap::load(bvh_options.bone_map, skeleton);
  }
  std::map<std::string, std::vector<std::string>> captions;  // file stem → captions
  if (!bvh_options.captions_csv.empty()) {
    for (const auto& row : read_csv(bvh_options.captions_csv)) {
      const auto file = row.find("file");
      auto text = row.find("description");
      if (text == row.end()) text = row.find("caption");
      if (file == row.end() || text == row.end())
        throw Error(bvh_options.captions_csv + ": needs a 'file' column and a 'description' or 'caption' column");
      if (!text->second.empty()) captions[fs::path(file->second).stem().string()].push_back(text->second);
    }
  }
  std::vector<std::string> recordings;
  for (const auto& file : files) recordings.push_back(fs::path(file).stem().string());
  DatasetWriter writer(options, "bvh", recordings);
  std::map<std::string, Matrix> positions;  // clip id → decoded joints (bvh_options.positions)
  for (const auto& file : files) {
    const std::string stem = fs::path(file).stem().string();
    writer.begin(file);
    writer.attempt(file, [&] {
      const BvhFile whole = read_bvh(file);
      const BoneMap map = automatic ? choose_bone_map(whole, skeleton) : fixed_map;
      const CalibrationTrim trim = bvh_options.trim == "auto" ? find_calibration_frames(whole, skeleton, map) : CalibrationTrim{};
      const RetargetResult retargeted = retarget_bvh(trim_bvh(whole, trim), skeleton, map, bvh_options.retarget);
      DatasetClip clip;
      clip.id = stem;
      clip.motion = dataset_motion_features(skeleton, retargeted.clip);
      if (bvh_options.positions) positions[dataset_clip_id(stem)] = decode_features(skeleton, clip.motion.cast<double>(), retargeted.clip.fps).positions;
      if (captions.count(stem)) clip.captions = captions[stem];
      if (options.audio) {
        std::vector<fs::path> folders = {fs::path(file).parent_path()};
        if (!bvh_options.audio_dir.empty()) folders.emplace_back(bvh_options.audio_dir);
        for (const fs::path& folder : folders) {
          const fs::path wav = folder / (stem + ".wav");
          if (!fs::is_regular_file(wav)) continue;
          clip.audio = dataset_audio_features(wav.string(), options);
          break;
        }
      }
      // The note first: a clip the gate refuses keeps the retargeting facts that explain it.
      writer.note(retarget_note(stem, retargeted, trim));
      writer.add(stem, std::move(clip));
    });
  }
  ConvertSummary summary = writer.finish();
  // Beside the dataset, now that it is in place (tools/render_contact_sheet.py reads them).
  write_clip_positions(options.output, positions, summary);
  return summary;
}

}  // namespace ft
