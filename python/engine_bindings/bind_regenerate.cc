#include <pybind11/functional.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>

#include "freetalker/engine/regenerate.h"
#include "freetalker/timeline/timeline.h"
#include "generated_convert.h"
#include "path_convert.h"
#include "timeline_convert.h"

namespace py = pybind11;
using ft::py_convert::CancelFlag;

void bind_regenerate(py::module_& m) {
  m.def(
      "regenerate",
      [](const py::object& timeline, const py::dict& base, const std::vector<int>& segments,
         const ft::py_convert::PathText& model, int steps, const std::string& method, double eta, double smoothing, double speech_smoothing, double speech_guidance, const py::object& seed, int max_batch,
         int threads, const std::string& device, bool second_take, bool foot_planting, int text_guidance_from, const py::object& progress,
         std::shared_ptr<CancelFlag> cancel, const ft::py_convert::PathText& base_dir) {
        const ft::Timeline t = ft::py_convert::timeline_from_python(timeline, base_dir.path);
        const ft::GeneratedMotion earlier = ft::py_convert::motion_from_dict(base);
        const ft::GenerateConfig config =
            ft::py_convert::generate_config(model, steps, method, eta, smoothing, speech_smoothing, speech_guidance, seed, max_batch, threads, device, second_take, foot_planting, text_guidance_from);
        const auto report = ft::py_convert::progress_callback(progress);
        ft::GeneratedMotion motion;
        {
          py::gil_scoped_release release;
          motion = ft::regenerate(t, config, earlier, segments, report, cancel ? &cancel->value : nullptr);
        }
        return ft::py_convert::motion_to_dict(motion);
      },
      py::arg("timeline"), py::arg("base"), py::arg("segments"), py::arg("model") = ft::py_convert::PathText{},
      py::arg("steps") = 50, py::arg("method") = "ddpm", py::arg("eta") = 0.0, py::arg("smoothing") = ft::GenerateConfig{}.smoothing,
      py::arg("speech_smoothing") = ft::GenerateConfig{}.speech_smoothing, py::arg("speech_guidance") = ft::GenerateConfig{}.speech_guidance, py::arg("seed") = py::none(), py::arg("max_batch") = 8,
      py::arg("threads") = 0, py::arg("device") = "cpu", py::arg("second_take") = true, py::arg("foot_planting") = ft::GenerateConfig{}.foot_planting,
      py::arg("text_guidance_from") = ft::GenerateConfig{}.text_guidance_from, py::arg("progress") = py::none(),
      py::arg("cancel") = nullptr, py::arg("base_dir") = ft::py_convert::PathText{},
      "Sample the timeline's segments (JSON positions) again and keep the rest of `base` (the dict an earlier\n"
      "generate returned): every frame outside the segments and their 1-s transitions is bit-identical to\n"
      "the base. Returns generate's dict; report['regenerated'] names the segments and the frame spans that\n"
      "changed. A base of another layout (fps, duration, segments) is an error naming the mismatch.");
}
