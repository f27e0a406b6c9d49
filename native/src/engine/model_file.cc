// The .ftm model file (DESIGN §7): an npz archive holding manifest, weights, text encoder and stats.
//
// A model file is untrusted input: everything is checked before it is used, and each failure names
// the file and the member at fault.
#include "freetalker/engine/model_file.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <vector>

#include "freetalker/base/error.h"
#include "freetalker/base/file_checks.h"
#include "freetalker/io/npy.h"

namespace ft {
namespace {

constexpr const char* kFormatName = "freetalker-model";
const std::string kWeightPrefix = "weights/";
const std::string kTextEncoderPrefix = "text_encoder/";

[[noreturn]] void fail(const std::string& path, const std::string& why) { throw Error(path + ": " + why); }

bool starts_with(const std::string& text, const std::string& prefix) {
  return text.compare(0, prefix.size(), prefix) == 0;
}

std::vector<std::size_t> shape_of(const torch::Tensor& tensor) {
  return std::vector<std::size_t>(tensor.sizes().begin(), tensor.sizes().end());
}

std::string with_thousands(int64_t value) {
  std::string digits = std::to_string(value), out;
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return out;
}

std::string number_text(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

NpyArray to_npy(const torch::Tensor& tensor) {
  const torch::Tensor values = tensor.detach().to(torch::kCPU, torch::kFloat).contiguous();
  const float* data = values.data_ptr<float>();
  return NpyArray::from_values(shape_of(values), std::vector<double>(data, data + values.numel()), NpyDType::f32);
}

torch::Tensor to_tensor(const NpyArray& array) {
  std::vector<float> values(array.values.begin(), array.values.end());
  std::vector<int64_t> sizes(array.shape.begin(), array.shape.end());
  return torch::from_blob(values.data(), sizes, torch::kFloat).clone();
}

// Every tensor the engine computes with must be finite float data; `what` labels the message.
void require_float_finite(const std::string& path, const std::string& what, const NpyArray& array) {
  if (array.dtype != NpyDType::f32 && array.dtype != NpyDType::f64)
    fail(path, what + " is " + (array.is_text() ? std::string("text") : "not float data") + ", expected float32");
  for (std::size_t i = 0; i < array.values.size(); ++i)
    if (!std::isfinite(array.values[i]))
      fail(path, what + " holds " + (std::isnan(array.values[i]) ? "NaN" : "Inf") + " (first at flat index " +
                     std::to_string(i) + ")");
}

void require_stats(const std::string& path, const std::string& what, const NpyArray& array, int motion_dim,
                   bool positive) {
  require_float_finite(path, what, array);
  if (array.shape != std::vector<std::size_t>{static_cast<std::size_t>(motion_dim)})
    fail(path, what + " has shape " + describe_shape(array.shape) + ", expected " + std::to_string(motion_dim) +
                   " (the config's motion_dim)");
  if (positive)
    for (std::size_t i = 0; i < array.values.size(); ++i)
      if (!(array.values[i] > 0))
        fail(path, what + "[" + std::to_string(i) + "] = " + number_text(array.values[i]) + " is not positive");
}

std::vector<std::uint8_t> read_bytes(const std::string& path) {
  require_readable_file(path, "model file");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open model file (" + os_error_text(errno) + ")");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) fail(path, "cannot read model file (" + os_error_text(errno) + ")");
  return bytes;
}

// Tells "some other file" apart from "a zip that is damaged": a zip starts with a local header
// (or, when empty, the end-of-directory record).
bool looks_like_zip(const std::vector<std::uint8_t>& bytes) {
  if (bytes.size() < 4 || bytes[0] != 'P' || bytes[1] != 'K') return false;
  return (bytes[2] == 3 && bytes[3] == 4) || (bytes[2] == 5 && bytes[3] == 6);
}

NpzFile read_archive(const std::string& path) {
  const std::vector<std::uint8_t> bytes = read_bytes(path);
  if (!looks_like_zip(bytes)) fail(path, "not a FreeTalker model file (not an npz archive)");
  try {
    return parse_npz(bytes.data(), bytes.size(), path);
  } catch (const Error& e) {
    std::string detail = e.what();
    if (starts_with(detail, path + ": ")) detail.erase(0, path.size() + 2);
    fail(path, "damaged or truncated model file (" + detail + ")");
  }
}

// A manifest value in a message: a short scalar as written, anything else by its type (never a whole dump).
std::string brief(const nlohmann::json& value) {
  if (value.is_structured()) return std::string("a JSON ") + value.type_name();
  const std::string text = value.dump();
  return text.size() <= 40 ? text : "a " + std::to_string(text.size()) + "-character " + value.type_name();
}

nlohmann::json read_manifest(const std::string& path, const NpzFile& archive) {
  const auto found = archive.find("manifest");
  if (found == archive.end()) fail(path, "not a FreeTalker model file (no 'manifest' member)");
  if (!found->second.is_text()) fail(path, "manifest is not text");
  // nlohmann parses without recursion, but copying and dumping a value recurse once per level, and the
  // card, training and text-encoder objects are copied into the bundle and dumped again on save: a
  // value nested 30,000 deep overflowed the stack. Real manifests nest a few levels.
  constexpr int kMaxDepth = 64;
  bool too_deep = false;
  nlohmann::json manifest;
  try {
    manifest = nlohmann::json::parse(found->second.text, [&](int depth, nlohmann::json::parse_event_t, nlohmann::json&) {
      too_deep = too_deep || depth > kMaxDepth;
      return !too_deep;  // keep nothing once too deep, so no deep value is ever built
    });
  } catch (const nlohmann::json::exception& e) {
    fail(path, std::string("manifest is not valid JSON (") + e.what() + ")");
  }
  if (too_deep) fail(path, "manifest nests values deeper than " + std::to_string(kMaxDepth) + " levels");
  if (!manifest.is_object()) fail(path, "manifest is not a JSON object");
  const auto format = manifest.find("format");
  if (format == manifest.end() || !format->is_string() || format->get<std::string>() != kFormatName)
    fail(path, std::string("not a FreeTalker model file (manifest format is ") +
                   (format == manifest.end() ? "missing" : brief(*format)) + ", expected \"" + kFormatName + "\")");
  const auto version = manifest.find("version");
  if (version == manifest.end() || !version->is_number_integer() || version->get<int64_t>() < 1)
    fail(path, "manifest has no valid 'version' (a positive integer)");
  if (version->get<int64_t>() > kModelFormatVersion)
    fail(path, "made by a newer FreeTalker (format " + std::to_string(version->get<int64_t>()) +
                   "; this build reads up to " + std::to_string(kModelFormatVersion) + ")");
  for (const char* key : {"card", "text_encoder", "training", "audio"})
    if (manifest.contains(key) && !manifest[key].is_object())
      fail(path, std::string("manifest '") + key + "' must be a JSON object");
  if (!manifest.contains("config")) fail(path, "manifest has no 'config'");
  return manifest;
}

// Copies the file's weights into `net`, which was built from the file's config: every tensor the
// network has must be present with its exact shape, and the file may hold nothing else.
void load_weights(const std::string& path, const std::map<std::string, const NpyArray*>& weights, Denoiser& net) {
  torch::NoGradGuard no_grad;
  std::set<std::string> expected;
  auto load_one = [&](const std::string& name, torch::Tensor& target) {
    if (!target.defined()) return;  // libtorch registers unused optional tensors as undefined
    expected.insert(name);
    const auto found = weights.find(name);
    if (found == weights.end()) fail(path, "weight '" + name + "' missing");
    const NpyArray& array = *found->second;
    if (array.shape != shape_of(target))
      fail(path, "weight '" + name + "' has shape " + describe_shape(array.shape) + ", the config needs " +
                     describe_shape(shape_of(target)));
    require_float_finite(path, "weight '" + name + "'", array);
    target.copy_(to_tensor(array));
  };
  for (auto& item : net->named_parameters()) load_one(item.key(), item.value());
  for (auto& item : net->named_buffers()) load_one(item.key(), item.value());
  for (const auto& [name, array] : weights)
    if (!expected.count(name))
      fail(path, "unexpected weight '" + name + "' (this config's denoiser has no such tensor)");
}

}  // namespace

ModelBundle ModelBundle::create(const DenoiserConfig& config, std::uint64_t seed) {
  config.validate();
  torch::manual_seed(seed);
  ModelBundle model;
  model.config = config;
  model.denoiser = Denoiser(config);
  model.mean = torch::zeros({config.motion_dim}, torch::kFloat);
  model.std = torch::ones({config.motion_dim}, torch::kFloat);
  return model;
}

void ModelBundle::reshape(const DenoiserConfig& new_config) {
  new_config.validate();
  Denoiser rebuilt(new_config);
  {
    torch::NoGradGuard no_grad;
    const auto copy_shared = [](const torch::OrderedDict<std::string, torch::Tensor>& from,
                                torch::OrderedDict<std::string, torch::Tensor> to) {
      for (auto& item : to)
        if (const torch::Tensor* old = from.find(item.key())) item.value().copy_(*old);
    };
    copy_shared(denoiser->named_parameters(), rebuilt->named_parameters());
    copy_shared(denoiser->named_buffers(), rebuilt->named_buffers());
  }
  rebuilt->to(denoiser->parameters().front().device());
  rebuilt->train(denoiser->is_training());
  config = new_config;
  denoiser = rebuilt;
}

void ModelBundle::set_text_gain(double gain) {
  DenoiserConfig regained = config;
  regained.text_gain = gain;
  regained.validate();
  {
    torch::NoGradGuard no_grad;
    denoiser->named_parameters()["text_in.weight"].mul_(config.text_gain / gain);
  }
  reshape(regained);
}

void ModelBundle::set_output_skip(double gain) {
  if (!(gain > 0)) throw Error("set_output_skip: the gain must be > 0, got " + std::to_string(gain));
  DenoiserConfig regained = config;
  regained.output_skip = gain;
  regained.validate();
  if (config.output_skip > 0) {
    torch::NoGradGuard no_grad;
    auto parameters = denoiser->named_parameters();
    for (const char* name : {"skip.weight", "skip.bias"}) parameters[name].mul_(config.output_skip / gain);
  }
  reshape(regained);
}

ModelBundle load_model(const std::string& path) {
  const NpzFile archive = read_archive(path);
  const nlohmann::json manifest = read_manifest(path, archive);

  ModelBundle model;
  model.format_version = manifest["version"].get<int>();
  try {
    model.config = DenoiserConfig::from_json(manifest["config"]);
    model.config.validate();
  } catch (const Error& e) {
    fail(path, e.what());
  }
  model.card = manifest.value("card", nlohmann::json::object());
  model.text_encoder = manifest.value("text_encoder", nlohmann::json::object());
  model.training = manifest.value("training", nlohmann::json::object());
  if (manifest.contains("audio")) {
    try {
      model.audio = AudioFeatureConfig::from_json(manifest["audio"]);
    } catch (const Error& e) {
      fail(path, std::string("manifest 'audio': ") + e.what());
    }
  }

  std::map<std::string, const NpyArray*> weights;
  int64_t weight_values = 0;
  for (const auto& [key, array] : archive) {
    if (starts_with(key, kWeightPrefix)) {
      weights.emplace(key.substr(kWeightPrefix.size()), &array);
      weight_values += static_cast<int64_t>(array.values.size());
    } else if (starts_with(key, kTextEncoderPrefix)) {
      require_float_finite(path, "text encoder tensor '" + key.substr(kTextEncoderPrefix.size()) + "'", array);
      model.text_encoder_tensors.emplace(key.substr(kTextEncoderPrefix.size()), to_tensor(array));
    } else if (key != "manifest" && key != "stats/mean" && key != "stats/std") {
      fail(path, "unexpected member '" + key + "'");
    }
  }
  // The file's size bounds the weights it holds; refuse a config that would make the constructor
  // allocate far more than that before a single shape could be compared. The slack of 2× lets a file
  // that lacks a few tensors reach the exact per-weight messages below.
  const int64_t needed = model.config.parameter_count();
  if (needed > 2 * weight_values)
    fail(path, "the config needs " + with_thousands(needed) + " parameters but the file holds only " +
                   with_thousands(weight_values) + " weight values (weights missing, or the config is wrong)");
  // The constructor also fills its sinusoidal positions buffer (DenoiserImpl: max(max_frames + 1,
  // diffusion_steps) rows × latent_dim), which the parameter count leaves out: without this bound a
  // small file saying "diffusion_steps": 1048576 made it allocate and compute gigabytes.
  const int64_t rows = std::max<int64_t>(model.config.max_frames + 1, model.config.diffusion_steps);
  if (rows * model.config.latent_dim > 2 * weight_values)
    fail(path, "the config's positions table (" + with_thousands(rows) + " rows from max_frames and diffusion_steps, × " +
                   std::to_string(model.config.latent_dim) + ") is larger than the file's " + with_thousands(weight_values) +
                   " weight values (weights missing, or the config is wrong)");

  const auto mean = archive.find("stats/mean"), std = archive.find("stats/std");
  if (mean == archive.end()) fail(path, "stats/mean missing");
  if (std == archive.end()) fail(path, "stats/std missing");
  require_stats(path, "stats/mean", mean->second, model.config.motion_dim, false);
  require_stats(path, "stats/std", std->second, model.config.motion_dim, true);
  model.mean = to_tensor(mean->second);
  model.std = to_tensor(std->second);

  model.denoiser = Denoiser(model.config);
  load_weights(path, weights, model.denoiser);
  model.denoiser->eval();
  return model;
}

void save_model(const std::string& path, const ModelBundle& model) {
  if (!model.denoiser) fail(path, "cannot save: the model has no denoiser");
  if (model.config.to_json() != model.denoiser->config().to_json())
    fail(path, "cannot save: the bundle's config does not match its denoiser's");
  // Refuse what load_model would refuse, so a saved file is always loadable.
  const int motion_dim = model.config.motion_dim;
  NpzFile members;
  auto add = [&](const std::string& key, const torch::Tensor& tensor) {
    if (!tensor.defined()) fail(path, "cannot save: " + key + " is undefined");
    members[key] = to_npy(tensor);
    require_float_finite(path, "cannot save: " + key, members[key]);
  };
  add("stats/mean", model.mean);
  add("stats/std", model.std);
  require_stats(path, "cannot save: stats/mean", members["stats/mean"], motion_dim, false);
  require_stats(path, "cannot save: stats/std", members["stats/std"], motion_dim, true);
  for (const auto& item : model.denoiser->named_parameters())
    if (item.value().defined()) add(kWeightPrefix + item.key(), item.value());
  for (const auto& item : model.denoiser->named_buffers())
    if (item.value().defined()) add(kWeightPrefix + item.key(), item.value());
  for (const auto& [name, tensor] : model.text_encoder_tensors) add(kTextEncoderPrefix + name, tensor);

  const nlohmann::json manifest = {{"format", kFormatName},        {"version", kModelFormatVersion},
                                   {"config", model.config.to_json()}, {"card", model.card},
                                   {"text_encoder", model.text_encoder}, {"training", model.training},
                                   {"audio", model.audio.to_json()}};
  members["manifest"] = NpyArray::from_string(manifest.dump());
  write_npz(path, members);
}

namespace {

std::string human_size(std::uintmax_t bytes) {
  char text[64];
  if (bytes >= (1u << 20)) std::snprintf(text, sizeof text, "%.2f MiB", bytes / 1048576.0);
  else std::snprintf(text, sizeof text, "%.1f KiB", bytes / 1024.0);
  return text;
}

std::string range_text(const torch::Tensor& values) {
  char text[96];
  std::snprintf(text, sizeof text, "min %.4g, max %.4g, mean %.4g", values.min().item<double>(),
                values.max().item<double>(), values.mean().item<double>());
  return text;
}

// One line per key; arrays and objects (loss histories, vocabularies) are summarised, not dumped.
void describe_object(std::ostringstream& out, const nlohmann::json& object, const std::string& shown_already) {
  for (const auto& [key, value] : object.items()) {
    if (key == shown_already) continue;
    out << "    " << key << ": ";
    if (value.is_array()) out << "[" << value.size() << " entries]";
    else if (value.is_object()) out << "{" << value.size() << " keys}";
    else out << value.dump();
    out << "\n";
  }
}

}  // namespace

std::string describe_model(const std::string& path) {
  const ModelBundle model = load_model(path);
  std::ostringstream out;
  const std::uintmax_t size = std::filesystem::file_size(path);
  out << path << ": FreeTalker model file, format " << model.format_version << "\n";
  out << "  file size: " << human_size(size) << " (" << with_thousands(static_cast<int64_t>(size)) << " bytes)\n";
  out << "  denoiser: " << with_thousands(model.denoiser->parameter_count()) << " parameters\n";
  out << "  config:\n";
  const nlohmann::json config = model.config.to_json();  // named: items() would outlive a temporary
  for (const auto& [key, value] : config.items()) out << "    " << key << ": " << value.dump() << "\n";

  out << "  normalisation stats (" << model.config.motion_dim << " dims):\n";
  const bool identity = model.mean.eq(0).all().item<bool>() && model.std.eq(1).all().item<bool>();
  if (identity) {
    out << "    identity (mean 0, std 1): not fitted to any data\n";
  } else {
    const int64_t floored = model.std.le(1.0001e-3).sum().item<int64_t>();
    out << "    mean: " << range_text(model.mean) << "\n";
    out << "    std:  " << range_text(model.std) << " (" << floored << " dims at the 1e-3 floor)\n";
  }

  int64_t text_values = 0;
  for (const auto& [name, tensor] : model.text_encoder_tensors) text_values += tensor.numel();
  out << "  text encoder: " << model.text_encoder.value("type", std::string("none")) << ", "
      << model.text_encoder_tensors.size() << " tensors (" << with_thousands(text_values) << " values)\n";
  describe_object(out, model.text_encoder, "type");

  out << "  audio features: " << model.config.audio_dim << " per frame, hop " << model.audio.hop << " at "
      << model.audio.sample_rate << " Hz, WavLM "
      << (model.audio.wavlm_module.empty() ? std::string("none (slots zero)") : model.audio.wavlm_module) << ", "
      << (model.audio.normalization == "span" ? "standardised per span (the voice's level and colour removed)"
                                              : "as computed (not standardised)")
      << "\n";

  out << "  training: ";
  if (model.training.contains("step")) out << "step " << model.training["step"].dump() << "\n";
  else out << "no training recorded\n";
  describe_object(out, model.training, "step");

  out << "  model card:\n";
  std::istringstream card(model.card.dump(2));
  for (std::string line; std::getline(card, line);) out << "    " << line << "\n";
  return out.str();
}

}  // namespace ft
