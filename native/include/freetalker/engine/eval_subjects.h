// The torch-side subjects of evaluation.h: a trained model, and the same network untrained.
//
//   ft::EvalSamplingConfig sampling;  sampling.steps = 50;
//   ft::EvalSubject model = ft::model_subject("model", "assets/models/default.ftm", sampling);
//   ft::EvalSubject untrained = ft::untrained_subject("untrained", "assets/models/default.ftm", sampling);
//
// A model subject samples the requests in batches of at most max_batch, each in the model's full window then cropped (as DoubleTake does), with
// the guided predictor of sampler.h — text through the model's own encoder, speech rows as given, γ per
// item — and de-normalises with the model's stats. Timelines go through generate() (DoubleTake, or
// naive concatenation when handshakes is false). The untrained subject is baseline (a): the model's
// architecture, stats and text encoder with fresh random denoiser weights (seeded), saved to a
// temporary file for generate() and removed when the subject is destroyed.
#pragma once

#include <cstdint>
#include <string>

#include "freetalker/engine/generate.h"
#include "freetalker/eval/evaluation.h"

namespace ft {

struct EvalSamplingConfig {
  int steps = 50;               // respaced steps
  std::string method = "ddpm";  // ddpm | ddim
  double eta = 0.0;             // DDIM's stochasticity in [0, 1] (sampler.h)
  double smoothing = 0.0;       // σ in frames of the Gaussian over the finished motion (sampler.h)
  double speech_smoothing = GenerateConfig{}.speech_smoothing;  // GenerateConfig::speech_smoothing
  double speech_guidance = GenerateConfig{}.speech_guidance;    // GuidedConditions::speech_scale (1 = off)
  int speech_guidance_from = GenerateConfig{}.speech_guidance_from;  // GuidedConditions::speech_from
  int text_guidance_from = GenerateConfig{}.text_guidance_from;  // GuidedConditions::text_from
  bool foot_planting = true;    // GenerateConfig::foot_planting, on sampled clips too
  int max_batch = 8;
  int threads = 0;              // 0 = all cores
  void validate() const;        // throws ft::Error naming the bad field
};

EvalSubject model_subject(const std::string& name, const std::string& model_path, const EvalSamplingConfig& config);
EvalSubject untrained_subject(const std::string& name, const std::string& model_path, const EvalSamplingConfig& config,
                              std::uint64_t seed = 1);

// The model's window (max frames), for EvalConfig::max_frames.
int model_max_frames(const std::string& model_path);

}  // namespace ft
