// freetalker audio IN --out feats.npy [--config audio.json] [--wavlm MODULE.pt] [--pitch pitch.csv]
// Speech → the 1133 audio features per 20 fps frame (DESIGN §6); the WavLM slots need the torch engine.
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "freetalker/base/constants.h"
#include "freetalker/base/error.h"
#include "freetalker/conditions/audio_features.h"
#include "freetalker/base/file_checks.h"
#include "freetalker/io/npy.h"
#include "output_set.h"
#ifdef FT_HAVE_ENGINE
#include "freetalker/engine/wavlm.h"
#endif

namespace ft::cli {
namespace {

AudioFeatureConfig read_config(const std::string& path) {
  if (path.empty()) return {};
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot read the audio feature config (" + os_error_text(errno) + ")");
  try {
    return AudioFeatureConfig::from_json(nlohmann::json::parse(in));
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": not valid JSON: " + e.what());
  } catch (const Error& e) {
    throw Error(path + ": " + e.what());
  }
}

// One line that rewrites itself: "decoding + features  63%".
void show_progress(double fraction) {
  static int last = -1;
  const int percent = int(fraction * 100.0);
  if (percent == last) return;
  last = percent;
  std::fprintf(stderr, "\raudio features %3d%%%s", percent, percent >= 100 ? "\n" : "");
}

}  // namespace

void add_audio_command(CLI::App& app) {
  struct Options {
    std::string input, output, config, wavlm, pitch;
    bool quiet = false;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("audio", "Compute the 1133-d speech features (20 fps) of an audio file");
  sub->add_option("input", opt->input, "speech audio: WAV, FLAC, OGG, AIFF… any rate, any channels")->required();
  sub->add_option("--out,-o", opt->output, "output .npy, T × 1133 float32 (T = ceil(seconds × 20))")->required();
  sub->add_option("--config", opt->config, "JSON with AudioFeatureConfig fields (docs/AUDIO.md); defaults otherwise");
  sub->add_option("--wavlm", opt->wavlm, "WavLM-Large TorchScript module for slots 108–1131 (else zeros)");
  sub->add_option("--pitch", opt->pitch, "also write the 100 Hz pitch track as CSV: time_s,f0_hz,confidence");
  sub->add_flag("--quiet,-q", opt->quiet, "no progress on stderr");
  sub->callback([opt] {
    OutputSet outputs({opt->input, opt->config, opt->wavlm});
    outputs.add(opt->output, {".npy"}, "--out");
    if (!opt->pitch.empty()) outputs.add(opt->pitch, {".csv"}, "--pitch");
    AudioFeatureConfig config = read_config(opt->config);
    if (!opt->wavlm.empty()) config.wavlm_module = opt->wavlm;
    const AudioProgress progress = opt->quiet ? AudioProgress{} : AudioProgress(show_progress);
    const auto part = [&](double from, double span) {
      return [=, &progress](double p) { if (progress) progress(from + span * p); };
    };
#ifdef FT_HAVE_ENGINE
    // Loaded first so a wrong module path fails before the audio is decoded.
    std::unique_ptr<WavlmModule> wavlm;
    if (!config.wavlm_module.empty()) {
      if (config.sample_rate != WavlmModule::kSampleRate) throw Error("--wavlm needs the 16 kHz sample_rate");
      wavlm = std::make_unique<WavlmModule>(WavlmModule::load(config.wavlm_module));
    }
#else
    if (!config.wavlm_module.empty()) throw Error("--wavlm needs a build with the libtorch engine (FT_WITH_TORCH=ON)");
#endif
    // Decoded once: the features, the optional WavLM slots and the pitch CSV all read these samples.
    AudioDecodeOptions decode;
    decode.target_rate = config.sample_rate;
    const DecodedAudio audio = decode_audio(opt->input, decode, part(0.0, 0.2));
    if (const std::string note = narrow_band_note(audio.source_rate); !note.empty())
      std::fprintf(stderr, "%sfreetalker: warning: %s: %s\n", opt->quiet ? "" : "\n", opt->input.c_str(), note.c_str());
    const std::vector<float>& samples = audio.samples;
    MatrixF features = compute_audio_features(samples, config, part(0.2, config.wavlm_module.empty() ? 0.8 : 0.3));
#ifdef FT_HAVE_ENGINE
    if (wavlm) wavlm->fill(features, samples, config.hop, part(0.5, 0.5));
#endif
    const PitchTrack track = opt->pitch.empty() ? PitchTrack{} : track_pitch(samples, config);
    outputs.write_all([&](const std::string& target, const std::string& temporary) {
      if (target == opt->output) return write_npy(temporary, NpyArray::from_matrix(features.cast<double>(), NpyDType::f32));
      std::ofstream out(temporary);
      out << "time_s,f0_hz,confidence\n";
      for (size_t i = 0; i < track.f0_hz.size(); ++i)
        out << i * track.hop_seconds << ',' << track.f0_hz[i] << ',' << track.confidence[i] << '\n';
      if (!out.flush()) throw Error(target + ": cannot write (" + os_error_text(errno) + ")");
    });
    int onsets = 0, voiced = 0;
    for (int k = 0; k < features.rows(); ++k) {
      onsets += features(k, kAudioOnset) > 0;
      voiced += features(k, kAudioPitch) > 0;
    }
    std::printf("%s: %.2f s -> %s: %ld × %d features (%d onsets, %d voiced frames%s)\n", opt->input.c_str(),
                features.rows() / double(kModelFps), opt->output.c_str(), long(features.rows()), kAudioFeatureDim, onsets, voiced,
                config.wavlm_module.empty() ? ", WavLM slots zero" : ", WavLM filled");
  });
}

}  // namespace ft::cli
