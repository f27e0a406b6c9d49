// freetalker._native: one bind_* function per public header of the core.
#include <pybind11/pybind11.h>

#include <string>

#include "freetalker/base/error.h"

namespace py = pybind11;

void bind_rotations(py::module_& m);
void bind_skeleton(py::module_& m);
void bind_motion_clip(py::module_& m);
void bind_kinematics(py::module_& m);
void bind_world_frame(py::module_& m);
void bind_motion_features(py::module_& m);
void bind_humanml3d(py::module_& m);
void bind_npy(py::module_& m);
void bind_smplx_npz(py::module_& m);
void bind_bvh(py::module_& m);
void bind_audio_decode(py::module_& m);
void bind_audio_features(py::module_& m);
void bind_text_tokenizer(py::module_& m);
void bind_clip_tokenizer(py::module_& m);
void bind_timeline(py::module_& m);
void bind_timeline_plan(py::module_& m);

PYBIND11_MODULE(_native, m) {
  m.doc() = "FreeTalker native core (C++): SMPL-X kinematics, motion features, motion files, speech and text conditions";
  // ft::Error is bad input (a file, field or shape); Python code sees it as ValueError.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ft::Error& e) {
      // Messages quote file contents, which need not be UTF-8: decode with replacement characters.
      const std::string what = e.what();
      PyObject* text = PyUnicode_DecodeUTF8(what.data(), static_cast<Py_ssize_t>(what.size()), "replace");
      PyErr_SetObject(PyExc_ValueError, text);
      Py_XDECREF(text);
    }
  });
  bind_rotations(m);
  bind_skeleton(m);
  bind_motion_clip(m);
  bind_kinematics(m);
  bind_world_frame(m);
  bind_motion_features(m);
  bind_humanml3d(m);
  bind_npy(m);
  bind_smplx_npz(m);
  bind_bvh(m);
  bind_audio_decode(m);
  bind_audio_features(m);
  bind_text_tokenizer(m);
  bind_clip_tokenizer(m);
  bind_timeline(m);
  bind_timeline_plan(m);
}
