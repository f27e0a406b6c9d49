// Evaluation of a model on a dataset's held-out split (DESIGN §15): what `freetalker eval` runs.
//
//   ft::EvalConfig config;  config.data_dir = "data/default";          // a converted / synthetic dataset
//   std::vector<ft::EvalSubject> subjects = {
//       ft::model_subject("model", "assets/models/default.ftm", sampling),      // engine (eval_subjects.h)
//       ft::untrained_subject("untrained", "assets/models/default.ftm", sampling),
//       ft::nearest_neighbour_subject(train_split)};                  // torch-free (evaluation_baselines.h)
//   nlohmann::json report = ft::evaluate(config, subjects, progress, &cancel);
//
// For every subject the same held-out items are generated with the same seeds and measured against the
// same ground truth:
//   held_out      test-split clips of each source: text clips from their first caption, speech clips
//                 from their audio (plus their caption when they have one). Smoothness (acceleration and
//                 jerk vs the ground truth), Fréchet distance of kinetic features, diversity, foot skating,
//                 SSIM of feature matrices (text clips), beat consistency (speech clips), text-action
//                 accuracy with the classifier below.
//   phrasings     every action prompted in held-out phrasings (EvalConfig::prompts_file, sentences the
//                 corpus' templates do not write): classifier accuracy, per action.
//   gamma_sweep   speech clips with a text prompt at γ = 0 … 1 (and 2, 4): the classifier's probability of the
//                 prompted action and of "speech" (co-speech gesture), and beat consistency, per γ.
//   seams         a timeline of text segments in held-out phrasings: DoubleTake vs naive concatenation.
// The action classifier (action_classifier.h) is trained on the train split's labelled synthetic clips
// (labels.json next to dataset.json) once per run; its accuracy on the ground-truth test clips is the
// ceiling the subjects are read against. Without labels (a converted real corpus) the accuracy,
// phrasings and γ-sweep stages are skipped and the report's "classifier" is null.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "freetalker/base/constants.h"
#include "freetalker/base/types.h"
#include "freetalker/data/training_dataset.h"
#include "freetalker/eval/seam_metrics.h"
#include "freetalker/timeline/generated_motion.h"
#include "freetalker/timeline/timeline.h"

namespace ft {

// One motion to generate: 20 fps frames, a text prompt ("" = none), speech features (frames × 1133 or
// empty = no speech), γ (paper eq. 2), and a seed.
struct ClipRequest {
  std::string text;
  MatrixF audio;
  double gamma = 1.0;
  int frames = 0;
  std::uint64_t seed = 0;
};

// A thing being evaluated. `sample` returns one de-normalised 659-d feature matrix per request, with
// exactly request.frames rows. `generate_timeline` renders a timeline (20 fps is enough) with or
// without DoubleTake's handshakes; subjects that cannot blend ignore the flag.
struct EvalSubject {
  std::string name;
  std::function<std::vector<Matrix>(const std::vector<ClipRequest>&)> sample;
  std::function<GeneratedMotion(const Timeline&, bool handshakes)> generate_timeline;
};

struct EvalConfig {
  std::string data_dir;
  std::string split = "test";              // the held-out split
  int clips_per_source = 40;               // held-out clips per source (text, speech); 0 = all
  int max_frames = 120;                    // longest generated clip (≤ the models' window)
  int frame_quantum = 20;                  // clip lengths rounded down to this many frames (batching)
  std::string prompts_file;                // held-out phrasings; "" = assets/eval/heldout_prompts.json
  int prompts_per_action = 2;              // phrasings used per action (≤ the file's)
  double text_gamma = kDefaultGamma;       // γ of text-only requests: a segment's default (> 1: guidance over ∅)
  // γ sweep: 0 … 1 is the paper's range (speech only → text fully); 2 and 4 extrapolate past the text
  // branch (classifier-free guidance), which a small model needs to follow a prompt closely.
  std::vector<double> gammas = {0.0, 0.25, 0.5, 0.75, 1.0, 2.0, 4.0};
  std::vector<std::string> sweep_actions = {"walk_forward", "wave_right", "raise_both_hands", "bow"};
  int sweep_clips = 3;                     // speech clips per sweep action
  int seam_segments = 8;
  double seam_seconds = 4.0;
  int classifier_clips_per_class = 120;    // training clips per class (the corpus has many more)
  std::uint64_t seed = 1;
  void validate() const;                   // throws ft::Error naming the bad field
};

struct EvalProgress {
  std::string stage;     // "loading", "classifier", "<subject>: held-out", ...
  double fraction = 0;   // of the whole run
};

// Runs every stage for every subject; the JSON's layout is in docs/EVALUATION.md. Throws ft::Error for a
// bad config or dataset (naming the file), ft::Cancelled when *cancel turns true.
nlohmann::json evaluate(const EvalConfig& config, const std::vector<EvalSubject>& subjects,
                        const std::function<void(const EvalProgress&)>& progress = {},
                        const std::atomic<bool>* cancel = nullptr);
// The same with config.data_dir's train split already loaded (the retrieval baseline holds it too, so
// the split, ~1.8 GB for the default corpus, is read once).
nlohmann::json evaluate(const EvalConfig& config, const TrainingDataset& train, const std::vector<EvalSubject>& subjects,
                        const std::function<void(const EvalProgress&)>& progress = {},
                        const std::atomic<bool>* cancel = nullptr);

// Onset times (seconds) from the onset column of 20 fps audio feature rows.
std::vector<double> onsets_from_audio_features(const MatrixF& audio, double fps = 20.0);

}  // namespace ft
