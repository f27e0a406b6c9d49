// base/constants.h → ft.MODEL_FPS, ft.GAMMA_MIN, ft.GAMMA_MAX, ft.DEFAULT_GAMMA, ft.DEFAULT_SPEECH_* (Python and the add-on read them here).
#include <pybind11/pybind11.h>

#include "freetalker/base/constants.h"

namespace py = pybind11;

void bind_constants(py::module_& m) {
  m.attr("MODEL_FPS") = ft::kModelFps;
  m.attr("GAMMA_MIN") = ft::kGammaMin;
  m.attr("GAMMA_MAX") = ft::kGammaMax;
  m.attr("DEFAULT_GAMMA") = ft::kDefaultGamma;
  m.attr("DEFAULT_SPEECH_GUIDANCE") = ft::kDefaultSpeechGuidance;
  m.attr("DEFAULT_SPEECH_SMOOTHING") = ft::kDefaultSpeechSmoothing;
}
