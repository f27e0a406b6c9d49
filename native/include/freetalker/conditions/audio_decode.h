// Decoding speech audio for the conditions (DESIGN §6): any file libsndfile reads (WAV PCM 8/16/24/32 and
// float, FLAC, OGG/Vorbis, AIFF, …), downmixed to mono and resampled with libsoxr (high quality) to the
// rate the features are computed at, 16 kHz by default.
//
//   ft::DecodedAudio a = ft::decode_audio("talk.wav");           // mono float32 at 16 kHz
//   a.samples.size() / double(a.sample_rate);                    // seconds
//   a.source_rate, a.source_channels, a.source_format;           // what the file was
//   ft::decode_audio_bytes(bytes, "upload.flac");                // the same from memory (fuzzing, Python)
//
// Every failure is an ft::Error naming the file: missing, empty, not audio, truncated, 0 channels, a
// NaN/Inf sample (with its time), or longer than AudioDecodeOptions::max_seconds (1 hour by default,
// because the 20 fps feature matrix of one hour is already ~330 MB). Decoding streams blocks through the
// resampler, so memory is the 16 kHz output plus one block, whatever the source rate or channel count.
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <vector>

namespace ft {

struct AudioDecodeOptions {
  int target_rate = 16000;      // Hz; 0 keeps the file's rate
  double max_seconds = 3600.0;  // longer spans are refused before anything large is allocated
  // Only the span [start_seconds, start_seconds + length_seconds) of the file (0 = to its end), clipped
  // to the file: a segment that uses a minute of a long recording decodes that minute (seeking where the
  // format allows, else reading past the rest). max_seconds applies to the span.
  double start_seconds = 0.0;
  double length_seconds = 0.0;
  void validate() const;        // throws ft::Error naming the bad field
};

struct DecodedAudio {
  std::vector<float> samples;   // mono, finite, nominally in [-1, 1]
  int sample_rate = 0;
  int source_rate = 0;
  int source_channels = 0;
  std::string source_format;    // e.g. "WAV PCM 16-bit", "FLAC PCM 24-bit", "OGG Vorbis"
  double seconds() const { return sample_rate > 0 ? double(samples.size()) / sample_rate : 0.0; }
};

// progress(fraction in [0, 1]) is called once per decoded block; *cancel is checked as often and makes
// the call throw ft::Cancelled.
using AudioProgress = std::function<void(double fraction)>;

DecodedAudio decode_audio(const std::string& path, const AudioDecodeOptions& options = {},
                          const AudioProgress& progress = {}, const std::atomic<bool>* cancel = nullptr);
// `name` is only used in error messages.
DecodedAudio decode_audio_bytes(const std::string& bytes, const std::string& name,
                                const AudioDecodeOptions& options = {});

// What the header says (no decoding); throws as decode_audio does.
struct AudioFileHeader {
  int sample_rate = 0;
  long long frames = -1;  // samples per channel; −1 when the stream does not state its length
  double seconds() const { return frames >= 0 && sample_rate > 0 ? double(frames) / sample_rate : -1.0; }
};
AudioFileHeader read_audio_header(const std::string& path);

// Below 16 kHz speech is narrow-band (telephone audio: nothing above 4 kHz at 8 kHz) and its features
// differ from the wide-band speech the models were trained on. A one-line warning naming the rate and
// the measured effect (docs/CONDITIONS.md), or "" for a rate of 16 kHz and above.
std::string narrow_band_note(int source_rate);

// One-shot high-quality resampling (libsoxr); the output has exactly round(n · to / from) samples so
// lengths never drift with the rate.
std::vector<float> resample_audio(const std::vector<float>& samples, int from_rate, int to_rate);

}  // namespace ft
