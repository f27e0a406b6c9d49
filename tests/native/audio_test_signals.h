// Known test signals and a libsndfile writer for the audio tests.
#pragma once

#include <sndfile.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace ft_test {

inline std::vector<float> sine(double hz, double seconds, int rate, double amplitude = 0.5) {
  std::vector<float> x(size_t(std::llround(seconds * rate)));
  for (size_t i = 0; i < x.size(); ++i) x[i] = float(amplitude * std::sin(2.0 * M_PI * hz * double(i) / rate));
  return x;
}

// A metronome-like click at each time (seconds) on silence: a 2 kHz burst decaying with a 10 ms time
// constant over 50 ms.
inline std::vector<float> clicks(const std::vector<double>& times, double seconds, int rate) {
  std::vector<float> x(size_t(std::llround(seconds * rate)), 0.0f);
  for (double t : times) {
    const size_t start = size_t(std::llround(t * rate));
    for (int i = 0; i < rate / 20 && start + size_t(i) < x.size(); ++i)
      x[start + size_t(i)] = float(0.8 * std::exp(-i / (rate / 100.0)) * std::sin(2.0 * M_PI * 2000.0 * i / rate));
  }
  return x;
}

// Interleaved frames → a file of the given libsndfile format (e.g. SF_FORMAT_WAV | SF_FORMAT_PCM_16).
inline void write_audio(const std::string& path, const std::vector<float>& interleaved, int rate, int channels,
                        int format) {
  SF_INFO info{};
  info.samplerate = rate;
  info.channels = channels;
  info.format = format;
  SNDFILE* f = sf_open(path.c_str(), SFM_WRITE, &info);
  if (!f) throw std::runtime_error("cannot write " + path + ": " + sf_strerror(nullptr));
  if ((format & SF_FORMAT_SUBMASK) == SF_FORMAT_FLOAT) sf_command(f, SFC_SET_CLIPPING, nullptr, SF_FALSE);
  sf_writef_float(f, interleaved.data(), sf_count_t(interleaved.size() / size_t(channels)));
  sf_close(f);
}

inline std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

}  // namespace ft_test
