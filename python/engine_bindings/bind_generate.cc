#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>

#include "freetalker/engine/generate.h"
#include "freetalker/timeline/timeline.h"
#include "generated_convert.h"
#include "path_convert.h"
#include "timeline_convert.h"

namespace py = pybind11;
using ft::py_convert::CancelFlag;

void bind_generate(py::module_& m) {
  py::class_<CancelFlag, std::shared_ptr<CancelFlag>>(m, "CancelFlag", "Set it to stop a running generate()")
      .def(py::init<>())
      .def("set", [](CancelFlag& f) { f.value = true; })
      .def("clear", [](CancelFlag& f) { f.value = false; })
      .def("is_set", [](const CancelFlag& f) { return f.value.load(); });
  m.def(
      "generate",
      [](const py::object& timeline, const ft::py_convert::PathText& model, int steps, const std::string& method, double eta, double smoothing, double speech_smoothing, double speech_guidance,
         const py::object& seed, int max_batch, int threads, const std::string& device, bool second_take, bool foot_planting, int text_guidance_from,
         const py::object& progress, std::shared_ptr<CancelFlag> cancel, const ft::py_convert::PathText& base_dir) {
        const ft::Timeline t = ft::py_convert::timeline_from_python(timeline, base_dir.path);
        const ft::GenerateConfig config =
            ft::py_convert::generate_config(model, steps, method, eta, smoothing, speech_smoothing, speech_guidance, seed, max_batch, threads, device, second_take, foot_planting, text_guidance_from);
        const auto report = ft::py_convert::progress_callback(progress);
        ft::GeneratedMotion motion;
        {
          py::gil_scoped_release release;
          motion = ft::generate(t, config, report, cancel ? &cancel->value : nullptr);
        }
        return ft::py_convert::motion_to_dict(motion);
      },
      py::arg("timeline"), py::arg("model") = ft::py_convert::PathText{}, py::arg("steps") = 50, py::arg("method") = "ddpm", py::arg("eta") = 0.0, py::arg("smoothing") = ft::GenerateConfig{}.smoothing,
      py::arg("speech_smoothing") = ft::GenerateConfig{}.speech_smoothing, py::arg("speech_guidance") = ft::GenerateConfig{}.speech_guidance,
      py::arg("seed") = py::none(), py::arg("max_batch") = 8, py::arg("threads") = 0, py::arg("device") = "cpu",
      py::arg("second_take") = true, py::arg("foot_planting") = ft::GenerateConfig{}.foot_planting,
      py::arg("text_guidance_from") = ft::GenerateConfig{}.text_guidance_from, py::arg("progress") = py::none(), py::arg("cancel") = nullptr,
      py::arg("base_dir") = ft::py_convert::PathText{},
      "Generate a motion for a timeline (path or dict). Returns dict(fps, rotations (T, 55, 4) wxyz,\n"
      "translation (T, 3), poses (T, 165) axis-angle, joints (T, 55, 3), segment (T,), transitions (seconds\n"
      "where clips hand over), features (model frames at 20 fps, 659) float32, report).\n"
      "progress(stage, fraction) is called from the worker; set a CancelFlag to stop (KeyboardInterrupt).\n"
      "The GIL is released while it runs.");
}
