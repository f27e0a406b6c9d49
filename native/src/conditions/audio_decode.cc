#include "freetalker/conditions/audio_decode.h"

#include <sndfile.h>
#include <soxr.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <sstream>

#include "freetalker/base/error.h"

namespace ft {
namespace {

constexpr sf_count_t kBlockFrames = 1 << 16;
// Above this many channels a file is more likely corrupt than a real recording (and one block of it
// would be large); libsndfile itself accepts up to 1024.
constexpr int kMaxChannels = 64;
// Float files are sometimes written on the int16 scale (±32768); anything far beyond that is a damaged
// file, and would overflow the resampler's float arithmetic.
constexpr float kMaxAbsSample = 1e6f;

std::string format_name(SNDFILE* file, int format) {
  auto describe = [&](int code, int command) {
    SF_FORMAT_INFO info{};
    info.format = code;
    if (sf_command(file, command, &info, sizeof(info)) != 0 || !info.name) return std::string();
    return std::string(info.name);
  };
  std::string major = describe(format & SF_FORMAT_TYPEMASK, SFC_GET_FORMAT_INFO);
  std::string sub = describe(format & SF_FORMAT_SUBMASK, SFC_GET_FORMAT_INFO);
  if (major.empty()) return sub;
  return sub.empty() ? major : major + ", " + sub;
}

struct MemoryFile {
  const std::string* bytes;
  sf_count_t position = 0;
};

sf_count_t memory_length(void* user) { return sf_count_t(static_cast<MemoryFile*>(user)->bytes->size()); }
sf_count_t memory_seek(sf_count_t offset, int whence, void* user) {
  auto* m = static_cast<MemoryFile*>(user);
  sf_count_t base = whence == SEEK_SET ? 0 : whence == SEEK_CUR ? m->position : sf_count_t(m->bytes->size());
  sf_count_t target = base + offset;
  if (target < 0) return -1;
  m->position = std::min<sf_count_t>(target, sf_count_t(m->bytes->size()));
  return m->position;
}
sf_count_t memory_read(void* out, sf_count_t count, void* user) {
  auto* m = static_cast<MemoryFile*>(user);
  sf_count_t left = sf_count_t(m->bytes->size()) - m->position;
  sf_count_t n = std::max<sf_count_t>(0, std::min(count, left));
  if (n > 0) std::memcpy(out, m->bytes->data() + m->position, size_t(n));
  m->position += n;
  return n;
}
sf_count_t memory_write(const void*, sf_count_t, void*) { return 0; }
sf_count_t memory_tell(void* user) { return static_cast<MemoryFile*>(user)->position; }

// Streams a resampler so memory stays at the output plus one block. Passthrough when the rates match.
class StreamResampler {
 public:
  StreamResampler(int from, int to, const std::string& name) : from_(from), to_(to) {
    if (from == to) return;
    soxr_error_t error = nullptr;
    soxr_io_spec_t io = soxr_io_spec(SOXR_FLOAT32_I, SOXR_FLOAT32_I);
    soxr_quality_spec_t quality = soxr_quality_spec(SOXR_HQ, 0);
    soxr_ = soxr_create(double(from), double(to), 1, &error, &io, &quality, nullptr);
    if (error || !soxr_) throw Error(name + ": cannot resample " + std::to_string(from) + " Hz → " + std::to_string(to) +
                                     " Hz: " + (error ? error : "soxr_create failed"));
  }
  ~StreamResampler() {
    if (soxr_) soxr_delete(soxr_);
  }
  StreamResampler(const StreamResampler&) = delete;
  StreamResampler& operator=(const StreamResampler&) = delete;

  void push(const float* in, size_t n, std::vector<float>& out) {
    consumed_ += n;
    if (!soxr_) {
      out.insert(out.end(), in, in + n);
      return;
    }
    run(in, n, out);
  }
  // Flushes the filter tail and fixes the length to round(consumed · to / from).
  void finish(std::vector<float>& out, size_t out_start) {
    if (soxr_) run(nullptr, 0, out);
    const size_t expected = size_t(std::llround(double(consumed_) * to_ / from_));
    out.resize(out_start + expected, 0.0f);
  }

 private:
  void run(const float* in, size_t n, std::vector<float>& out) {
    float buffer[4096];
    size_t offset = 0;
    for (;;) {
      size_t in_done = 0, out_done = 0;
      soxr_error_t error = soxr_process(soxr_, in ? in + offset : nullptr, in ? n - offset : 0, &in_done, buffer,
                                        sizeof(buffer) / sizeof(float), &out_done);
      if (error) throw Error(std::string("resampler failed: ") + error);
      out.insert(out.end(), buffer, buffer + out_done);
      offset += in_done;
      const bool input_left = in && offset < n;
      if (!input_left && out_done == 0) break;
      if (!in && out_done == 0) break;
    }
  }
  int from_, to_;
  soxr_t soxr_ = nullptr;
  size_t consumed_ = 0;
};

// libsndfile quietly shortens a WAV/AIFF whose data chunk runs past the end of the file and only notes
// it in its log ("data : 64000 (should be 31978)"). A cut-off download must not pass as a shorter talk,
// but a stream-written file (size field 0 or 0xFFFFFFFF, e.g. from a pipe) is fine.
void refuse_cut_data_chunk(SNDFILE* file, const std::string& name) {
  char log[8192] = {0};
  sf_command(file, SFC_GET_LOG_INFO, log, sizeof log - 1);
  std::istringstream lines(log);
  for (std::string line; std::getline(lines, line);) {
    size_t p = line.find_first_not_of(' ');
    if (p == std::string::npos) continue;
    const std::string chunk = line.substr(p, 4);
    if (chunk != "data" && chunk != "SSND") continue;
    unsigned long long declared = 0, actual = 0;
    if (std::sscanf(line.c_str() + p + 4, " : %llu (should be %llu)", &declared, &actual) != 2) continue;
    if (declared == 0 || declared >= 0xFFFFFF00ull || declared <= actual) continue;
    std::ostringstream s;
    s << name << ": truncated or damaged — its " << chunk << " chunk promises " << declared
      << " bytes of audio but the file holds only " << actual;
    throw Error(s.str());
  }
}

// Positions the file at the span's first frame and returns it: sf_seek where the format can, else the
// frames before it are read and dropped. A start past the end of a file of known length is refused.
sf_count_t skip_to_span(SNDFILE* file, const SF_INFO& info, bool length_known, const AudioDecodeOptions& options,
                        const std::string& name, const std::atomic<bool>* cancel) {
  const sf_count_t first = sf_count_t(std::llround(options.start_seconds * info.samplerate));
  if (first <= 0) return 0;
  if (length_known && first >= info.frames) {
    std::ostringstream s;
    s << name << ": the span starts at " << options.start_seconds << " s, at or past the end of the file ("
      << double(info.frames) / info.samplerate << " s long)";
    throw Error(s.str());
  }
  if (info.seekable && sf_seek(file, first, SEEK_SET) == first) return first;
  std::vector<float> scratch(size_t(kBlockFrames) * size_t(info.channels));
  for (sf_count_t skipped = 0; skipped < first;) {
    if (cancel && cancel->load()) throw Cancelled();
    const sf_count_t got = sf_readf_float(file, scratch.data(), std::min(kBlockFrames, first - skipped));
    if (got <= 0) throw Error(name + ": the span starts past the end of the audio");
    skipped += got;
  }
  return first;
}

DecodedAudio decode_open_file(SNDFILE* file, const SF_INFO& info, const std::string& name,
                              const AudioDecodeOptions& options, const AudioProgress& progress,
                              const std::atomic<bool>* cancel) {
  std::unique_ptr<SNDFILE, int (*)(SNDFILE*)> guard(file, sf_close);
  refuse_cut_data_chunk(file, name);
  if (info.channels <= 0) throw Error(name + ": the file has 0 channels");
  if (info.channels > kMaxChannels)
    throw Error(name + ": " + std::to_string(info.channels) + " channels; at most " + std::to_string(kMaxChannels) +
                " are read");
  if (info.samplerate <= 0) throw Error(name + ": invalid sample rate " + std::to_string(info.samplerate));
  if (info.frames <= 0) throw Error(name + ": the file holds no audio samples (empty)");
  // A stream that does not state its length (e.g. a FLAC written without STREAMINFO totals) reports
  // SF_COUNT_MAX: decode until it ends and apply the length limit while reading.
  const bool file_length_known = info.frames < SF_COUNT_MAX / 2;
  const sf_count_t first = skip_to_span(file, info, file_length_known, options, name, cancel);
  sf_count_t span_frames = file_length_known ? info.frames - first : SF_COUNT_MAX;
  if (options.length_seconds > 0)
    span_frames = std::min(span_frames, sf_count_t(std::llround(options.length_seconds * info.samplerate)));
  const bool length_known = span_frames < SF_COUNT_MAX / 2;
  const sf_count_t limit_frames = sf_count_t(options.max_seconds * info.samplerate) + 1;
  const double seconds = double(span_frames) / info.samplerate;
  if (length_known && seconds > options.max_seconds) {
    std::ostringstream s;
    s << name << ": " << seconds / 60.0 << " minutes long; the limit is " << options.max_seconds / 60.0
      << " minutes (AudioDecodeOptions::max_seconds) — split the talk into several files";
    throw Error(s.str());
  }

  DecodedAudio audio;
  audio.source_rate = info.samplerate;
  audio.source_channels = info.channels;
  audio.source_format = format_name(file, info.format);
  audio.sample_rate = options.target_rate > 0 ? options.target_rate : info.samplerate;
  if (length_known) audio.samples.reserve(size_t(double(span_frames) * audio.sample_rate / info.samplerate) + 16);

  StreamResampler resampler(info.samplerate, audio.sample_rate, name);
  std::vector<float> interleaved(size_t(kBlockFrames) * size_t(info.channels));
  std::vector<float> mono(static_cast<size_t>(kBlockFrames));
  sf_count_t done = 0;
  while (!length_known || done < span_frames) {
    if (cancel && cancel->load()) throw Cancelled();
    if (!length_known && done > limit_frames) {
      std::ostringstream s;
      s << name << ": longer than the limit of " << options.max_seconds / 60.0
        << " minutes (AudioDecodeOptions::max_seconds) — split the talk into several files";
      throw Error(s.str());
    }
    const sf_count_t want = length_known ? std::min(kBlockFrames, span_frames - done) : kBlockFrames;
    const sf_count_t got = sf_readf_float(file, interleaved.data(), want);
    if (got <= 0) break;
    for (sf_count_t i = 0; i < got; ++i) {
      double sum = 0;
      for (int c = 0; c < info.channels; ++c) {
        const float v = interleaved[size_t(i) * size_t(info.channels) + size_t(c)];
        if (!std::isfinite(v) || std::abs(v) > kMaxAbsSample) {
          std::ostringstream s;
          s << name << ": sample " << first + done + i << " (at " << double(first + done + i) / info.samplerate << " s, channel "
            << c << ") is " << (std::isnan(v) ? "NaN" : std::isinf(v) ? "infinite" : std::to_string(v))
            << (std::isfinite(v) ? ", far outside the audio range" : "");
          throw Error(s.str());
        }
        sum += v;
      }
      mono[size_t(i)] = float(sum / info.channels);
    }
    resampler.push(mono.data(), size_t(got), audio.samples);
    done += got;
    if (progress && length_known) progress(double(done) / double(span_frames));
  }
  if (sf_error(file) != SF_ERR_NO_ERROR) throw Error(name + ": decoding failed: " + sf_strerror(file));
  // libsndfile stops early on a cut-off file; a short read is a damaged file, not a shorter talk.
  if (!length_known && done == 0) throw Error(name + ": the file holds no audio samples (empty)");
  if (length_known && done < span_frames && (file_length_known || options.length_seconds <= 0)) {
    std::ostringstream s;
    s << name << ": truncated or damaged — the header promises " << first + span_frames << " frames but only " << first + done
      << " could be decoded";
    throw Error(s.str());
  }
  resampler.finish(audio.samples, 0);
  if (progress) progress(1.0);
  return audio;
}

}  // namespace

void AudioDecodeOptions::validate() const {
  if (target_rate < 0 || target_rate > 384000)
    throw Error("AudioDecodeOptions.target_rate must be 0 (keep) or a rate up to 384000 Hz, got " +
                std::to_string(target_rate));
  if (!(max_seconds > 0) || !std::isfinite(max_seconds))
    throw Error("AudioDecodeOptions.max_seconds must be a positive number of seconds");
  if (!(start_seconds >= 0) || !std::isfinite(start_seconds))
    throw Error("AudioDecodeOptions.start_seconds must be a finite number ≥ 0");
  if (!(length_seconds >= 0) || !std::isfinite(length_seconds))
    throw Error("AudioDecodeOptions.length_seconds must be a finite number ≥ 0 (0 = to the end)");
}

AudioFileHeader read_audio_header(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(path + ": audio file not found");
  if (std::filesystem::is_directory(path, ec)) throw Error(path + ": is a folder, not an audio file");
  SF_INFO info{};
  SNDFILE* file = sf_open(path.c_str(), SFM_READ, &info);
  if (!file) throw Error(path + ": not a readable audio file (" + sf_strerror(nullptr) + ")");
  sf_close(file);
  AudioFileHeader header;
  header.sample_rate = info.samplerate;
  header.frames = info.frames < SF_COUNT_MAX / 2 ? static_cast<long long>(info.frames) : -1;
  return header;
}

std::string narrow_band_note(int source_rate) {
  constexpr int kWideBandRate = 16000;
  if (source_rate <= 0 || source_rate >= kWideBandRate) return "";
  return "the speech is sampled at " + std::to_string(source_rate) +
         " Hz: narrow-band audio has no content above " + std::to_string(source_rate / 2) +
         " Hz, and the models were trained on 16 kHz speech, so its speech features differ (30 s of BEAT speech at "
         "8 kHz: correlation 0.85 with the same speech at 16 kHz, 0.50 per standardised column, docs/CONDITIONS.md); use the "
         "original recording if you have it";
}

DecodedAudio decode_audio(const std::string& path, const AudioDecodeOptions& options, const AudioProgress& progress,
                          const std::atomic<bool>* cancel) {
  options.validate();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(path + ": audio file not found");
  if (std::filesystem::is_directory(path, ec)) throw Error(path + ": is a folder, not an audio file");
  if (std::filesystem::file_size(path, ec) == 0) throw Error(path + ": the file is empty");
  SF_INFO info{};
  SNDFILE* file = sf_open(path.c_str(), SFM_READ, &info);
  if (!file) throw Error(path + ": not a readable audio file (" + sf_strerror(nullptr) + ")");
  return decode_open_file(file, info, path, options, progress, cancel);
}

DecodedAudio decode_audio_bytes(const std::string& bytes, const std::string& name, const AudioDecodeOptions& options) {
  options.validate();
  if (bytes.empty()) throw Error(name + ": the file is empty");
  MemoryFile memory{&bytes};
  SF_VIRTUAL_IO io{memory_length, memory_seek, memory_read, memory_write, memory_tell};
  SF_INFO info{};
  SNDFILE* file = sf_open_virtual(&io, SFM_READ, &info, &memory);
  if (!file) throw Error(name + ": not a readable audio file (" + sf_strerror(nullptr) + ")");
  return decode_open_file(file, info, name, options, {}, nullptr);
}

std::vector<float> resample_audio(const std::vector<float>& samples, int from_rate, int to_rate) {
  if (from_rate <= 0 || to_rate <= 0) throw Error("resample_audio: rates must be positive");
  std::vector<float> out;
  out.reserve(size_t(double(samples.size()) * to_rate / from_rate) + 16);
  StreamResampler resampler(from_rate, to_rate, "resample_audio");
  resampler.push(samples.data(), samples.size(), out);
  resampler.finish(out, 0);
  return out;
}

}  // namespace ft
