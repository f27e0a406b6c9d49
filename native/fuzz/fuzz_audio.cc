// libFuzzer target for the audio decode path and the feature extractor on whatever it decodes: any input
// may be rejected with ft::Error, but nothing may crash, hang, leak or trip a sanitizer, and decoded
// samples and features must be finite.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "freetalker/base/error.h"
#include "freetalker/conditions/audio_decode.h"
#include "freetalker/conditions/audio_features.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  ft::AudioDecodeOptions options;
  options.max_seconds = 4.0;  // longer headers are refused (the limit path), shorter ones decoded
  ft::DecodedAudio audio;
  try {
    audio = ft::decode_audio_bytes(bytes, "fuzz-input", options);
  } catch (const ft::Error&) {
    return 0;
  }
  for (float v : audio.samples)
    if (!std::isfinite(v)) std::abort();
  const ft::MatrixF f = ft::compute_audio_features(audio.samples);
  if (!f.allFinite()) std::abort();
  return 0;
}
