// Real gestures with speech: every clip of one source of a dataset (e.g. SmartBody's labelled
// conversational gestures, which have no audio) gets synthetic speech whose most stressed syllable
// lands on the gesture's stroke, so the speech branch of the model learns from real motion too
// (docs/MODEL.md, the recipe).
//
//   ft::SpeechPairingConfig cfg;
//   cfg.dataset = "build-model/data";   cfg.source = "smartbody";   cfg.takes = 2;
//   ft::SpeechPairingReport r = ft::pair_speech(cfg);   // adds smartbody_speech clips, rewrites dataset.json
//
// Per clip and take: espeak-ng speaks a random stretch of the sentences (voice and rate drawn as in
// `synth`) of about the clip's length. The stroke is the frame where the wrists move fastest (both
// wrists' speed summed, smoothed over 0.15 s); the stressed syllable is one of the three loudest energy
// peaks of the speech (drawn). The speech is shifted so that peak falls `stroke_lead` after the stroke
// — gesture strokes precede or meet the prosodic peak — and cut to the clip. With recording_chains the
// clip is heard through a RecordingChain (recording_chain.h). New clips copy the motion, keep the
// original's split (so validation recordings stay out of training) and have no caption (∅: speech
// segments are trained with the null text, as the paper does). Running it again replaces them.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace ft {

struct SpeechPairingConfig {
  std::string dataset;               // dataset folder (training_dataset.h), changed in place
  std::string source = "smartbody";  // clips to pair
  std::string target_source;         // source tag of the new clips; empty = "<source>_speech"
  int takes = 2;                     // speech takes per clip, [1, 16]
  std::uint64_t seed = 1;
  double stroke_lead = 0.1;          // seconds from the stroke to the stressed syllable's peak
  bool recording_chains = true;
  std::string sentences_file;        // empty = the BEAT transcripts if found, else built in (as `synth`)
  std::vector<std::string> voices;   // empty = synth's English mix
  void validate() const;             // throws ft::Error naming the field
};

struct SpeechPairingReport {
  int source_clips = 0, pairs = 0;
  double minutes = 0;                // of new clips
};

using SpeechPairingProgress = std::function<void(int done, int total)>;
SpeechPairingReport pair_speech(const SpeechPairingConfig& config, const SpeechPairingProgress& progress = {},
                                const std::atomic<bool>* cancel = nullptr);

}  // namespace ft
