// freetalker._engine: the torch engine for Python, in its own extension module so `import freetalker`
// (and the Blender add-on's UI code) never loads libtorch until something generates.
#include <pybind11/pybind11.h>

#include "error_translation.h"

namespace py = pybind11;

void bind_generate(py::module_& m);
void bind_regenerate(py::module_& m);
void bind_text_encoder(py::module_& m);
void bind_caption_neighbours(py::module_& m);
void bind_model_pool(py::module_& m);

PYBIND11_MODULE(_engine, m) {
  m.doc() = "FreeTalker diffusion engine (C++ on libtorch): generate motion from a timeline; text encoders";
  register_error_translation();
  bind_generate(m);
  bind_regenerate(m);
  bind_text_encoder(m);
  bind_caption_neighbours(m);
  bind_model_pool(m);
}
