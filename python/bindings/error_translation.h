// The one mapping of the core's exceptions to Python's, installed by both extension modules (_native and
// _engine): ft::Error is bad input (a file, field or shape) → ValueError with its message; ft::Cancelled
// (a cancel flag was set) → KeyboardInterrupt, as a Ctrl-C would be.
#pragma once

#include <pybind11/pybind11.h>

#include <exception>
#include <string>

#include "freetalker/base/error.h"

inline void register_error_translation() {
  pybind11::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ft::Cancelled&) {
      PyErr_SetString(PyExc_KeyboardInterrupt, "cancelled");
    } catch (const ft::Error& e) {
      // Messages quote file contents, which need not be UTF-8: decode with replacement characters.
      const std::string what = e.what();
      PyObject* text = PyUnicode_DecodeUTF8(what.data(), static_cast<Py_ssize_t>(what.size()), "replace");
      PyErr_SetObject(PyExc_ValueError, text);
      Py_XDECREF(text);
    }
  });
}
