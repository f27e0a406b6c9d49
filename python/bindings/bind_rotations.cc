#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "freetalker/motion/rotations.h"
#include "numpy_convert.h"

namespace py = pybind11;
using namespace ft::py_convert;

namespace {

// Applies a batched k-in → k-out conversion to any (..., k_in) array.
template <typename F>
py::array_t<double> batched(const Array& a, py::ssize_t k_in, py::ssize_t k_out, F convert, const char* what) {
  const ft::Matrix in = with_trailing(a, {k_in}, what);
  ft::Matrix out;
  {
    py::gil_scoped_release release;
    out = convert(in);
  }
  return to_array(out, leading_shape(a, 1, {k_out}));
}

}  // namespace

void bind_rotations(py::module_& m) {
  m.def("quat_from_axis_angle", [](const Array& a) { return batched(a, 3, 4, ft::quats_from_axis_angles, "axis_angle"); },
        py::arg("axis_angle"), "(..., 3) axis-angle → (..., 4) quaternions (w, x, y, z)");
  m.def("axis_angle_from_quat", [](const Array& a) { return batched(a, 4, 3, ft::axis_angles_from_quats, "quat"); },
        py::arg("quat"), "(..., 4) quaternions (w, x, y, z) → (..., 3) axis-angle");
  m.def("rot6d_from_quat", [](const Array& a) { return batched(a, 4, 6, ft::rot6d_from_quats, "quat"); },
        py::arg("quat"), "(..., 4) quaternions → (..., 6) first two matrix columns (M00, M10, M20, M01, M11, M21)");
  m.def("quat_from_rot6d", [](const Array& a) { return batched(a, 6, 4, ft::quats_from_rot6d, "rot6d"); },
        py::arg("rot6d"), "(..., 6) 6D rotations → (..., 4) quaternions, by Gram–Schmidt");
  m.def(
      "matrix_from_quat",
      [](const Array& a) {
        const ft::Matrix q = with_trailing(a, {4}, "quat");
        ft::Matrix out(q.rows(), 9);
        for (Eigen::Index r = 0; r < q.rows(); ++r) {
          const ft::Mat3 mat = ft::quat_from_wxyz(&q(r, 0)).normalized().toRotationMatrix();
          for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) out(r, 3 * i + j) = mat(i, j);
        }
        return to_array(out, leading_shape(a, 1, {3, 3}));
      },
      py::arg("quat"), "(..., 4) quaternions → (..., 3, 3) rotation matrices");
  m.def(
      "slerp",
      [](const Array& a, const Array& b, double t) {
        const ft::Matrix qa = with_trailing(a, {4}, "a"), qb = with_trailing(b, {4}, "b");
        if (qa.rows() != qb.rows()) throw ft::Error("slerp: a and b must have the same shape");
        ft::Matrix out(qa.rows(), 4);
        for (Eigen::Index r = 0; r < qa.rows(); ++r)
          ft::quat_to_wxyz(ft::slerp(ft::quat_from_wxyz(&qa(r, 0)), ft::quat_from_wxyz(&qb(r, 0)), t), &out(r, 0));
        return to_array(out, leading_shape(a, 1, {4}));
      },
      py::arg("a"), py::arg("b"), py::arg("t"), "Shortest-arc spherical interpolation of (..., 4) quaternions");
}
