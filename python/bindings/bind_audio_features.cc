#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "freetalker/base/error.h"
#include "freetalker/conditions/audio_features.h"
#include "path_convert.h"
#include "value_convert.h"

namespace py = pybind11;

namespace {

using Samples = py::array_t<float, py::array::c_style | py::array::forcecast>;

// A dict of AudioFeatureConfig fields (None = defaults) through the same validation as JSON files.
ft::AudioFeatureConfig config_from(const py::object& config) {
  if (config.is_none()) return {};
  return ft::AudioFeatureConfig::from_json(ft::py_convert::json_from_python(config, "audio feature config"));
}

py::dict config_to_dict(const ft::AudioFeatureConfig& c) {
  return py::module_::import("json").attr("loads")(c.to_json().dump());
}

std::vector<float> samples_at(const py::object& samples, int sample_rate, const ft::AudioFeatureConfig& config) {
  // Text is never samples: a path here (or bytes, which numpy would read as numbers) is a mistake.
  if (ft::py_convert::looks_like_path(samples))
    throw ft::Error("samples: expected a 1-D array of mono samples, got " + py::repr(samples).cast<std::string>());
  Samples a = Samples::ensure(samples);
  if (!a || a.ndim() != 1) throw ft::Error("samples: expected a 1-D array of mono samples");
  std::vector<float> x(a.data(), a.data() + a.size());
  for (size_t i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i])) throw ft::Error("samples: sample " + std::to_string(i) + " is not finite");
  if (sample_rate != config.sample_rate) {
    py::gil_scoped_release release;
    x = ft::resample_audio(x, sample_rate, config.sample_rate);
  }
  return x;
}

py::array_t<float> to_array(const ft::MatrixF& f) {
  py::array_t<float> out({static_cast<py::ssize_t>(f.rows()), static_cast<py::ssize_t>(f.cols())});
  std::copy(f.data(), f.data() + f.size(), out.mutable_data());
  return out;
}

// Progress from a worker thread back into Python: take the GIL only for the call.
ft::AudioProgress python_progress(const py::object& callback) {
  if (callback.is_none()) return {};
  return [callback](double fraction) {
    py::gil_scoped_acquire gil;
    callback(fraction);
  };
}

}  // namespace

void bind_audio_features(py::module_& m) {
  m.attr("AUDIO_FEATURE_DIM") = ft::kAudioFeatureDim;
  py::dict layout;
  layout["mfcc"] = py::make_tuple(ft::kAudioMfcc, ft::kAudioMfcc + ft::kAudioMfccCount);
  layout["log_mel"] = py::make_tuple(ft::kAudioLogMel, ft::kAudioLogMel + ft::kAudioMelCount);
  layout["energy"] = ft::kAudioEnergy;
  layout["delta_energy"] = ft::kAudioDeltaEnergy;
  layout["pitch"] = ft::kAudioPitch;
  layout["delta_pitch"] = ft::kAudioDeltaPitch;
  layout["wavlm"] = py::make_tuple(ft::kAudioWavlm, ft::kAudioWavlm + ft::kAudioWavlmCount);
  layout["onset"] = ft::kAudioOnset;
  m.attr("AUDIO_FEATURE_LAYOUT") = layout;

  m.def("audio_feature_config", [](const py::object& overrides) { return config_to_dict(config_from(overrides)); },
        py::arg("overrides") = py::none(), "The audio feature settings (defaults, or validated overrides) as a dict");
  m.def(
      "audio_features",
      [](const py::object& source, int sample_rate, const py::object& config, const py::object& progress) {
        const ft::AudioFeatureConfig c = config_from(config);
        if (!c.wavlm_module.empty())
          throw ft::Error("audio_features: wavlm_module needs the torch engine; the Python core module leaves the "
                          "WavLM slots zero (use `freetalker audio --wavlm`)");
        const ft::AudioProgress report = python_progress(progress);
        ft::MatrixF f;
        if (ft::py_convert::looks_like_path(source)) {  // bytes too, to be refused there, never read as samples
          const std::string path = ft::py_convert::input_file(source, "audio file");
          py::gil_scoped_release release;
          f = ft::audio_features_from_file(path, c, {}, report);
        } else {
          const std::vector<float> x = samples_at(source, sample_rate, c);
          py::gil_scoped_release release;
          f = ft::compute_audio_features(x, c, report);
        }
        return to_array(f);
      },
      py::arg("source"), py::arg("sample_rate") = 16000, py::arg("config") = py::none(), py::arg("progress") = py::none(),
      "Speech → float32 [ceil(seconds × 20), 1133] features (DESIGN §6). `source` is an audio file path or a 1-D\n"
      "array of mono samples at `sample_rate`. `progress(fraction)` is called from the worker (GIL released).");
  m.def(
      "track_pitch",
      [](const py::object& samples, int sample_rate, const py::object& config) {
        const ft::AudioFeatureConfig c = config_from(config);
        const std::vector<float> x = samples_at(samples, sample_rate, c);
        ft::PitchTrack t;
        {
          py::gil_scoped_release release;
          t = ft::track_pitch(x, c);
        }
        py::array_t<double> times(static_cast<py::ssize_t>(t.f0_hz.size())), f0(times.size()), conf(times.size());
        for (size_t i = 0; i < t.f0_hz.size(); ++i) {
          times.mutable_data()[i] = double(i) * t.hop_seconds;
          f0.mutable_data()[i] = t.f0_hz[i];
          conf.mutable_data()[i] = t.confidence[i];
        }
        py::dict out;
        out["time"] = times;
        out["f0_hz"] = f0;
        out["confidence"] = conf;
        return out;
      },
      py::arg("samples"), py::arg("sample_rate") = 16000, py::arg("config") = py::none(),
      "100 Hz pitch track: dict(time, f0_hz (0 = unvoiced), confidence)");
  m.def(
      "detect_onsets",
      [](const py::object& samples, int sample_rate, const py::object& config) {
        const ft::AudioFeatureConfig c = config_from(config);
        const std::vector<float> x = samples_at(samples, sample_rate, c);
        std::vector<double> t;
        {
          py::gil_scoped_release release;
          t = ft::detect_onsets(x, c);
        }
        py::array_t<double> out(static_cast<py::ssize_t>(t.size()));
        std::copy(t.begin(), t.end(), out.mutable_data());
        return out;
      },
      py::arg("samples"), py::arg("sample_rate") = 16000, py::arg("config") = py::none(), "Onset times in seconds (aubio)");
}
