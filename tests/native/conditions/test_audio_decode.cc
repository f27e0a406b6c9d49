#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "audio_test_signals.h"
#include "freetalker/conditions/audio_decode.h"
#include "freetalker/conditions/audio_features.h"
#include "test_support.h"

using namespace ft_test;

namespace {

double rms(const std::vector<float>& x, size_t from = 0, size_t to = 0) {
  if (to == 0) to = x.size();
  double s = 0;
  for (size_t i = from; i < to; ++i) s += double(x[i]) * x[i];
  return std::sqrt(s / double(to - from));
}

}  // namespace

TEST(AudioDecode, EveryCommonFormatDecodesToTheSameSignal) {
  const auto dir = scratch_dir();
  const std::vector<float> x = sine(330.0, 1.0, 16000, 0.5);
  struct Case { const char* name; int format; double tolerance; };
  const Case cases[] = {
      {"pcm16.wav", SF_FORMAT_WAV | SF_FORMAT_PCM_16, 1e-4}, {"pcm24.wav", SF_FORMAT_WAV | SF_FORMAT_PCM_24, 1e-6},
      {"pcm32.wav", SF_FORMAT_WAV | SF_FORMAT_PCM_32, 1e-6}, {"float.wav", SF_FORMAT_WAV | SF_FORMAT_FLOAT, 1e-7},
      {"u8.wav", SF_FORMAT_WAV | SF_FORMAT_PCM_U8, 1e-2},    {"a.flac", SF_FORMAT_FLAC | SF_FORMAT_PCM_16, 1e-4},
      {"a.aiff", SF_FORMAT_AIFF | SF_FORMAT_PCM_16, 1e-4},
  };
  for (const Case& c : cases) {
    const std::string path = (dir / c.name).string();
    write_audio(path, x, 16000, 1, c.format);
    const ft::DecodedAudio a = ft::decode_audio(path);
    ASSERT_EQ(a.samples.size(), x.size()) << c.name;
    double worst = 0;
    for (size_t i = 0; i < x.size(); ++i) worst = std::max(worst, double(std::abs(a.samples[i] - x[i])));
    EXPECT_LT(worst, c.tolerance) << c.name << " " << a.source_format;
    EXPECT_EQ(a.source_rate, 16000);
  }
  // Vorbis is lossy: same length and level, and the tone survives.
  const std::string ogg = (dir / "a.ogg").string();
  write_audio(ogg, x, 16000, 1, SF_FORMAT_OGG | SF_FORMAT_VORBIS);
  const ft::DecodedAudio a = ft::decode_audio(ogg);
  ASSERT_EQ(a.samples.size(), x.size());
  EXPECT_NEAR(rms(a.samples, 2000, 14000), rms(x, 2000, 14000), 0.01);
  EXPECT_NE(a.source_format.find("OGG"), std::string::npos) << a.source_format;
}

TEST(AudioDecode, StereoIsDownmixedToTheChannelMean) {
  const auto dir = scratch_dir();
  const std::vector<float> x = sine(200.0, 0.5, 16000, 0.4);
  std::vector<float> same(2 * x.size()), opposite(2 * x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    same[2 * i] = same[2 * i + 1] = x[i];
    opposite[2 * i] = x[i];
    opposite[2 * i + 1] = -x[i];
  }
  write_audio((dir / "same.wav").string(), same, 16000, 2, SF_FORMAT_WAV | SF_FORMAT_FLOAT);
  write_audio((dir / "opposite.wav").string(), opposite, 16000, 2, SF_FORMAT_WAV | SF_FORMAT_FLOAT);
  const auto a = ft::decode_audio((dir / "same.wav").string());
  const auto b = ft::decode_audio((dir / "opposite.wav").string());
  EXPECT_EQ(a.source_channels, 2);
  EXPECT_NEAR(rms(a.samples), rms(x), 1e-6);
  EXPECT_LT(rms(b.samples), 1e-7);
}

TEST(AudioDecode, AnySampleRateGivesTwentyFeatureFramesPerSecond) {
  const auto dir = scratch_dir();
  const double seconds = 3.37;
  for (int rate : {8000, 16000, 22050, 44100, 48000}) {
    const std::string path = (dir / ("r" + std::to_string(rate) + ".wav")).string();
    write_audio(path, sine(180.0, seconds, rate, 0.3), rate, 1, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
    const ft::DecodedAudio a = ft::decode_audio(path);
    EXPECT_EQ(a.sample_rate, 16000);
    EXPECT_EQ(a.source_rate, rate);
    EXPECT_NEAR(double(a.samples.size()), seconds * 16000, 1.0) << rate;
    const ft::MatrixF f = ft::compute_audio_features(a.samples);
    EXPECT_NEAR(f.rows(), seconds * 20, 1.0) << rate;
    // The tone keeps its pitch through the resampler.
    const ft::PitchTrack p = ft::track_pitch(a.samples);
    int voiced = 0;
    for (double hz : p.f0_hz)
      if (hz > 0) {
        ++voiced;
        EXPECT_NEAR(hz, 180.0, 180.0 * 0.02) << rate;
      }
    EXPECT_GT(voiced, int(0.9 * p.f0_hz.size())) << rate;
  }
}

TEST(AudioDecode, ResamplingKeepsEventsInPlace) {
  // A click at exactly 1 s stays at 1 s: the resampler's filter delay is compensated.
  for (int rate : {8000, 22050, 44100, 48000}) {
    std::vector<float> x(size_t(rate * 2), 0.0f);
    x[size_t(rate)] = 1.0f;
    const std::vector<float> y = ft::resample_audio(x, rate, 16000);
    ASSERT_EQ(y.size(), 32000u);
    size_t peak = 0;
    for (size_t i = 0; i < y.size(); ++i)
      if (std::abs(y[i]) > std::abs(y[peak])) peak = i;
    EXPECT_NEAR(double(peak), 16000.0, 1.0) << rate;
  }
}

TEST(AudioDecode, BadFilesGiveErrorsNamingTheFile) {
  const auto dir = scratch_dir();
  const std::string missing = (dir / "missing.wav").string();
  expect_error([&] { ft::decode_audio(missing); }, "missing.wav: audio file not found");

  const std::string empty = (dir / "empty.wav").string();
  write_bytes(empty, "");
  expect_error([&] { ft::decode_audio(empty); }, "empty.wav: the file is empty");

  const std::string text = (dir / "notes.wav").string();
  write_bytes(text, "these are my speaker notes, not audio\n");
  expect_error([&] { ft::decode_audio(text); }, "notes.wav: not a readable audio file");

  expect_error([&] { ft::decode_audio(dir.string()); }, "is a folder");

  // NaN and Inf samples in a float WAV.
  std::vector<float> x = sine(200.0, 0.5, 16000);
  x[4000] = std::nanf("");
  write_audio((dir / "nan.wav").string(), x, 16000, 1, SF_FORMAT_WAV | SF_FORMAT_FLOAT);
  expect_error([&] { ft::decode_audio((dir / "nan.wav").string()); }, "nan.wav: sample 4000 (at 0.25 s, channel 0) is NaN");
  x[4000] = INFINITY;
  write_audio((dir / "inf.wav").string(), x, 16000, 1, SF_FORMAT_WAV | SF_FORMAT_FLOAT);
  expect_error([&] { ft::decode_audio((dir / "inf.wav").string()); }, "is infinite");

  // A WAV header saying 0 channels.
  write_audio((dir / "ok.wav").string(), sine(200.0, 0.2, 16000), 16000, 1, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  std::string bytes = read_bytes((dir / "ok.wav").string());
  ASSERT_EQ(bytes.substr(12, 4), "fmt ");
  bytes[22] = 0;  // fmt chunk: channels (little-endian uint16 at offset 22)
  bytes[23] = 0;
  write_bytes((dir / "zero-channels.wav").string(), bytes);
  expect_error([&] { ft::decode_audio((dir / "zero-channels.wav").string()); }, "zero-channels.wav");

  // Cut-off files: a FLAC stream stopped mid-way and a WAV whose data chunk is short of its header.
  write_audio((dir / "whole.flac").string(), sine(200.0, 2.0, 16000), 16000, 1, SF_FORMAT_FLAC | SF_FORMAT_PCM_16);
  const std::string flac = read_bytes((dir / "whole.flac").string());
  write_bytes((dir / "cut.flac").string(), flac.substr(0, flac.size() / 2));
  expect_error([&] { ft::decode_audio((dir / "cut.flac").string()); }, "cut.flac");

  for (const char* name : {"cut.wav", "cut.aiff"}) {
    const std::string whole = (dir / (std::string("whole-") + name)).string();
    write_audio(whole, sine(200.0, 2.0, 16000), 16000, 1,
                (name[4] == 'w' ? SF_FORMAT_WAV : SF_FORMAT_AIFF) | SF_FORMAT_PCM_16);
    const std::string bytes = read_bytes(whole);
    write_bytes((dir / name).string(), bytes.substr(0, bytes.size() / 2));
    expect_error([&] { ft::decode_audio((dir / name).string()); }, std::string(name) + ": truncated or damaged");
  }
  // A stream-written WAV (sizes left at 0xFFFFFFFF, as a writer to a pipe does) is not "truncated".
  std::string streamed = read_bytes((dir / "ok.wav").string());
  for (size_t at : {size_t(4), size_t(40)}) streamed.replace(at, 4, "\xff\xff\xff\xff");
  write_bytes((dir / "streamed.wav").string(), streamed);
  EXPECT_EQ(ft::decode_audio((dir / "streamed.wav").string()).samples.size(), 3200u);

  // A header that claims more than the limit is refused before decoding.
  ft::AudioDecodeOptions short_limit;
  short_limit.max_seconds = 0.1;
  expect_error([&] { ft::decode_audio((dir / "ok.wav").string(), short_limit); }, "ok.wav: 0.00333333 minutes long");
}

TEST(AudioDecode, HoursLongFilesAreRefusedQuickly) {
  const auto dir = scratch_dir();
  // 61 minutes of 8 kHz 8-bit silence (29 MB): over the default one-hour limit.
  const std::string path = (dir / "long.wav").string();
  write_audio(path, std::vector<float>(size_t(8000) * 61 * 60, 0.0f), 8000, 1, SF_FORMAT_WAV | SF_FORMAT_PCM_U8);
  expect_error([&] { ft::decode_audio(path); }, "long.wav: 61 minutes long; the limit is 60 minutes");
}

TEST(AudioDecode, ASpanDecodesOnlyThatPartOfTheFile) {
  const auto dir = scratch_dir();
  std::vector<float> ramp(16000 * 20);  // 20 s whose every sample says where it is
  for (size_t i = 0; i < ramp.size(); ++i) ramp[i] = float(i % 16000) / 16000.0f - 0.5f;
  for (const char* name : {"span.wav", "span.flac"}) {
    const std::string path = (dir / name).string();
    write_audio(path, ramp, 16000, 1, (name[5] == 'w' ? SF_FORMAT_WAV : SF_FORMAT_FLAC) | SF_FORMAT_PCM_16);
    const ft::DecodedAudio whole = ft::decode_audio(path);
    ft::AudioDecodeOptions span;
    span.start_seconds = 12.25;
    span.length_seconds = 3.0;
    const ft::DecodedAudio part = ft::decode_audio(path, span);
    ASSERT_EQ(part.samples.size(), 48000u) << name;
    EXPECT_TRUE(std::equal(part.samples.begin(), part.samples.end(), whole.samples.begin() + 196000)) << name;
    span.start_seconds = 19.0;  // clipped to the file's end
    EXPECT_EQ(ft::decode_audio(path, span).samples.size(), 16000u) << name;
    span.start_seconds = 20.0;
    expect_error([&] { ft::decode_audio(path, span); }, "the span starts at 20 s, at or past the end of the file (20 s long)");
  }
  // The length limit is the span's: a minute of a long file is fine under a two-minute limit.
  ft::AudioDecodeOptions limited;
  limited.max_seconds = 5.0;
  limited.length_seconds = 4.0;
  EXPECT_EQ(ft::decode_audio((dir / "span.wav").string(), limited).samples.size(), 64000u);
  limited.start_seconds = -1.0;
  expect_error([&] { ft::decode_audio((dir / "span.wav").string(), limited); }, "start_seconds must be a finite number");
  EXPECT_EQ(ft::read_audio_header((dir / "span.wav").string()).frames, 320000);
}

TEST(AudioDecode, ProgressAndCancel) {
  const auto dir = scratch_dir();
  const std::string path = (dir / "a.wav").string();
  write_audio(path, sine(200.0, 10.0, 44100), 44100, 1, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  std::vector<double> seen;
  ft::decode_audio(path, {}, [&](double p) { seen.push_back(p); });
  ASSERT_GE(seen.size(), 3u);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_DOUBLE_EQ(seen.back(), 1.0);
  std::atomic<bool> cancel{true};
  EXPECT_THROW(ft::decode_audio(path, {}, {}, &cancel), ft::Cancelled);
}

// Mutated files (bit flips, cut-offs, inserted and deleted runs) of every format: each one either decodes
// to finite samples or throws ft::Error — never a crash, a hang or a non-finite sample. The ASan lane of
// run_tests.sh runs this too.
TEST(AudioDecode, MutatedFilesNeverCrash) {
  const auto dir = scratch_dir();
  const std::vector<float> x = sine(250.0, 0.3, 16000, 0.6);
  std::vector<std::string> seeds;
  for (int format : {SF_FORMAT_WAV | SF_FORMAT_PCM_16, SF_FORMAT_WAV | SF_FORMAT_FLOAT, SF_FORMAT_FLAC | SF_FORMAT_PCM_16,
                     SF_FORMAT_OGG | SF_FORMAT_VORBIS, SF_FORMAT_AIFF | SF_FORMAT_PCM_24}) {
    write_audio((dir / "seed").string(), x, 16000, 1, format);
    seeds.push_back(read_bytes((dir / "seed").string()));
  }
  std::mt19937_64 rng(1234);
  int decoded = 0, refused = 0;
  for (int trial = 0; trial < 400; ++trial) {
    std::string bytes = seeds[size_t(trial) % seeds.size()];
    const int edits = 1 + int(rng() % 8);
    for (int e = 0; e < edits && !bytes.empty(); ++e) {
      const size_t at = size_t(rng() % bytes.size());
      switch (rng() % 5) {
        case 0: bytes[at] = char(bytes[at] ^ (1 << (rng() % 8))); break;
        case 1: bytes[at] = char(rng()); break;
        case 2: bytes.resize(at); break;
        case 3: bytes.insert(at, std::string(size_t(1 + rng() % 64), char(rng()))); break;
        default: bytes.erase(at, size_t(1 + rng() % 256)); break;
      }
    }
    // Header fields that drive allocation are the most interesting targets: hit them often.
    if (trial % 3 == 0 && bytes.size() > 44) bytes[size_t(22 + rng() % 22)] = char(rng());
    try {
      const ft::DecodedAudio a = ft::decode_audio_bytes(bytes, "mutant.bin");
      for (float v : a.samples) ASSERT_TRUE(std::isfinite(v)) << "trial " << trial;
      ++decoded;
    } catch (const ft::Error& e) {
      EXPECT_NE(std::string(e.what()).find("mutant.bin"), std::string::npos) << e.what();
      ++refused;
    }
  }
  EXPECT_EQ(decoded + refused, 400);
  EXPECT_GT(decoded, 0);
  EXPECT_GT(refused, 0);
}
