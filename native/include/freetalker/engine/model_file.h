// The model file (.ftm, DESIGN §7): ONE file with format version, config, weights, normalisation
// statistics, text-encoder state and a model card. It is an npz archive, so numpy can inspect it:
//   manifest           unicode JSON: {"format": "freetalker-model", "version": 1, "config": {...},
//                      "card": {...}, "text_encoder": {...}, "training": {...},
//                      "audio": {...AudioFeatureConfig: how speech features are computed for this model...}}
//   weights/<name>     float32 parameters and buffers of the denoiser, by state-dict name
//   text_encoder/<name> float32 tensors of the text encoder (issue 4), if any
//   stats/mean, stats/std   659 floats each (std floored at 1e-3)
//
//   ft::ModelBundle m = ft::load_model("assets/models/tiny-random.ftm");   // validates everything
//   torch::Tensor x0 = m.denoiser->forward(...);
//   ft::save_model("out.ftm", m);                                         // atomic write
//   std::string text = ft::describe_model("out.ftm");                     // what `freetalker info` prints
#pragma once

#include <torch/torch.h>

#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "freetalker/conditions/audio_features.h"
#include "freetalker/engine/denoiser.h"

namespace ft {

constexpr int kModelFormatVersion = 1;

struct ModelBundle {
  DenoiserConfig config;
  Denoiser denoiser{nullptr};
  torch::Tensor mean, std;                          // [motion_dim] float32
  nlohmann::json card = nlohmann::json::object();   // data, steps, licence, metrics
  nlohmann::json text_encoder = nlohmann::json::object();
  std::map<std::string, torch::Tensor> text_encoder_tensors;
  nlohmann::json training = nlohmann::json::object();  // step, loss history, optimiser settings
  AudioFeatureConfig audio;  // the speech features it was trained on (a relative wavlm_module is next to the file)
  int format_version = kModelFormatVersion;  // as read from the file; save_model always writes the current one

  static ModelBundle create(const DenoiserConfig& config, std::uint64_t seed);  // fresh random weights, unit stats
  // The denoiser rebuilt for `config` (validated), keeping every tensor the two configs share: a grown
  // path starts as its constructor leaves it (zero), a changed noise_shift keeps every weight. Same
  // device and training mode as before.
  void reshape(const DenoiserConfig& config);
  // The same network reading text × `gain` (DenoiserConfig::text_gain): token 0's text weights are
  // divided by the change, so every output stays as it was (to float rounding) and only how fast
  // training moves text changes.
  void set_text_gain(double gain);
  // The same network with the output skip at gain `gain` (DenoiserConfig::output_skip, > 0): a model
  // without the skip gets it at zero, one with another gain has it divided by the change, so every
  // output stays as it was (to float rounding).
  void set_output_skip(double gain);
};
// Modes: create() leaves the denoiser in training mode (it is made to be trained); load_model() returns it
// in eval mode (dropout off), ready for sampling. Call ->train() / ->eval() to switch.

ModelBundle load_model(const std::string& path);  // throws ft::Error naming the file and the problem
void save_model(const std::string& path, const ModelBundle& model);
std::string describe_model(const std::string& path);

}  // namespace ft
