#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "freetalker/motion/motion_clip.h"
#include "numpy_convert.h"

namespace py = pybind11;
using namespace ft::py_convert;

namespace {

ft::MotionClip make_clip(const Array& rotations, const Array& translation, double fps) {
  if (rotations.ndim() != 3 || rotations.shape(2) != 4)
    throw ft::Error("MotionClip: rotations must be (frames, joints, 4) quaternions (w, x, y, z)");
  ft::MotionClip clip;
  clip.fps = fps;
  clip.rotations = with_trailing(rotations, {rotations.shape(1), 4}, "rotations");
  clip.translation = with_trailing(translation, {3}, "translation");
  clip.validate();
  return clip;
}

}  // namespace

void bind_motion_clip(py::module_& m) {
  py::class_<ft::MotionClip>(m, "MotionClip",
                             "Local joint rotations (frames, joints, 4) as (w, x, y, z) and SMPL-X root translation "
                             "(frames, 3) at a frame rate")
      .def(py::init<int, int, double>(), py::arg("frames"), py::arg("joints") = 55, py::arg("fps") = 20.0,
           "identity pose, zero translation")
      .def(py::init(&make_clip), py::arg("rotations"), py::arg("translation"), py::arg("fps"))
      .def_readwrite("fps", &ft::MotionClip::fps)
      .def_property_readonly("frames", &ft::MotionClip::frames)
      .def_property_readonly("joints", &ft::MotionClip::joints)
      .def_property_readonly("duration", &ft::MotionClip::duration)
      .def_property(
          "rotations",
          [](const ft::MotionClip& c) { return to_array(c.rotations, {c.frames(), c.joints(), 4}); },
          [](ft::MotionClip& c, const Array& a) {
            ft::Matrix r = with_trailing(a, {-1, 4}, "rotations");
            if (a.ndim() != 3 || r.rows() != c.frames())
              throw ft::Error("rotations: expected (" + std::to_string(c.frames()) + ", joints, 4)");
            c.rotations = std::move(r);
          })
      .def_property(
          "translation", [](const ft::MotionClip& c) { return to_array(c.translation, {c.frames(), 3}); },
          [](ft::MotionClip& c, const Array& a) {
            ft::Matrix t = with_trailing(a, {3}, "translation");
            if (a.ndim() != 2 || t.rows() != c.frames())
              throw ft::Error("translation: expected (" + std::to_string(c.frames()) + ", 3)");
            c.translation = std::move(t);
          })
      .def("validate", &ft::MotionClip::validate)
      .def("__repr__", [](const ft::MotionClip& c) {
        return "<MotionClip " + std::to_string(c.frames()) + " frames × " + std::to_string(c.joints()) + " joints @ " +
               std::to_string(c.fps) + " fps>";
      });

  m.def("resample", &ft::resample, py::arg("clip"), py::arg("fps"), py::call_guard<py::gil_scoped_release>(),
        "Resample to `fps` by slerp (rotations) and linear interpolation (translation)");
}
