// The synthetic training corpus (DESIGN §12): choreographer clips written in the training-dataset format
// (training_dataset.h) — what `freetalker synth` runs.
//
//   ft::SynthConfig cfg;
//   cfg.out = "data/synthetic";  cfg.clips = 5000;  cfg.seed = 1;
//   cfg.speech_fraction = 0.5;                     // half the clips: espeak-ng speech + beat gestures
//   ft::SynthReport r = ft::synthesize_dataset(cfg, [](int done, int total) { ... });
//   ft::TrainingDataset::load("data/synthetic");   // accepts it
//
// Output folder:
//   dataset.json, stats/, motion/<id>.npy (T−1 × 659), audio/<id>.npy (T−1 × 1133, speech clips)
//   labels.json     per clip: id, source, split, action, actions, params (the drawn variation; speech
//                   clips also voice, rate, pitch and sentence) — for the action classifier
//   positions/<id>.npy  T × 165 world joint positions (only with write_positions; contact sheets)
// Clip i (its action, seed, split, speech or not) depends only on (seed, i): the same whatever the thread
// count or the number of clips. Text clips cycle through the action list (clip i → actions[i mod K]).
//
// Speech clips are spoken by espeak-ng (espeak_speech.h) from a transcript file's sentences (BEAT's
// beat_transcripts_words.txt) or a small built-in list.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "freetalker/choreo/choreographer.h"

namespace ft {

struct SynthConfig {
  std::string out;                   // dataset folder (created)
  int clips = 1000;
  std::uint64_t seed = 1;
  double speech_fraction = 0.0;      // share of speech clips, [0, 1]
  std::vector<std::string> actions;  // text-clip vocabulary; empty = every stage action
  int threads = 0;                   // 0 = all hardware threads
  bool write_positions = false;
  std::string sentences_file;        // speech text; empty = the built-in sentences
  std::vector<std::string> voices;   // espeak-ng voices; empty = a built-in English mix
  // Speech clips heard through a random RecordingChain (gain, noise floor, band limits); the gestures
  // still follow the clean speech's onsets and energy.
  bool recording_chains = false;
  double val_fraction = 0.1, test_fraction = 0.1;
  ChoreoOptions choreo;
  SpeechGestureOptions speech;
  void validate() const;             // throws ft::Error naming the field
};

struct SynthReport {
  int text_clips = 0, speech_clips = 0;
  double motion_seconds = 0;         // total motion in the corpus
  double wall_seconds = 0;
};

// progress(done, total) after each clip (from worker threads, serialised); *cancel → ft::Cancelled.
using SynthProgress = std::function<void(int done, int total)>;
SynthReport synthesize_dataset(const SynthConfig& config, const SynthProgress& progress = {},
                               const std::atomic<bool>* cancel = nullptr);

}  // namespace ft
