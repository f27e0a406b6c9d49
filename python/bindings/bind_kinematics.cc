#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "freetalker/motion/kinematics.h"
#include "numpy_convert.h"

namespace py = pybind11;
using namespace ft::py_convert;

void bind_kinematics(py::module_& m) {
  m.def(
      "forward_kinematics",
      [](const ft::Skeleton& skeleton, const ft::MotionClip& clip, bool return_global_rotations) -> py::object {
        ft::Matrix positions, globals;
        {
          py::gil_scoped_release release;
          positions = ft::forward_kinematics(skeleton, clip, return_global_rotations ? &globals : nullptr);
        }
        auto p = to_array(positions, {clip.frames(), skeleton.num_joints(), 3});
        if (!return_global_rotations) return std::move(p);
        return py::make_tuple(p, to_array(globals, {clip.frames(), skeleton.num_joints(), 4}));
      },
      py::arg("skeleton"), py::arg("clip"), py::arg("return_global_rotations") = false,
      "World joint positions (frames, joints, 3); with return_global_rotations also (frames, joints, 4)");
}
