// Internal to the bindings: numpy arrays of shape (..., k) ↔ the core's row-major matrices.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>
#include <vector>

#include "freetalker/base/error.h"
#include "freetalker/base/types.h"

namespace ft::py_convert {

namespace py = pybind11;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// Matrix → array of the given shape (sizes must multiply to the matrix size).
inline py::array_t<double> to_array(const Matrix& m, std::vector<py::ssize_t> shape) {
  py::array_t<double> out(shape);
  std::copy(m.data(), m.data() + m.size(), out.mutable_data());
  return out;
}

// Requires the trailing dimensions, e.g. (…, 55, 4); returns rows = product of the leading ones.
inline Matrix with_trailing(const Array& a, std::vector<py::ssize_t> trailing, const std::string& what) {
  const auto nd = static_cast<py::ssize_t>(trailing.size());
  auto describe = [&] {
    std::string s = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
    return s + (a.ndim() == 1 ? ",)" : ")");
  };
  std::string want = "(..., ";
  for (py::ssize_t i = 0; i < nd; ++i) want += (i ? ", " : "") + std::to_string(trailing[i]);
  want += ")";
  if (a.ndim() < nd) throw Error(what + ": expected shape " + want + ", got " + describe());
  Eigen::Index rows = 1, cols = 1;
  for (py::ssize_t i = 0; i < a.ndim() - nd; ++i) rows *= a.shape(i);
  for (py::ssize_t i = 0; i < nd; ++i) {
    if (trailing[i] > 0 && a.shape(a.ndim() - nd + i) != trailing[i])
      throw Error(what + ": expected shape " + want + ", got " + describe());
    cols *= a.shape(a.ndim() - nd + i);
  }
  Matrix m(rows, cols);
  std::copy(a.data(), a.data() + a.size(), m.data());
  return m;
}

// The leading shape of `a` followed by `trailing`.
inline std::vector<py::ssize_t> leading_shape(const Array& a, std::size_t dropped, std::vector<py::ssize_t> trailing) {
  std::vector<py::ssize_t> shape(a.shape(), a.shape() + a.ndim() - dropped);
  shape.insert(shape.end(), trailing.begin(), trailing.end());
  return shape;
}

}  // namespace ft::py_convert
