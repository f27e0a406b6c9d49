#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "freetalker/conditions/audio_decode.h"
#include "path_convert.h"

namespace py = pybind11;

void bind_audio_decode(py::module_& m) {
  m.def(
      "decode_audio",
      [](const ft::py_convert::InputFile& file, int target_rate, double max_seconds) {
        ft::AudioDecodeOptions options;
        options.target_rate = target_rate;
        options.max_seconds = max_seconds;
        ft::DecodedAudio audio;
        {
          py::gil_scoped_release release;
          audio = ft::decode_audio(file.path, options);
        }
        py::array_t<float> samples(static_cast<py::ssize_t>(audio.samples.size()));
        std::copy(audio.samples.begin(), audio.samples.end(), samples.mutable_data());
        py::dict info;
        info["sample_rate"] = audio.sample_rate;
        info["source_rate"] = audio.source_rate;
        info["source_channels"] = audio.source_channels;
        info["source_format"] = audio.source_format;
        info["seconds"] = audio.seconds();
        return py::make_tuple(samples, info);
      },
      py::arg("path"), py::arg("target_rate") = 16000, py::arg("max_seconds") = 3600.0,
      "Decode an audio file (WAV/FLAC/OGG/AIFF…) to mono float32 at target_rate (0 = the file's rate).\n"
      "Returns (samples, info). Raises FileNotFoundError / PermissionError for a missing or unreadable file,\n"
      "ValueError naming the file for empty, damaged, non-finite or over-long audio.");
  m.def(
      "resample_audio",
      [](py::array_t<float, py::array::c_style | py::array::forcecast> samples, int from_rate, int to_rate) {
        std::vector<float> in(samples.data(), samples.data() + samples.size()), out;
        {
          py::gil_scoped_release release;
          out = ft::resample_audio(in, from_rate, to_rate);
        }
        py::array_t<float> result(static_cast<py::ssize_t>(out.size()));
        std::copy(out.begin(), out.end(), result.mutable_data());
        return result;
      },
      py::arg("samples"), py::arg("from_rate"), py::arg("to_rate"), "High-quality (libsoxr) resampling of mono samples");
}
