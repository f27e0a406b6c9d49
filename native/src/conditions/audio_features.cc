#include "freetalker/conditions/audio_features.h"

#include <aubio/aubio.h>
#include <fftw3.h>

#include <algorithm>
#include <functional>
#include <cmath>
#include <memory>
#include <mutex>
#include <set>

#include "freetalker/base/error.h"

namespace ft {
namespace {

// FFTW's planner (also used inside aubio's constructors) is not thread-safe; every plan we or aubio make
// is created and destroyed under this lock so two generations on two threads cannot race.
std::mutex& planner_mutex() {
  static std::mutex m;
  return m;
}

// Slaney's mel scale (librosa's default, htk=False): linear below 1 kHz, logarithmic above.
double hz_to_mel(double hz) {
  const double f_sp = 200.0 / 3.0, min_log_hz = 1000.0, min_log_mel = min_log_hz / f_sp, logstep = std::log(6.4) / 27.0;
  return hz < min_log_hz ? hz / f_sp : min_log_mel + std::log(hz / min_log_hz) / logstep;
}
double mel_to_hz(double mel) {
  const double f_sp = 200.0 / 3.0, min_log_hz = 1000.0, min_log_mel = min_log_hz / f_sp, logstep = std::log(6.4) / 27.0;
  return mel < min_log_mel ? mel * f_sp : min_log_hz * std::exp(logstep * (mel - min_log_mel));
}

// bands × bins triangular filters with Slaney area normalisation, as librosa.filters.mel(norm='slaney').
Matrix mel_filterbank(int sample_rate, int fft_size, int bands, double fmax) {
  const int bins = fft_size / 2 + 1;
  Matrix weights = Matrix::Zero(bands, bins);
  std::vector<double> edges(size_t(bands) + 2);
  const double mel_max = hz_to_mel(fmax);
  for (int i = 0; i < bands + 2; ++i) edges[size_t(i)] = mel_to_hz(mel_max * i / (bands + 1));
  for (int b = 0; b < bands; ++b) {
    const double lo = edges[size_t(b)], mid = edges[size_t(b) + 1], hi = edges[size_t(b) + 2];
    const double norm = 2.0 / (hi - lo);
    for (int k = 0; k < bins; ++k) {
      const double f = double(k) * sample_rate / fft_size;
      const double w = std::max(0.0, std::min((f - lo) / (mid - lo), (hi - f) / (hi - mid)));
      weights(b, k) = w * norm;
    }
  }
  return weights;
}

// Orthonormal DCT-II rows (scipy's dct(type=2, norm='ortho')), the first `count` of `n`.
Matrix dct_matrix(int count, int n) {
  Matrix d(count, n);
  for (int k = 0; k < count; ++k)
    for (int i = 0; i < n; ++i)
      d(k, i) = std::cos(M_PI * k * (2.0 * i + 1.0) / (2.0 * n)) * std::sqrt((k == 0 ? 1.0 : 2.0) / n);
  return d;
}

struct FftwPlan {
  int n;
  float* in;
  fftwf_complex* out;
  fftwf_plan plan;
  explicit FftwPlan(int size) : n(size) {
    std::lock_guard<std::mutex> lock(planner_mutex());
    in = fftwf_alloc_real(size_t(n));
    out = fftwf_alloc_complex(size_t(n / 2 + 1));
    plan = fftwf_plan_dft_r2c_1d(n, in, out, FFTW_ESTIMATE);
  }
  ~FftwPlan() {
    std::lock_guard<std::mutex> lock(planner_mutex());
    fftwf_destroy_plan(plan);
    fftwf_free(in);
    fftwf_free(out);
  }
};

// Samples of a window of `size` centred on `centre`, zeros outside the signal.
void centred_window(const std::vector<float>& x, long centre, int size, float* out) {
  const long start = centre - size / 2;
  for (int i = 0; i < size; ++i) {
    const long j = start + i;
    out[i] = (j >= 0 && j < long(x.size())) ? x[size_t(j)] : 0.0f;
  }
}

std::vector<double> hann(int n) {  // periodic Hann, as scipy.signal.get_window('hann', n)
  std::vector<double> w(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) w[size_t(i)] = 0.5 - 0.5 * std::cos(2.0 * M_PI * i / n);
  return w;
}

void check_cancel(const std::atomic<bool>* cancel) {
  if (cancel && cancel->load()) throw Cancelled();
}

// Intensity in dB re (2·10⁻⁵)² per 100 Hz sub-step, mean removed as Praat does; −∞ for digital silence.
std::vector<double> intensity_db(const std::vector<float>& x, const AudioFeatureConfig& c, size_t steps) {
  const std::vector<double> w = hann(c.intensity_window);
  double wsum = 0;
  for (double v : w) wsum += v;
  std::vector<float> buf(size_t(c.intensity_window));
  std::vector<double> out(steps);
  for (size_t s = 0; s < steps; ++s) {
    centred_window(x, long(s) * c.prosody_hop, c.intensity_window, buf.data());
    double mean = 0;
    for (int i = 0; i < c.intensity_window; ++i) mean += w[size_t(i)] * buf[size_t(i)];
    mean /= wsum;
    double power = 0;
    for (int i = 0; i < c.intensity_window; ++i) {
      const double v = buf[size_t(i)] - mean;
      power += w[size_t(i)] * v * v;
    }
    power /= wsum;
    out[s] = power > 0 ? 10.0 * std::log10(power / 4e-10) : -INFINITY;
  }
  return out;
}

// aubio objects analyse the last `window` samples each time `hop` new ones arrive; `centre` is where in
// that buffer the estimate effectively sits. Feeding `lead` zeros first and dropping `skip` outputs makes
// output i describe the signal around sample i·hop.
struct AubioAlignment {
  int skip, lead;
  AubioAlignment(int window, int centre, int hop) {
    const int after = window - centre;  // samples of the buffer after its centre
    skip = (after + hop - 1) / hop - 1;
    lead = (skip + 1) * hop - after;
  }
};

// YIN's difference function integrates over the first half of its buffer, so its estimate belongs to the
// first quarter; yinfft uses the whole buffer.
int pitch_centre(const AudioFeatureConfig& c) {
  return c.pitch_method == "yinfft" ? c.pitch_window / 2 : c.pitch_window / 4;
}

// An aubio object created and destroyed under the planner lock (its constructor plans FFTs).
template <typename T>
using AubioPtr = std::unique_ptr<T, std::function<void(T*)>>;

template <typename Create, typename T>
AubioPtr<T> make_aubio(Create create, void (*destroy)(T*), const std::string& what) {
  T* object;
  {
    std::lock_guard<std::mutex> lock(planner_mutex());
    object = create();
  }
  if (!object) throw Error("aubio could not create " + what);
  return AubioPtr<T>(object, [destroy](T* o) {
    std::lock_guard<std::mutex> lock(planner_mutex());
    destroy(o);
  });
}

const std::set<std::string> kPitchMethods = {"yin", "yinfast", "yinfft"};
const std::set<std::string> kOnsetMethods = {"energy", "hfc", "complex", "phase", "wphase",
                                             "specdiff", "kl", "mkl", "specflux"};

}  // namespace

void AudioFeatureConfig::validate() const {
  auto fail = [](const std::string& field, const std::string& why) {
    throw Error("AudioFeatureConfig." + field + " " + why);
  };
  if (sample_rate < 4000 || sample_rate > 192000) fail("sample_rate", "must be in [4000, 192000] Hz");
  if (hop < 16) fail("hop", "must be ≥ 16 samples");
  if (fft_size < 64 || fft_size > 65536 || (fft_size & (fft_size - 1))) fail("fft_size", "must be a power of two in [64, 65536]");
  if (!(mel_fmax > 0) || mel_fmax > sample_rate / 2.0) fail("mel_fmax", "must be in (0, sample_rate / 2]");
  if (prosody_hop < 1 || hop % prosody_hop != 0) fail("prosody_hop", "must divide hop");
  if (intensity_window < 16) fail("intensity_window", "must be ≥ 16 samples");
  if (!(pitch_floor > 0) || !(pitch_ceiling > pitch_floor) || pitch_ceiling >= sample_rate / 2.0)
    fail("pitch_floor/pitch_ceiling", "must satisfy 0 < floor < ceiling < sample_rate / 2");
  if (!kPitchMethods.count(pitch_method)) fail("pitch_method", "must be yin, yinfast or yinfft, got '" + pitch_method + "'");
  if (pitch_window < prosody_hop || pitch_window < 2.0 * sample_rate / pitch_floor)
    fail("pitch_window", "must cover two periods of pitch_floor and at least one prosody_hop");
  if (!(pitch_tolerance > 0 && pitch_tolerance < 1)) fail("pitch_tolerance", "must be in (0, 1)");
  if (!(silence_db < 0)) fail("silence_db", "must be negative (dBFS)");
  if (!kOnsetMethods.count(onset_method)) fail("onset_method", "unknown aubio onset function '" + onset_method + "'");
  if (onset_hop < 16 || onset_window < onset_hop) fail("onset_window/onset_hop", "need window ≥ hop ≥ 16");
  if (!(onset_threshold > 0)) fail("onset_threshold", "must be positive");
  if (!(onset_min_interval >= 0)) fail("onset_min_interval", "must be ≥ 0");
  if (normalization != "none" && normalization != "span") fail("normalization", "must be none or span, got '" + normalization + "'");
}

nlohmann::json AudioFeatureConfig::to_json() const {
  return {{"sample_rate", sample_rate},         {"hop", hop},
          {"fft_size", fft_size},               {"mel_fmax", mel_fmax},
          {"prosody_hop", prosody_hop},         {"intensity_window", intensity_window},
          {"pitch_floor", pitch_floor},         {"pitch_ceiling", pitch_ceiling},
          {"pitch_method", pitch_method},       {"pitch_window", pitch_window},
          {"pitch_tolerance", pitch_tolerance}, {"silence_db", silence_db},
          {"onset_method", onset_method},       {"onset_window", onset_window},
          {"onset_hop", onset_hop},             {"onset_threshold", onset_threshold},
          {"onset_min_interval", onset_min_interval}, {"wavlm_module", wavlm_module},
          {"normalization", normalization}};
}

AudioFeatureConfig AudioFeatureConfig::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw Error("audio feature config must be a JSON object");
  AudioFeatureConfig c;
  const nlohmann::json defaults = c.to_json();
  for (const auto& [key, value] : j.items()) {
    if (!defaults.contains(key)) throw Error("audio feature config: unknown key '" + key + "'");
    const auto& d = defaults.at(key);
    if (d.is_string() != value.is_string() || (d.is_number() && !value.is_number()))
      throw Error("audio feature config: '" + key + "' has the wrong type");
  }
  try {
    auto get = [&](const char* key, auto& field) {
      if (j.contains(key)) field = j.at(key).get<std::decay_t<decltype(field)>>();
    };
    get("sample_rate", c.sample_rate); get("hop", c.hop); get("fft_size", c.fft_size); get("mel_fmax", c.mel_fmax);
    get("prosody_hop", c.prosody_hop); get("intensity_window", c.intensity_window);
    get("pitch_floor", c.pitch_floor); get("pitch_ceiling", c.pitch_ceiling); get("pitch_method", c.pitch_method);
    get("pitch_window", c.pitch_window); get("pitch_tolerance", c.pitch_tolerance); get("silence_db", c.silence_db);
    get("onset_method", c.onset_method); get("onset_window", c.onset_window); get("onset_hop", c.onset_hop);
    get("onset_threshold", c.onset_threshold); get("onset_min_interval", c.onset_min_interval);
    get("wavlm_module", c.wavlm_module); get("normalization", c.normalization);
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string("audio feature config: ") + e.what());
  }
  c.validate();
  return c;
}

void standardise_speech(float* rows, int count, int dim) {
  if (count <= 0 || dim <= 0) return;
  Eigen::Map<MatrixF> all(rows, count, dim);
  auto spectral = all.leftCols(std::min(dim, kAudioWavlm));
  const Eigen::RowVectorXd mean = spectral.cast<double>().colwise().mean();
  const Eigen::RowVectorXd var = (spectral.cast<double>().rowwise() - mean).array().square().colwise().mean();
  const Eigen::RowVectorXf scale = var.array().sqrt().max(double(kSpeechStdFloor)).inverse().matrix().cast<float>();
  spectral = ((spectral.rowwise() - mean.cast<float>()).array().rowwise() * scale.array()).matrix();
}

MatrixF speech_as_model_sees(const MatrixF& rows, const AudioFeatureConfig& config) {
  MatrixF out = rows;
  if (config.normalization == "span" && out.rows() > 0) {
    standardise_speech(out.data(), int(out.rows()), int(out.cols()));
  }
  return out;
}

int audio_frame_count(size_t samples, int hop) {
  if (hop <= 0) throw Error("audio_frame_count: hop must be positive");
  return int((samples + size_t(hop) - 1) / size_t(hop));
}

PitchTrack track_pitch(const std::vector<float>& x, const AudioFeatureConfig& c) {
  c.validate();
  PitchTrack track;
  track.hop_seconds = double(c.prosody_hop) / c.sample_rate;
  const size_t steps = (x.size() + size_t(c.prosody_hop) - 1) / size_t(c.prosody_hop);
  track.f0_hz.assign(steps, 0.0);
  track.confidence.assign(steps, 0.0);
  if (steps == 0) return track;

  const AubioAlignment align(c.pitch_window, pitch_centre(c), c.prosody_hop);
  const auto guard = make_aubio(
      [&] { return new_aubio_pitch(c.pitch_method.c_str(), uint_t(c.pitch_window), uint_t(c.prosody_hop), uint_t(c.sample_rate)); },
      del_aubio_pitch, "the '" + c.pitch_method + "' pitch tracker");
  aubio_pitch_t* pitch = guard.get();
  aubio_pitch_set_unit(pitch, "Hz");
  aubio_pitch_set_tolerance(pitch, smpl_t(c.pitch_tolerance));
  aubio_pitch_set_silence(pitch, smpl_t(c.silence_db));

  fvec_t* in = new_fvec(uint_t(c.prosody_hop));
  fvec_t* out = new_fvec(1);
  const long total_calls = long(align.skip) + long(steps);
  for (long call = 0; call < total_calls; ++call) {
    const long first = call * c.prosody_hop - align.lead;  // signal index of in->data[0]
    for (int i = 0; i < c.prosody_hop; ++i) {
      const long j = first + i;
      in->data[i] = (j >= 0 && j < long(x.size())) ? x[size_t(j)] : 0.0f;
    }
    aubio_pitch_do(pitch, in, out);
    const long step = call - align.skip;
    if (step < 0) continue;
    const double f0 = out->data[0];
    const double conf = aubio_pitch_get_confidence(pitch);
    track.confidence[size_t(step)] = std::clamp(conf, 0.0, 1.0);
    if (f0 >= c.pitch_floor && f0 <= c.pitch_ceiling) track.f0_hz[size_t(step)] = f0;
  }
  del_fvec(in);
  del_fvec(out);
  return track;
}

std::vector<double> detect_onsets(const std::vector<float>& x, const AudioFeatureConfig& c) {
  c.validate();
  std::vector<double> times;
  if (x.empty()) return times;
  const auto guard = make_aubio(
      [&] { return new_aubio_onset(c.onset_method.c_str(), uint_t(c.onset_window), uint_t(c.onset_hop), uint_t(c.sample_rate)); },
      del_aubio_onset, "the '" + c.onset_method + "' onset detector");
  aubio_onset_t* onset = guard.get();
  aubio_onset_set_threshold(onset, smpl_t(c.onset_threshold));
  aubio_onset_set_silence(onset, smpl_t(c.silence_db));
  aubio_onset_set_minioi_s(onset, smpl_t(c.onset_min_interval));

  fvec_t* in = new_fvec(uint_t(c.onset_hop));
  fvec_t* out = new_fvec(1);
  // Trailing zeros flush the detector's look-ahead so an onset near the end is still reported.
  const size_t padded = x.size() + size_t(c.onset_window) + size_t(5 * c.onset_hop);
  for (size_t first = 0; first < padded; first += size_t(c.onset_hop)) {
    for (int i = 0; i < c.onset_hop; ++i) {
      const size_t j = first + size_t(i);
      in->data[i] = j < x.size() ? x[j] : 0.0f;
    }
    aubio_onset_do(onset, in, out);
    if (out->data[0] > 0) {
      const double t = double(aubio_onset_get_last(onset)) / c.sample_rate;
      if (t * c.sample_rate < double(x.size())) times.push_back(t);
    }
  }
  del_fvec(in);
  del_fvec(out);
  return times;
}

MatrixF compute_audio_features(const std::vector<float>& x, const AudioFeatureConfig& c, const AudioProgress& progress,
                               const std::atomic<bool>* cancel) {
  c.validate();
  const int frames = audio_frame_count(x.size(), c.hop);
  MatrixF f = MatrixF::Zero(frames, kAudioFeatureDim);
  if (frames == 0) return f;

  // Spectral part: one Hann-windowed FFT centred on each frame.
  const Matrix mel = mel_filterbank(c.sample_rate, c.fft_size, kAudioMelCount, c.mel_fmax);
  const Matrix dct = dct_matrix(kAudioMfccCount, kAudioMelCount);
  const std::vector<double> window = hann(c.fft_size);
  FftwPlan fft(c.fft_size);
  Eigen::VectorXd power(c.fft_size / 2 + 1);
  for (int k = 0; k < frames; ++k) {
    if (k % 256 == 0) {
      check_cancel(cancel);
      if (progress) progress(0.6 * k / frames);
    }
    centred_window(x, long(k) * c.hop, c.fft_size, fft.in);
    for (int i = 0; i < c.fft_size; ++i) fft.in[i] = float(fft.in[i] * window[size_t(i)]);
    fftwf_execute(fft.plan);
    for (int b = 0; b < power.size(); ++b)
      power[b] = double(fft.out[b][0]) * fft.out[b][0] + double(fft.out[b][1]) * fft.out[b][1];
    const Eigen::VectorXd bands = mel * power;
    Eigen::VectorXd db(kAudioMelCount);
    for (int b = 0; b < kAudioMelCount; ++b) {
      f(k, kAudioLogMel + b) = float(std::log(bands[b] + 1e-10));
      db[b] = 10.0 * std::log10(std::max(bands[b], 1e-10));
    }
    const Eigen::VectorXd mfcc = dct * db;
    for (int m = 0; m < kAudioMfccCount; ++m) f(k, kAudioMfcc + m) = float(mfcc[m]);
  }

  // Prosody at 100 Hz, compressed and differentiated there, then averaged over each frame's sub-steps.
  check_cancel(cancel);
  const PitchTrack pitch = track_pitch(x, c);
  if (progress) progress(0.8);
  check_cancel(cancel);
  const size_t steps = pitch.f0_hz.size();
  const std::vector<double> intensity = intensity_db(x, c, steps);
  const double step_ms = 1000.0 * c.prosody_hop / c.sample_rate;
  std::vector<double> energy(steps), pitch_n(steps), d_energy(steps, 0.0), d_pitch(steps, 0.0);
  for (size_t s = 0; s < steps; ++s) {
    energy[s] = std::max(std::log(std::max(intensity[s], 1e-5)) - 3.0, 0.0);
    pitch_n[s] = std::max(std::log(pitch.f0_hz[s] + 1.0) - 4.0, 0.0);
    if (s > 0) {
      d_energy[s] = (energy[s] - energy[s - 1]) / step_ms;
      d_pitch[s] = (pitch_n[s] - pitch_n[s - 1]) / step_ms;
    }
  }
  const int per_frame = c.hop / c.prosody_hop;
  for (int k = 0; k < frames; ++k) {
    // Sub-steps whose centres lie in [k·hop − hop/2, k·hop + hop/2).
    const long first = long(std::ceil((double(k) * c.hop - c.hop / 2.0) / c.prosody_hop));
    double sums[4] = {0, 0, 0, 0};
    int n = 0;
    for (long s = first; s < first + per_frame; ++s) {
      if (s < 0 || s >= long(steps)) continue;
      sums[0] += energy[size_t(s)];
      sums[1] += d_energy[size_t(s)];
      sums[2] += pitch_n[size_t(s)];
      sums[3] += d_pitch[size_t(s)];
      ++n;
    }
    if (n == 0) continue;
    f(k, kAudioEnergy) = float(sums[0] / n);
    f(k, kAudioDeltaEnergy) = float(sums[1] / n);
    f(k, kAudioPitch) = float(sums[2] / n);
    f(k, kAudioDeltaPitch) = float(sums[3] / n);
  }

  check_cancel(cancel);
  for (double t : detect_onsets(x, c)) {
    const long k = std::lround(t * c.sample_rate / c.hop);
    if (k >= 0 && k < frames) f(k, kAudioOnset) = 1.0f;
  }
  if (progress) progress(1.0);
  return f;
}

MatrixF audio_features_from_file(const std::string& path, const AudioFeatureConfig& config,
                                 const AudioDecodeOptions& decode, const AudioProgress& progress,
                                 const std::atomic<bool>* cancel) {
  config.validate();
  AudioDecodeOptions options = decode;
  options.target_rate = config.sample_rate;
  const DecodedAudio audio =
      decode_audio(path, options, [&](double p) { if (progress) progress(0.3 * p); }, cancel);
  return compute_audio_features(audio.samples, config, [&](double p) { if (progress) progress(0.3 + 0.7 * p); },
                                cancel);
}

}  // namespace ft
