// libFuzzer target for the .ftm model loader (load_model): any file must give a validated ModelBundle or
// an ft::Error, never a crash, hang, huge allocation, escaping torch/nlohmann/std exception or
// sanitizer report. A model that loads must also save and load again (save_model refuses only what
// load_model refuses) and describe itself.
//
//   build-fuzz/fuzz/fuzz_model_file -max_len=65536 -timeout=10 corpus/ tests/fuzz_corpus/model_file/
//
// A .ftm is a zip whose members carry CRCs, so flipping bytes of a real file rarely gets past libzip
// (fuzz_npy covers that layer). An input is therefore mostly a recipe for a file:
// - bytes starting with a zip signature ("PK\3\4", "PK\5\6") are the .ftm itself;
// - anything else is the manifest JSON text, optionally followed by a line "=====" and member edits, one
//   per line, applied to the members of a small model generated at start-up (weights, stats):
//     drop KEY | nan KEY | inf KEY | zero KEY | shape KEY D0 D1 … | dtype KEY f64|i32 | text KEY WORDS… |
//     copy KEY NEWKEY
//   (unknown edits and keys are skipped). The seeds' manifests describe that small model.
// The file is written to /dev/shm and loaded from there, since load_model reads only from a path.
// FT_FUZZ_MODEL_SEEDS=DIR writes the generated model (DIR/base.ftm) and its manifest (DIR/manifest.json),
// from which tests/fuzz_corpus/model_file/ was made.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "freetalker/base/error.h"
#include "freetalker/engine/model_file.h"
#include "freetalker/io/npy.h"
#include "two_files.h"

namespace {

namespace fs = std::filesystem;

struct State {
  fs::path dir;           // scratch folder in /dev/shm
  ft::NpzFile base;       // members of the generated model, manifest included
};

State& state() {
  static State s;
  return s;
}

void remove_scratch() {
  std::error_code ignored;
  fs::remove_all(state().dir, ignored);
}

// Small enough that a load takes milliseconds; every kind of tensor the denoiser has is present.
ft::DenoiserConfig base_config() {
  ft::DenoiserConfig c;
  c.motion_dim = 6;
  c.audio_dim = 5;
  c.text_dim = 4;
  c.latent_dim = 8;
  c.layers = 1;
  c.heads = 2;
  c.ff_dim = 8;
  c.max_frames = 8;
  c.diffusion_steps = 10;
  return c;
}

std::vector<std::string> words_of(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

// `shape KEY D0 D1 …`: zeros of that shape, refused (skipped) beyond 1 Mi values so the fuzzer itself
// stays small; the loader must cope with any shape a file can declare.
void reshape(ft::NpyArray& array, const std::vector<std::string>& w) {
  std::vector<std::size_t> shape;
  double count = 1;
  for (std::size_t k = 2; k < w.size() && k < 8; ++k) {
    char* end = nullptr;
    const unsigned long d = std::strtoul(w[k].c_str(), &end, 10);
    if (*end != '\0' || d > (1u << 20)) return;
    shape.push_back(d);
    count *= static_cast<double>(d);
  }
  if (count > (1 << 20)) return;
  array = ft::NpyArray::from_values(shape, std::vector<double>(static_cast<std::size_t>(count), 0.0), ft::NpyDType::f32);
}

// Integer dtypes get integral values in range, so serialize_npy never sees a value it cannot store.
void retype(ft::NpyArray& array, const std::string& dtype) {
  if (array.is_text()) return;
  if (dtype == "f64") array.dtype = ft::NpyDType::f64;
  if (dtype != "i32") return;
  array.dtype = ft::NpyDType::i32;
  for (double& v : array.values) v = std::isfinite(v) ? std::clamp(std::round(v), -1e9, 1e9) : 0.0;
}

void apply_edit(ft::NpzFile& members, const std::string& line) {
  const std::vector<std::string> w = words_of(line);
  if (w.size() < 2 || !members.count(w[1])) return;
  ft::NpyArray& array = members[w[1]];
  const std::string& op = w[0];
  if (op == "drop") members.erase(w[1]);
  else if ((op == "nan" || op == "inf") && !array.values.empty() && !array.is_text())
    array.values[0] = op == "nan" ? std::numeric_limits<double>::quiet_NaN() : std::numeric_limits<double>::infinity();
  else if (op == "zero") std::fill(array.values.begin(), array.values.end(), 0.0);
  else if (op == "shape") reshape(array, w);
  else if (op == "dtype" && w.size() == 3) retype(array, w[2]);
  else if (op == "text") array = ft::NpyArray::from_string(line.substr(line.find(w[1], line.find(op) + op.size()) + w[1].size()));
  else if (op == "copy" && w.size() == 3) members[w[2]] = members[w[1]];
}

// The file the input describes, written to `path`; false when the recipe cannot be written (e.g. a
// manifest that is not UTF-8 cannot be a unicode npy member): nothing to load then.
bool write_input(const std::uint8_t* data, std::size_t size, const std::string& path) {
  if (size >= 4 && data[0] == 'P' && data[1] == 'K' && ((data[2] == 3 && data[3] == 4) || (data[2] == 5 && data[3] == 6))) {
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    return true;
  }
  const auto [manifest, edits] = ft_fuzz::two_files(data, size);
  try {
    ft::NpzFile members = state().base;
    members["manifest"] = ft::NpyArray::from_string(manifest);
    if (edits != manifest) {
      std::istringstream lines(edits);
      for (std::string line; std::getline(lines, line);) apply_edit(members, line);
    }
    ft::write_npz(path, members, /*compress=*/false);
  } catch (const ft::Error&) {
    return false;
  }
  return true;
}

// What load_model promises about a bundle it returns.
void check_bundle(const ft::ModelBundle& m) {
  m.config.validate();
  if (!m.denoiser || m.denoiser->is_training()) std::abort();
  if (m.denoiser->parameter_count() != m.config.parameter_count()) std::abort();
  if (m.mean.numel() != m.config.motion_dim || m.std.numel() != m.config.motion_dim) std::abort();
  if (!m.mean.isfinite().all().item<bool>() || !(m.std > 0).all().item<bool>()) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  at::set_num_threads(1);  // one process on one core: no OpenMP pool spinning beside it
  State& s = state();
  s.dir = fs::path("/dev/shm") / ("ft-fuzz-model-" + std::to_string(getpid()));
  fs::create_directories(s.dir);
  std::atexit(remove_scratch);
  const std::string base = (s.dir / "base.ftm").string();
  ft::save_model(base, ft::ModelBundle::create(base_config(), 1));
  s.base = ft::read_npz(base);
  if (const char* seeds = std::getenv("FT_FUZZ_MODEL_SEEDS")) {
    fs::create_directories(seeds);
    fs::copy_file(base, fs::path(seeds) / "base.ftm", fs::copy_options::overwrite_existing);
    std::ofstream(fs::path(seeds) / "manifest.json") << s.base.at("manifest").text;
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = (state().dir / "input.ftm").string();
  if (!write_input(data, size, path)) return 0;
  ft::ModelBundle model;
  try {
    model = ft::load_model(path);
  } catch (const ft::Error&) {
    return 0;  // rejected with a message: fine
  }
  check_bundle(model);
  // Loaded means valid: saving cannot refuse it, and the saved file loads and describes (any exception aborts).
  const std::string again = (state().dir / "again.ftm").string();
  ft::save_model(again, model);
  ft::describe_model(again);
  return 0;
}
