// Training the denoiser (DESIGN §10): `freetalker train` and the Python binding call train().
//
//   ft::TrainerConfig cfg;  cfg.dataset = "data/beat2";  cfg.model = "out.ftm";  cfg.steps = 20000;
//   ft::TrainingReport r = ft::train(cfg, [](const ft::TrainingProgress& p) { ... }, &cancel_flag);
//
// Resumes when cfg.model exists (weights, step, optimiser-free AdamW restart), checkpoints into the
// same file every `checkpoint_every` steps and when cancelled (Ctrl-C saves), CPU or CUDA.
// A new model takes its feature sizes (motion/audio/text dims) from the dataset and its network shape
// from cfg.denoiser, and stores the dataset's mean/std; a resumed one must match the dataset's dims.
// A distilled student (distill_from) records its teacher and step grid in card.distillation.
// model.training records step, losses (one per log interval) and loss_steps (the step each was logged
// at: a run ending off a multiple of log_every logs its last, shorter interval too), log_every, the
// config, wall_seconds and the device. Same config + dataset + thread count on the CPU → identical weights.
//
// Text (DESIGN §6): `text_encoder` = builtin trains the builtin encoder jointly from the clips' captions
// (its vocabulary is built from the training split's captions when the model is created); precomputed
// uses the dataset's text rows (e.g. CLIP features — give clip_tower/clip_bpe so the model file can encode
// prompts the same way at generation time); none ignores text; auto = precomputed when the training split
// has text rows, else builtin when it has captions, else none. minilm reads the captions with the
// pretrained all-MiniLM-L6-v2 (installed by ./setup.sh) and clip with the CLIP tower given as
// clip_tower/clip_bpe: both frozen, each distinct caption embedded once and cached beside the dataset
// (train/caption_embeddings.h); the model's text_dim is then the encoder's (384 for minilm). A resumed
// model keeps its encoder. The model file lists the training split's distinct captions
// (training.captions) so `freetalker text` can show the nearest ones to a prompt.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "freetalker/engine/denoiser.h"
#include "freetalker/engine/text_encoder.h"

namespace ft {

enum class TrainingLoss { huber, mse };

struct TrainerConfig {
  std::string dataset;            // dataset directory (training_dataset.h)
  std::string model;              // .ftm to create or resume, and to checkpoint into
  DenoiserConfig denoiser;        // used when creating a new model
  int steps = 1000;               // total optimisation steps (resume continues to this count)
  int batch = 64;
  int window = 180;               // frames per training window (≤ max_frames; 0 = the model's max_frames)
  double learning_rate = 2e-4;
  double weight_decay = 0.0;
  double text_drop = 0.1;         // paper: text masked to ∅ with p = 0.1
  TrainingLoss loss = TrainingLoss::huber;  // Huber δ = 1 (paper) or MSE (official code)
  int checkpoint_every = 500;     // 0 = only at the end and on cancel
  int log_every = 50;
  std::uint64_t seed = 10;
  std::string device = "auto";    // auto | cpu | cuda
  int threads = 0;                // 0 = all cores
  std::string text_encoder = "auto";       // auto | builtin | minilm | clip | precomputed | none
  // A new model's normalisation: "windows" weights each row by how often training windows see it
  // (TrainingDataset::compute_window_stats; the default), "rows" takes the dataset's stats/ as stored.
  std::string stats = "windows";
  // A new model's view of the speech features (AudioFeatureConfig::normalization): "span" standardises
  // each training window's spectral and prosody columns (the default), "none" feeds them as computed.
  std::string speech_normalization = "span";
  // The noise schedule's SNR shift (DenoiserConfig::noise_shift). 0: a new model takes
  // denoiser.noise_shift, a resumed one keeps its own. > 0: a new model gets this one, and a resumed
  // model is retuned to it — same weights, trained on from here at the new noise levels (the change is
  // kept in its training record as "schedule_changes").
  double noise_shift = 0.0;
  // Token 0's text gain (DenoiserConfig::text_gain). 0: a new model takes denoiser.text_gain, a resumed
  // one keeps its own. > 0: a new model gets this one, and a resumed model is regrown to it — the same
  // function (ModelBundle::set_text_gain), trained on from here with text at the new pace (kept in its
  // training record as "text_gain_changes").
  double text_gain = 0.0;
  // The output skip's gain (DenoiserConfig::output_skip). 0: a new model takes denoiser.output_skip, a
  // resumed one keeps its own. > 0: a new model gets it, and a resumed model is regrown to it as the
  // same function — a model without the skip gets it at zero, one with another gain has it divided by
  // the change (kept in its training record as "output_skip_changes").
  double output_skip = 0.0;
  BuiltinTextEncoderConfig builtin_text;   // for a new builtin encoder
  std::string clip_tower, clip_bpe;        // clip, or precomputed CLIP features: the tower + BPE that made them
  // Few-step distillation (issue 20): when set, `model` is a student that starts as a copy of this
  // teacher (.ftm) and learns to take in one DDIM step what the teacher takes in `distill_substeps`, on
  // the grid of `distill_steps` DDIM steps (`generate --steps N --method ddim`). The loss is then the
  // distillation MSE, whatever `loss` says; the text encoder must be frozen (minilm, clip, precomputed)
  // or none. Run it again on a student to go further, or make a student of a student (progressive).
  std::string distill_from;
  int distill_steps = 10;
  int distill_substeps = 2;
  // > 0: guidance-aware distillation (train/distillation.h): the student gets a γ input and learns the
  // teacher's guided walk for γ ~ U[0, distill_guidance]; it then runs one branch per item at sampling
  // (guidance.h). 0: per-branch distillation. A guided student resumes only with its own value.
  double distill_guidance = 0.0;
  void validate() const;
};

struct TrainingProgress {
  int step = 0, total = 0;
  double loss = 0, steps_per_second = 0, eta_seconds = 0;
  bool checkpoint = false;
  // One event before the first step: `step` is where the run starts (> 0 when resuming); the fields
  // below are filled in it only.
  bool starting = false;
  std::string device;
  int clips = 0;
  double dataset_minutes = 0;
  std::string text_encoder;  // builtin | minilm | precomputed | clip | none
  std::string text_note;     // frozen encoders: how many caption embeddings were cached / computed, and where
};

struct TrainingReport {
  int steps_done = 0;
  bool cancelled = false;
  std::vector<double> losses;     // one per log interval, the whole history of the model file
  int start_step = 0;             // the step this run started from (the stored one when resuming)
  std::string device;
};

TrainingReport train(const TrainerConfig& config, const std::function<void(const TrainingProgress&)>& progress = {},
                     const std::atomic<bool>* cancel = nullptr);

}  // namespace ft
