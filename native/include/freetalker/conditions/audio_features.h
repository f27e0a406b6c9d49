// Speech → the 1133 audio features per 20 fps motion frame (DESIGN §6, DESIGN notes §3).
//
//   ft::AudioFeatureConfig cfg;                                  // 16 kHz, hop 800 = exactly 20 fps
//   ft::MatrixF feats = ft::audio_features_from_file("talk.wav", cfg);   // T × 1133 float32
//   ft::DecodedAudio a = ft::decode_audio("talk.wav");
//   ft::MatrixF same = ft::compute_audio_features(a.samples, cfg);      // from 16 kHz mono samples
//   ft::PitchTrack f0 = ft::track_pitch(a.samples, cfg);                // 100 Hz f0 in Hz, 0 = unvoiced
//   std::vector<double> t = ft::detect_onsets(a.samples, cfg);          // onset times in seconds
//
// Frame k is centred on sample k·hop (time k / 20 s, the time of motion frame k) and there is one frame
// per hop whose centre lies in the signal: T = ceil(N / hop). Because the hop is an exact number of
// samples no drift accumulates over a long talk (unlike the official 30 fps grid + interpolation).
// Every column depends only on the audio near its frame (no whole-file normalisation), so the features
// of a slice of a file equal the matching rows of the whole file's features away from the slice's edges
// (1 s is plenty), provided the slice starts on a step of every analysis grid: a multiple of
// lcm(hop, onset_hop, prosody_hop) samples (0.4 s by default), else onsets land a 256-sample hop apart.
//
// Layout (kAudio* below): MFCC 40 from 64 Slaney mel bands (dB, DCT-II ortho); log-mel 64 (ln(power +
// 1e-10)); energy, Δenergy, pitch, Δpitch as the official log compression — energy_n = max(ln I − 3, 0)
// with I the intensity in dB re 2·10⁻⁵, pitch_n = max(ln(f0 + 1) − 4, 0) — computed at 100 Hz, the
// deltas per millisecond, then averaged over the 5 sub-steps of the frame; 1024 WavLM slots (zeros here:
// the engine's wavlm.h fills them from a TorchScript module); onset = 1 where an onset falls in the frame.
// Silence gives exact zeros in energy, Δenergy, pitch, Δpitch and onset.
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "freetalker/base/types.h"
#include "freetalker/conditions/audio_decode.h"

namespace ft {

constexpr int kAudioFeatureDim = 1133;
constexpr int kAudioMfcc = 0, kAudioMfccCount = 40;
constexpr int kAudioLogMel = 40, kAudioMelCount = 64;
constexpr int kAudioEnergy = 104, kAudioDeltaEnergy = 105, kAudioPitch = 106, kAudioDeltaPitch = 107;
constexpr int kAudioWavlm = 108, kAudioWavlmCount = 1024;
constexpr int kAudioOnset = 1132;

struct AudioFeatureConfig {
  int sample_rate = 16000;
  int hop = 800;                  // samples per feature frame: 16000 / 800 = 20 fps
  int fft_size = 2048;            // spectrum window (128 ms), Hann, centred on the frame
  double mel_fmax = 8000.0;       // Hz; mel bands span [0, mel_fmax]
  int prosody_hop = 160;          // 100 Hz sub-steps for intensity and pitch; must divide hop
  int intensity_window = 512;     // samples (32 ms = 3.2 / 100 Hz, Praat's default for intensity)
  double pitch_floor = 75.0;      // Hz, Praat's defaults
  double pitch_ceiling = 600.0;
  // aubio's yinfast (exact YIN computed with FFTs): exact on pure tones, and on BEAT speech its median
  // error against Praat is 0.4 % (docs/AUDIO.md). yinfft is biased low tones (+3.8 % at 90 Hz).
  std::string pitch_method = "yinfast";  // yinfast, yin, yinfft
  int pitch_window = 1024;        // samples (64 ms ≥ 4 periods of the floor)
  double pitch_tolerance = 0.15;  // YIN's aperiodicity threshold (for yinfft ~0.7 is usual)
  double silence_db = -60.0;      // below this level (dBFS) no pitch and no onset
  std::string onset_method = "hfc";  // aubio onset function (the official code uses essentia's hfc)
  int onset_window = 1024;
  int onset_hop = 256;
  double onset_threshold = 0.3;   // aubio peak-picking threshold
  double onset_min_interval = 0.05;  // seconds between two onsets
  // A WavLM-Large TorchScript module (DESIGN §6) for slots [108, 1132); empty = zeros. Only the engine reads
  // it (core features never load torch); relative paths resolve against the model file's folder.
  std::string wavlm_module;
  // How the model sees the features (set by the trainer, stored in the model; a dataset keeps "none"):
  // "none" = as computed; "span" = standardise_speech() over the rows the model is conditioned on
  // together (a training window, a segment's audio span), which removes the recording chain's gain and
  // spectral tilt and the speaker's pitch range, so the model cannot tell voices apart by them.
  std::string normalization = "none";

  void validate() const;  // throws ft::Error naming the bad field
  nlohmann::json to_json() const;
  static AudioFeatureConfig from_json(const nlohmann::json& j);  // missing keys = defaults; unknown = error
};

// Per-span standardisation of the spectral and prosody columns [0, kAudioWavlm): each to mean 0 and
// std 1 over `rows` (std floored at kSpeechStdFloor, so a silent span stays exactly 0). WavLM slots and
// the onset flag are left as they are. `rows` points at `count` row-major rows of `dim` values (a
// narrower layout standardises its first min(dim, kAudioWavlm) columns).
constexpr float kSpeechStdFloor = 1e-4f;
void standardise_speech(float* rows, int count, int dim = kAudioFeatureDim);
// standardise_speech on a copy when `config.normalization` is "span", else the rows unchanged.
MatrixF speech_as_model_sees(const MatrixF& rows, const AudioFeatureConfig& config);

// T = ceil(samples / hop): the number of feature rows for a signal.
int audio_frame_count(size_t samples, int hop);

struct PitchTrack {
  double hop_seconds = 0.01;      // sub-step i is centred at i · hop_seconds
  std::vector<double> f0_hz;      // 0 = unvoiced or silent
  std::vector<double> confidence; // aubio's confidence for the estimate, in [0, 1]
};

// `samples` are mono at cfg.sample_rate (decode_audio gives that). progress(fraction), cancel → ft::Cancelled.
MatrixF compute_audio_features(const std::vector<float>& samples, const AudioFeatureConfig& config = {},
                               const AudioProgress& progress = {}, const std::atomic<bool>* cancel = nullptr);
MatrixF audio_features_from_file(const std::string& path, const AudioFeatureConfig& config = {},
                                 const AudioDecodeOptions& decode = {}, const AudioProgress& progress = {},
                                 const std::atomic<bool>* cancel = nullptr);

PitchTrack track_pitch(const std::vector<float>& samples, const AudioFeatureConfig& config = {});
std::vector<double> detect_onsets(const std::vector<float>& samples, const AudioFeatureConfig& config = {});

}  // namespace ft
