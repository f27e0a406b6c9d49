#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "freetalker/motion/humanml3d.h"
#include "numpy_convert.h"

namespace py = pybind11;
using namespace ft::py_convert;

void bind_humanml3d(py::module_& m) {
  m.def(
      "encode_humanml3d",
      [](const Array& positions, double feet_threshold) {
        if (positions.ndim() != 3) throw ft::Error("positions: expected (frames, 22, 3)");
        const ft::Matrix p = with_trailing(positions, {ft::kHumanML3DJoints, 3}, "positions");
        ft::Matrix f;
        {
          py::gil_scoped_release release;
          f = ft::encode_humanml3d(p, feet_threshold);
        }
        return to_array(f, {f.rows(), f.cols()});
      },
      py::arg("positions"), py::arg("feet_threshold") = 0.002,
      "HumanML3D's 263-d vectors from (frames, 22, 3) joints, quirks included → (frames−1, 263)");
  m.def(
      "recover_from_ric",
      [](const Array& features, int joints) {
        if (features.ndim() != 2) throw ft::Error("features: expected (rows, dims)");
        const ft::Matrix f = with_trailing(features, {-1}, "features");
        const ft::Matrix p = ft::recover_from_ric(f, joints);
        return to_array(p, {p.rows(), joints, 3});
      },
      py::arg("features"), py::arg("joints") = ft::kHumanML3DJoints,
      "HumanML3D's recover_from_ric: (rows, dims) → (rows, joints, 3)");
}
