// The synthetic training corpus (SPEC §12): choreographer clips written in the training-dataset format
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
// Speech: ft::speak() runs `espeak-ng --stdout -v VOICE -s RATE -p PITCH TEXT` and decodes its WAV to
// 16 kHz; sentences come from a transcript file (BEAT's beat_transcripts_words.txt) or a small built-in list.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "freetalker/conditions/audio_decode.h"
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

struct SpeechVoice {
  std::string voice = "en-us";
  int rate = 160;   // words per minute
  int pitch = 50;   // 0..99
};

// Speech from espeak-ng (a subprocess), decoded to 16 kHz mono. Throws ft::Error when espeak-ng is
// missing or fails.
DecodedAudio speak(const std::string& text, const SpeechVoice& voice);
bool espeak_available();

// Sentences of a transcript file (split at . ! ?), or the built-in list when path is empty.
std::vector<std::string> load_sentences(const std::string& path);

// The cue gestures are timed on: onsets (aubio, as in the audio features) and the energy column of the
// audio features mapped to [0, 1]: 0 at 40 % of its 95th percentile and below, 1 at the percentile.
SpeechCue speech_cue(const std::vector<float>& samples_16k, const MatrixF& audio_features);

}  // namespace ft
