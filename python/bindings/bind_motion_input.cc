// io/motion_input.h → ft.load_motion(path, up="auto", skeleton=None) → MotionClip (Y up, the file's rate).
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include "freetalker/io/motion_input.h"
#include "path_convert.h"

namespace py = pybind11;

void bind_motion_input(py::module_& m) {
  m.def(
      "load_motion",
      [](const ft::py_convert::InputFile& file, const std::string& up, const ft::Skeleton* skeleton) {
        return ft::load_motion(file.path, skeleton ? *skeleton : ft::Skeleton::smplx_neutral(), up).clip;
      },
      py::arg("path"), py::arg("up") = "auto", py::arg("skeleton") = nullptr, py::call_guard<py::gil_scoped_release>(),
      "A SMPL-X motion from .npz (AMASS/BEAT2) or a SMPL-X .bvh, moved into Y up. `up` is the file's up axis:\n"
      "'auto' detects it by forward kinematics, or pass 'y'/'z'. Raises ValueError naming the file\n"
      "(FileNotFoundError / PermissionError when it is missing or may not be read).");
}
