// What the synthetic speech says and who says it: shared by `synth` (synthetic_dataset.cc) and
// `pair-speech` (speech_pairing.cc), so both corpora draw from the same voices and texts.
#pragma once

#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

#include "choreo/choreo_performance.h"

namespace ft::choreo {

inline const std::vector<std::string> kDefaultVoices = {
    "en-us",    "en-us+m3", "en-us+f2", "en-us+f4", "en-gb",    "en-gb+m2",  "en-gb+f3", "en-gb-x-rp",
    "en-gb-x-rp+f1", "en-gb-scotland", "en-gb-scotland+m4", "en-029", "en-029+f2", "en+m1", "en+f3"};

// A run of consecutive sentences (cut at a word count) that a voice at this rate speaks in about `seconds`.
inline std::string pick_text(const std::vector<std::string>& sentences, Rng& rng, double seconds, int rate) {
  const int words = std::max(4, static_cast<int>(seconds * rate / 60.0 * 0.85));
  std::string text;
  int count = 0;
  for (size_t k = static_cast<size_t>(rng.below(static_cast<int>(sentences.size()))); count < words; k = (k + 1) % sentences.size()) {
    std::istringstream in(sentences[k]);
    std::string word;
    while (in >> word && count < words + 3) {
      text += (text.empty() ? "" : " ") + word;
      ++count;
    }
  }
  return text;
}

}  // namespace ft::choreo
