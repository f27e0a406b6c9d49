// Internal to the bindings (both modules): Python values → the core's JSON documents (a timeline dict,
// an audio feature config) and seeds, refused with the words the core's own validators use.
//
//   json_from_python(config, "audio feature config")   // {"fmin": nan} → "audio feature config: 'fmin' must be a finite number, got nan"
//   seed_from_python(seed)                              // -1 → "'seed' must be an integer in [0, 2^63), got -1"
#pragma once

#include <pybind11/pybind11.h>

#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "freetalker/base/error.h"
#include "freetalker/base/seeds.h"
#include "path_convert.h"

namespace ft::py_convert {

namespace py = pybind11;

inline std::string python_repr(const py::handle& value) { return py::repr(value).cast<std::string>(); }

// Python ints of up to 64 bits keep their exact value; larger ones become the nearest double, as a JSON
// file's parser would read them, so the validators refuse them in their own words ("got 1.8e+19").
inline nlohmann::json json_integer(const py::handle& value, const std::string& field) {
  int overflow = 0;
  const long long signed_value = PyLong_AsLongLongAndOverflow(value.ptr(), &overflow);
  if (overflow == 0) return static_cast<std::int64_t>(signed_value);
  if (overflow > 0) {
    const unsigned long long unsigned_value = PyLong_AsUnsignedLongLong(value.ptr());
    if (!PyErr_Occurred()) return static_cast<std::uint64_t>(unsigned_value);
    PyErr_Clear();
  }
  const double approximate = PyLong_AsDouble(value.ptr());
  if (PyErr_Occurred()) {
    PyErr_Clear();
    throw Error(field + " is an integer too large for a number, got " + python_repr(value));
  }
  return approximate;
}

// JSON has no NaN or infinity, and a parser's "invalid literal" names no field: refuse them here.
inline nlohmann::json json_finite(double number, const std::string& field) {
  if (!std::isfinite(number))
    throw Error(field + " must be a finite number, got " + (std::isnan(number) ? "nan" : number > 0 ? "inf" : "-inf"));
  return number;
}

// numpy scalars and arrays (np.float32(2.0), np.arange(3)): their tolist() is the plain Python value.
inline bool is_numpy_value(const py::handle& value) {
  const py::module_ numpy = py::module_::import("numpy");
  return py::isinstance(value, numpy.attr("generic")) || py::isinstance(value, numpy.attr("ndarray"));
}

// `value` as JSON for the core's validators to judge. `field` names where it sits, as those validators
// name it ("timeline: segment 0: 'gamma'"); a dict's members are `field: 'key'`, a list's items
// `field[i]`. numpy values become the Python values they hold, so an array where a number belongs is
// refused by the validator like an array in a file ("must be a number ..., got an array of 3 items");
// os.PathLike becomes its path text. What JSON cannot hold is refused here, naming the field.
inline nlohmann::json json_from_python(const py::handle& value, const std::string& field) {
  PyObject* object = value.ptr();
  if (value.is_none()) return nullptr;
  if (PyBool_Check(object)) return object == Py_True;  // before int: bool is an int in Python
  if (PyLong_Check(object)) return json_integer(value, field);
  if (PyFloat_Check(object)) return json_finite(PyFloat_AsDouble(object), field);
  if (PyUnicode_Check(object)) {
    try {
      return value.cast<std::string>();
    } catch (const py::cast_error&) {
      throw Error(field + " is not valid Unicode text, got " + python_repr(value));
    }
  }
  if (PyBytes_Check(object) || PyByteArray_Check(object))
    throw Error(field + " must be text (str), got bytes " + python_repr(value));
  if (PyDict_Check(object)) {
    nlohmann::json members = nlohmann::json::object();
    for (const auto& [key, member] : py::reinterpret_borrow<py::dict>(value)) {
      if (!PyUnicode_Check(key.ptr())) throw Error(field + ": keys must be str, got " + python_repr(key));
      const std::string name = key.cast<std::string>();
      members[name] = json_from_python(member, field + ": '" + name + "'");
    }
    return members;
  }
  if (PyList_Check(object) || PyTuple_Check(object)) {
    nlohmann::json items = nlohmann::json::array();
    std::size_t index = 0;
    for (const py::handle item : value) items.push_back(json_from_python(item, field + "[" + std::to_string(index++) + "]"));
    return items;
  }
  if (is_numpy_value(value)) return json_from_python(value.attr("tolist")(), field);
  if (py::hasattr(value, "__fspath__")) return path_text(value);
  throw Error(field + " must be a number, text, bool, None, list or dict, got " +
              py::str(py::type::handle_of(value).attr("__name__")).cast<std::string>() + " " + python_repr(value));
}

// A seed argument: a Python (or numpy) integer in [0, 2^63), the range every front end holds exactly
// (base/seeds.h); the same words as the timeline's 'seed'. bool and 7.0 are refused as in JSON.
inline std::uint64_t seed_from_python(const py::handle& seed) {
  const auto refuse = [&] { return Error("'seed' must be an integer in [0, 2^63), got " + python_repr(seed)); };
  if (PyBool_Check(seed.ptr()) || !PyIndex_Check(seed.ptr())) throw refuse();
  const py::object number = py::reinterpret_steal<py::object>(PyNumber_Index(seed.ptr()));
  if (!number) throw py::error_already_set();
  const nlohmann::json exact = json_integer(number, "'seed'");
  if (!exact.is_number_integer() || (exact.is_number_unsigned() ? exact.get<std::uint64_t>() > kMaxSeed
                                                                 : exact.get<std::int64_t>() < 0))
    throw refuse();
  return exact.get<std::uint64_t>();
}

}  // namespace ft::py_convert
