// Synthetic speech for the procedural corpus: espeak-ng speaks a sentence, and the beat gestures are
// timed on the result's onsets and energy (DESIGN §12).
//
//   if (ft::espeak_available()) {
//     ft::DecodedAudio a = ft::speak("so here is the thing", {"en-us", 160, 50});   // 16 kHz mono
//     ft::SpeechCue cue = ft::speech_cue(a.samples, ft::compute_audio_features(a.samples, {}));
//   }
//
// ft::speak() runs `espeak-ng --stdout -v VOICE -s RATE -p PITCH TEXT` and decodes its WAV to 16 kHz.
#pragma once

#include <string>
#include <vector>

#include "freetalker/base/types.h"
#include "freetalker/choreo/choreographer.h"
#include "freetalker/conditions/audio_decode.h"

namespace ft {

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
