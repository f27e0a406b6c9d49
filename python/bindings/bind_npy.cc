#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "freetalker/io/npy.h"
#include "numpy_convert.h"
#include "path_convert.h"

namespace py = pybind11;
using ft::py_convert::InputFile;
using ft::py_convert::OutputFile;

namespace {

py::object to_python(const ft::NpyArray& a) {
  if (a.is_text()) return py::str(a.text);
  std::vector<py::ssize_t> shape(a.shape.begin(), a.shape.end());
  py::array_t<double> values(shape);
  std::copy(a.values.begin(), a.values.end(), values.mutable_data());
  return values.attr("astype")(ft::npy_dtype_name(a.dtype));  // text was returned above
}

ft::NpyArray from_python(const py::handle& obj, const std::string& what) {
  if (py::isinstance<py::str>(obj)) return ft::NpyArray::from_string(obj.cast<std::string>());
  py::array arr = py::array::ensure(obj);
  if (!arr) throw ft::Error(what + ": expected a numpy array or a string");
  const char kind = arr.dtype().kind();
  const auto size = arr.dtype().itemsize();
  ft::NpyDType dtype;
  if (kind == 'f') dtype = size == 4 ? ft::NpyDType::f32 : ft::NpyDType::f64;
  else if (kind == 'i') dtype = size == 1 ? ft::NpyDType::i8 : size == 2 ? ft::NpyDType::i16 : size == 4 ? ft::NpyDType::i32 : ft::NpyDType::i64;
  else if (kind == 'u') dtype = size == 1 ? ft::NpyDType::u8 : size == 2 ? ft::NpyDType::u16 : size == 4 ? ft::NpyDType::u32 : ft::NpyDType::u64;
  else if (kind == 'b') dtype = ft::NpyDType::boolean;
  else if (kind == 'U' && arr.ndim() == 0) return ft::NpyArray::from_string(py::str(arr.attr("item")()).cast<std::string>());
  else throw ft::Error(what + ": unsupported dtype kind '" + std::string(1, kind) + "'");
  auto as_double = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(arr);
  std::vector<std::size_t> shape(arr.shape(), arr.shape() + arr.ndim());
  std::vector<double> values(as_double.data(), as_double.data() + as_double.size());
  return ft::NpyArray::from_values(std::move(shape), std::move(values), dtype);
}

}  // namespace

void bind_npy(py::module_& m) {
  m.def(
      "read_npy", [](const InputFile& file) { return to_python(ft::read_npy(file.path)); }, py::arg("path"),
      "Read a .npy file (the native reader; numpy dtypes kept)");
  m.def(
      "write_npy",
      [](const OutputFile& file, const py::object& array) { ft::write_npy(file.path, from_python(array, file.path)); },
      py::arg("path"), py::arg("array"));
  m.def(
      "read_npz",
      [](const InputFile& file) {
        py::dict out;
        for (const auto& [key, a] : ft::read_npz(file.path)) out[py::str(key)] = to_python(a);
        return out;
      },
      py::arg("path"), "Read every member of a .npz into a dict of numpy arrays (unicode scalars become str)");
  m.def(
      "write_npz",
      [](const OutputFile& file, const py::dict& members, bool compress) {
        ft::NpzFile npz;
        for (const auto& [key, value] : members) {
          const std::string k = py::str(key);
          npz[k] = from_python(value, file.path + ": member '" + k + "'");
        }
        ft::write_npz(file.path, npz, compress);
      },
      py::arg("path"), py::arg("members"), py::arg("compress") = true);
}
