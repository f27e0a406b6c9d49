// freetalker._native: one bind_* function per public header of the core.
#include <pybind11/pybind11.h>

#include "error_translation.h"

namespace py = pybind11;

void bind_constants(py::module_& m);
void bind_assets(py::module_& m);
void bind_rotations(py::module_& m);
void bind_skeleton(py::module_& m);
void bind_motion_clip(py::module_& m);
void bind_kinematics(py::module_& m);
void bind_world_frame(py::module_& m);
void bind_motion_features(py::module_& m);
void bind_foot_planting(py::module_& m);
void bind_humanml3d(py::module_& m);
void bind_npy(py::module_& m);
void bind_smplx_npz(py::module_& m);
void bind_bvh(py::module_& m);
void bind_motion_input(py::module_& m);
void bind_audio_decode(py::module_& m);
void bind_audio_features(py::module_& m);
void bind_text_tokenizer(py::module_& m);
void bind_clip_tokenizer(py::module_& m);
void bind_timeline(py::module_& m);
void bind_timeline_plan(py::module_& m);

PYBIND11_MODULE(_native, m) {
  m.doc() = "FreeTalker native core (C++): SMPL-X kinematics, motion features, motion files, speech and text conditions";
  register_error_translation();
  bind_constants(m);
  bind_assets(m);
  bind_rotations(m);
  bind_skeleton(m);
  bind_motion_clip(m);
  bind_kinematics(m);
  bind_world_frame(m);
  bind_motion_features(m);
  bind_foot_planting(m);
  bind_humanml3d(m);
  bind_npy(m);
  bind_smplx_npz(m);
  bind_bvh(m);
  bind_motion_input(m);
  bind_audio_decode(m);
  bind_audio_features(m);
  bind_text_tokenizer(m);
  bind_clip_tokenizer(m);
  bind_timeline(m);
  bind_timeline_plan(m);
}
