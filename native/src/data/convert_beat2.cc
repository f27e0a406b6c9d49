// BEAT2 (SMPL-X + FLAME npz, 16 kHz wav, MFA TextGrid) → training dataset (dataset_convert.h).
#include "freetalker/data/convert_beat2.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "freetalker/base/constants.h"
#include "freetalker/base/file_checks.h"
#include "freetalker/base/error.h"
#include "freetalker/io/motion_input.h"
#include "freetalker/io/smplx_npz.h"

namespace ft {
namespace fs = std::filesystem;

namespace {

// The folder of a real BEAT2 release if it has one, else DIR itself (files side by side).
fs::path layout_folder(const fs::path& dir, const char* folder) {
  return fs::is_directory(dir / folder) ? dir / folder : dir;
}

fs::path find_sibling(const fs::path& folder, const std::string& stem, const std::vector<std::string>& extensions) {
  for (const auto& ext : extensions) {
    const fs::path candidate = folder / (stem + ext);
    if (fs::is_regular_file(candidate)) return candidate;
  }
  return {};
}

std::string unquote(const std::string& value) {
  const auto first = value.find('"'), last = value.rfind('"');
  if (first == std::string::npos || last <= first) return "";
  std::string text = value.substr(first + 1, last - first - 1);
  // Praat doubles a quote inside a string.
  for (auto at = text.find("\"\""); at != std::string::npos; at = text.find("\"\"", at + 1)) text.erase(at, 1);
  return text;
}

}  // namespace

std::vector<std::string> read_textgrid_words(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open TextGrid (" + os_error_text(errno) + ")");
  std::string line;
  bool in_words = false, any_tier = false;
  std::vector<std::string> words;
  while (std::getline(in, line)) {
    const auto key_end = line.find('=');
    if (key_end == std::string::npos) continue;
    std::string key = line.substr(0, key_end);
    key.erase(std::remove_if(key.begin(), key.end(), [](unsigned char c) { return std::isspace(c); }), key.end());
    const std::string value = line.substr(key_end + 1);
    if (key == "name") {
      any_tier = true;
      in_words = unquote(value) == "words";
    } else if (in_words && key == "text") {
      const std::string word = unquote(value);
      if (word.find_first_not_of(" \t") != std::string::npos) words.push_back(word);
    }
  }
  if (!any_tier) throw Error(path + ": not a Praat TextGrid with named tiers (expected a \"words\" tier)");
  return words;
}

ConvertSummary convert_beat2(const std::string& dir, const ConvertOptions& options) {
  const fs::path root(dir);
  if (!fs::is_directory(root)) throw Error(dir + ": not a folder (expected BEAT2's smplxflame_30/ and wave16k/)");
  const fs::path motion_folder = layout_folder(root, "smplxflame_30");
  const fs::path wave_folder = layout_folder(root, "wave16k");
  const fs::path grid_folder = layout_folder(root, "textgrid");
  std::vector<fs::path> npz_files;
  for (const auto& entry : fs::directory_iterator(motion_folder))
    if (entry.is_regular_file() && entry.path().extension() == ".npz") npz_files.push_back(entry.path());
  std::sort(npz_files.begin(), npz_files.end());
  if (npz_files.empty()) throw Error(motion_folder.string() + ": no .npz motion files (BEAT2 keeps them in smplxflame_30/)");

  std::vector<std::string> recordings;
  for (const auto& file : npz_files) recordings.push_back(file.stem().string());
  DatasetWriter writer(options, "beat2", recordings);
  const Skeleton skeleton = Skeleton::smplx_neutral();
  for (const auto& file : npz_files) {
    const std::string stem = file.stem().string();
    writer.begin(file.string());
    writer.attempt(file.string(), [&] {
      // The npz's betas are not used: every clip is on the neutral zero-shape skeleton, as in the
      // official pipeline (DESIGN notes §1.1), so bone lengths agree across the dataset.
      const SmplxMotion motion = read_smplx_npz(file.string());
      const MotionClip clip = model_frame_motion(skeleton, motion.clip, file.string());
      DatasetClip out;
      out.id = stem;
      out.motion = dataset_motion_features(skeleton, clip);
      const fs::path wav = find_sibling(wave_folder, stem, {".wav", ".WAV", ".flac"});
      if (options.audio) {
        if (wav.empty()) {
          writer.note(stem + ": no " + stem + ".wav in " + wave_folder.string() + "; motion only");
        } else {
          out.audio = dataset_audio_features(wav.string(), options);
        }
      }
      const fs::path grid = find_sibling(grid_folder, stem, {".TextGrid", ".textgrid"});
      if (!grid.empty()) {
        const std::vector<std::string> words = read_textgrid_words(grid.string());
        std::ostringstream text;
        for (std::size_t i = 0; i < words.size(); ++i) text << (i ? " " : "") << words[i];
        writer.write_side_file("transcripts/" + dataset_clip_id(stem) + ".txt", text.str() + "\n");
      }
      writer.add(stem, std::move(out));
    });
  }
  return writer.finish();
}

}  // namespace ft
