#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "freetalker/motion/rotations.h"
#include "freetalker/motion/world_frame.h"
#include "numpy_convert.h"

namespace py = pybind11;
using namespace ft::py_convert;

void bind_world_frame(py::module_& m) {
  m.def(
      "detect_up_axis",
      [](const ft::Skeleton& s, const ft::MotionClip& c) { return std::string(ft::up_axis_name(ft::detect_up_axis(s, c))); },
      py::arg("skeleton"), py::arg("clip"), "'Y' or 'Z': the axis the head sits above the pelvis along");
  m.def(
      "to_y_up",
      [](const ft::Skeleton& s, const ft::MotionClip& c, const std::string& up) {
        if (up != "Y" && up != "y" && up != "Z" && up != "z") throw ft::Error("up must be 'Y' or 'Z', got '" + up + "'");
        return ft::to_y_up(s, c, (up == "Y" || up == "y") ? ft::UpAxis::Y : ft::UpAxis::Z);
      },
      py::arg("skeleton"), py::arg("clip"), py::arg("up"), "Move a clip recorded with `up` as its up axis into Y up");
  m.def(
      "transform_world",
      [](const ft::Skeleton& s, const ft::MotionClip& c, const Array& quat, const Array& shift) {
        const ft::Matrix q = with_trailing(quat, {4}, "rotation"), sh = with_trailing(shift, {3}, "shift");
        if (q.rows() != 1 || sh.rows() != 1) throw ft::Error("transform_world: one rotation (4,) and one shift (3,)");
        return ft::transform_world(s, c, ft::quat_from_wxyz(&q(0, 0)).normalized(), sh.row(0).transpose());
      },
      py::arg("skeleton"), py::arg("clip"), py::arg("rotation"), py::arg("shift"),
      "p' = rotation · (p − shift) for the whole body (rotation as (w, x, y, z))");
}
