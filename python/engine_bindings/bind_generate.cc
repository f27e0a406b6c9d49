#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <memory>

#include "freetalker/engine/generate.h"
#include "freetalker/motion/rotations.h"
#include "freetalker/timeline/timeline.h"
#include "path_convert.h"
#include "timeline_convert.h"
#include "value_convert.h"

namespace py = pybind11;

namespace {

// A flag Python code (another thread, a UI's Esc key) sets to stop a running generate().
struct CancelFlag {
  std::atomic<bool> value{false};
};

py::array_t<double> matrix(const ft::Matrix& m, std::vector<py::ssize_t> shape) {
  py::array_t<double> out(shape);
  std::copy(m.data(), m.data() + m.size(), out.mutable_data());
  return out;
}

}  // namespace

void bind_generate(py::module_& m) {
  py::class_<CancelFlag, std::shared_ptr<CancelFlag>>(m, "CancelFlag", "Set it to stop a running generate()")
      .def(py::init<>())
      .def("set", [](CancelFlag& f) { f.value = true; })
      .def("clear", [](CancelFlag& f) { f.value = false; })
      .def("is_set", [](const CancelFlag& f) { return f.value.load(); });
  m.def(
      "generate",
      [](const py::object& timeline, const ft::py_convert::PathText& model, int steps, const std::string& method,
         const py::object& seed, int max_batch, int threads, const std::string& device, bool second_take,
         const py::object& progress, std::shared_ptr<CancelFlag> cancel, const ft::py_convert::PathText& base_dir) {
        const ft::Timeline t = ft::py_convert::timeline_from_python(timeline, base_dir.path);
        ft::GenerateConfig config;
        config.model = model.path;
        config.steps = steps;
        config.method = method;
        if (!seed.is_none()) config.seed = ft::py_convert::seed_from_python(seed);
        config.max_batch = max_batch;
        config.threads = threads;
        config.device = device;
        config.second_take = second_take;
        std::function<void(const ft::GenerateProgress&)> report;
        if (!progress.is_none())
          report = [progress](const ft::GenerateProgress& p) {
            py::gil_scoped_acquire gil;
            progress(p.stage, p.fraction);
          };
        ft::GeneratedMotion motion;
        {
          py::gil_scoped_release release;
          motion = ft::generate(t, config, report, cancel ? &cancel->value : nullptr);
        }
        const auto frames = py::ssize_t(motion.clip.frames()), joints = py::ssize_t(motion.clip.joints());
        py::dict out;
        out["fps"] = motion.fps;
        out["rotations"] = matrix(motion.clip.rotations, {frames, joints, 4});
        out["translation"] = matrix(motion.clip.translation, {frames, 3});
        out["poses"] = matrix(ft::axis_angles_from_quats(motion.clip.rotations), {frames, joints * 3});
        out["joints"] = matrix(motion.positions, {frames, joints, 3});
        out["segment"] = py::array_t<int>(py::ssize_t(motion.frame_segment.size()), motion.frame_segment.data());
        out["transitions"] = motion.transitions;
        out["report"] = py::module_::import("json").attr("loads")(motion.report.dump());
        return out;
      },
      py::arg("timeline"), py::arg("model") = ft::py_convert::PathText{}, py::arg("steps") = 50, py::arg("method") = "ddpm",
      py::arg("seed") = py::none(), py::arg("max_batch") = 8, py::arg("threads") = 0, py::arg("device") = "cpu",
      py::arg("second_take") = true, py::arg("progress") = py::none(), py::arg("cancel") = nullptr,
      py::arg("base_dir") = ft::py_convert::PathText{},
      "Generate a motion for a timeline (path or dict). Returns dict(fps, rotations (T, 55, 4) wxyz,\n"
      "translation (T, 3), poses (T, 165) axis-angle, joints (T, 55, 3), segment (T,), transitions (seconds\n"
      "where clips hand over), report).\n"
      "progress(stage, fraction) is called from the worker; set a CancelFlag to stop (KeyboardInterrupt).\n"
      "The GIL is released while it runs.");
}
