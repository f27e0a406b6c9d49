// The one mapping of the core's exceptions to Python's, installed by both extension modules (_native and
// _engine): ft::Error is bad input (a file, field or shape) → ValueError with its message, except
// ft::FileError, a file that is missing → FileNotFoundError or may not be read → PermissionError, as
// open() would say; ft::Cancelled (a cancel flag was set) → KeyboardInterrupt, as a Ctrl-C would be.
#pragma once

#include <pybind11/pybind11.h>

#include <exception>
#include <string>

#include "freetalker/base/error.h"
#include "freetalker/base/file_checks.h"

// Messages quote file contents, which need not be UTF-8: decoded with replacement characters.
inline void set_python_error(PyObject* type, const std::string& message) {
  PyObject* text = PyUnicode_DecodeUTF8(message.data(), static_cast<Py_ssize_t>(message.size()), "replace");
  PyErr_SetObject(type, text);
  Py_XDECREF(text);
}

inline void register_error_translation() {
  pybind11::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ft::Cancelled&) {
      PyErr_SetString(PyExc_KeyboardInterrupt, "cancelled");
    } catch (const ft::FileError& e) {
      const bool missing = e.kind == ft::FileError::Kind::not_found;
      set_python_error(missing ? PyExc_FileNotFoundError : PyExc_PermissionError, e.what());
    } catch (const ft::Error& e) {
      set_python_error(PyExc_ValueError, e.what());
    }
  });
}
