#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "freetalker/motion/motion_features.h"
#include "numpy_convert.h"

namespace py = pybind11;
using namespace ft::py_convert;

void bind_motion_features(py::module_& m) {
  using L = ft::FeatureLayout;
  py::module_ layout = m.def_submodule("feature_layout", "Column ranges of the 659-d representation");
  layout.attr("DIM") = L::kDim;
  layout.attr("ROOT_YAW_VELOCITY") = L::kRootYawVelocity;
  layout.attr("ROOT_VELOCITY") = L::kRootVelocity;
  layout.attr("ROOT_HEIGHT") = L::kRootHeight;
  layout.attr("RIC") = L::kRic;
  layout.attr("ROTATIONS") = L::kRotations;
  layout.attr("VELOCITIES") = L::kVelocities;
  layout.attr("CONTACTS") = L::kContacts;

  py::class_<ft::FeatureConfig>(m, "FeatureConfig")
      .def(py::init<>())
      .def_readwrite("heading_smoothing_sigma", &ft::FeatureConfig::heading_smoothing_sigma)
      .def_readwrite("contact_threshold", &ft::FeatureConfig::contact_threshold);

  py::class_<ft::Canonicalization>(m, "Canonicalization", "world → canonical: p' = facing · (p − shift)")
      .def(py::init<>())
      .def_readwrite("shift", &ft::Canonicalization::shift)
      .def_property(
          "facing", [](const ft::Canonicalization& c) { return ft::Vec4(c.facing.w(), c.facing.x(), c.facing.y(), c.facing.z()); },
          [](ft::Canonicalization& c, const ft::Vec4& q) { c.facing = ft::Quat(q[0], q[1], q[2], q[3]).normalized(); })
      .def("apply", &ft::Canonicalization::apply, py::arg("point"));

  m.def(
      "encode_features",
      [](const ft::Skeleton& s, const ft::MotionClip& clip, const ft::FeatureConfig& config) {
        ft::Canonicalization canon;
        ft::Matrix f;
        {
          py::gil_scoped_release release;
          f = ft::encode_features(s, clip, &canon, config);
        }
        return py::make_tuple(to_array(f, {f.rows(), f.cols()}), canon);
      },
      py::arg("skeleton"), py::arg("clip"), py::arg("config") = ft::FeatureConfig{},
      "Clip (55 joints, Y up) → ((frames−1, 659) features, Canonicalization)");

  py::class_<ft::DecodedMotion>(m, "DecodedMotion")
      .def_readonly("clip", &ft::DecodedMotion::clip)
      .def_property_readonly("positions", [](const ft::DecodedMotion& d) {
        return to_array(d.positions, {d.positions.rows(), L::kJoints, 3});
      });
  m.def(
      "decode_features",
      [](const ft::Skeleton& s, const Array& features, double fps) {
        const ft::Matrix f = with_trailing(features, {L::kDim}, "features");
        if (features.ndim() != 2) throw ft::Error("features: expected (rows, 659)");
        py::gil_scoped_release release;
        return ft::decode_features(s, f, fps);
      },
      py::arg("skeleton"), py::arg("features"), py::arg("fps") = 20.0,
      "(rows, 659) → DecodedMotion(clip, positions (rows, 55, 3)) in the canonical frame");
  m.def("canonicalize", &ft::canonicalize, py::arg("skeleton"), py::arg("clip"), py::arg("canonicalization"));
}
