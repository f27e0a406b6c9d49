#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "freetalker/motion/foot_planting.h"
#include "freetalker/motion/motion_features.h"
#include "numpy_convert.h"

namespace py = pybind11;
using namespace ft::py_convert;

void bind_foot_planting(py::module_& m) {
  py::class_<ft::FootPlantingConfig>(m, "FootPlantingConfig", "When a foot counts as planted (motion/foot_planting.h)")
      .def(py::init<>())
      .def_readwrite("contact_height", &ft::FootPlantingConfig::contact_height, "m above the joint's rest height over the floor")
      .def_readwrite("max_slip_speed", &ft::FootPlantingConfig::max_slip_speed, "m/s: faster is a swinging foot")
      .def_readwrite("smoothing_frames", &ft::FootPlantingConfig::smoothing_frames, "σ of the Gaussian over the corrections");
  m.def(
      "plant_feet",
      [](const ft::Skeleton& s, const Array& features, double fps, const ft::FootPlantingConfig& config) {
        if (features.ndim() != 2) throw ft::Error("features: expected (rows, 659)");
        ft::Matrix f = with_trailing(features, {ft::FeatureLayout::kDim}, "features");
        ft::FootPlantingStats stats;
        {
          py::gil_scoped_release release;
          ft::FootPlanting planting(s, fps, config);
          stats = ft::plant_feet(planting, f);
        }
        py::dict report;
        report["steps"] = stats.steps;
        report["planted_steps"] = stats.planted_steps;
        report["mean_slip_mm"] = stats.mean_slip_mm;
        return py::make_tuple(to_array(f, {f.rows(), f.cols()}), report);
      },
      py::arg("skeleton"), py::arg("features"), py::arg("fps") = 20.0, py::arg("config") = ft::FootPlantingConfig{},
      "De-normalised (rows, 659) features → (the same with planted feet: only the ground velocity changes,\n"
      "dict(steps, planted_steps, mean_slip_mm)). What generate() does with foot_planting=True.");
}
