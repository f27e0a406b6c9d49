// freetalker._engine: the torch engine for Python, in its own extension module so `import freetalker`
// (and the Blender add-on's UI code) never loads libtorch until something generates.
#include <pybind11/pybind11.h>

#include <string>

#include "freetalker/base/error.h"

namespace py = pybind11;

void bind_generate(py::module_& m);

PYBIND11_MODULE(_engine, m) {
  m.doc() = "FreeTalker diffusion engine (C++ on libtorch): generate motion from a timeline";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ft::Cancelled& e) {
      PyErr_SetString(PyExc_KeyboardInterrupt, "generation cancelled");
    } catch (const ft::Error& e) {
      const std::string what = e.what();
      PyObject* text = PyUnicode_DecodeUTF8(what.data(), static_cast<Py_ssize_t>(what.size()), "replace");
      PyErr_SetObject(PyExc_ValueError, text);
      Py_XDECREF(text);
    }
  });
  bind_generate(m);
}
