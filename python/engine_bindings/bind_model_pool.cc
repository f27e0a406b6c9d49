#include <pybind11/pybind11.h>

#include "freetalker/engine/model_pool.h"

namespace py = pybind11;

void bind_model_pool(py::module_& m) {
  m.def("clear_model_pool", &ft::clear_model_pool,
        "Forget the loaded models kept between generations (the next generate reads its .ftm again).");
  m.def("idle_models", &ft::idle_models, "Loaded models waiting in the pool for the next generation.");
  m.attr("IDLE_MODELS") = ft::kIdleModels;
}
