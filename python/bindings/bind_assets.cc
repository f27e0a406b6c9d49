// base/assets.h → ft.assets_dir(), ft.default_model_path().
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "freetalker/base/assets.h"

namespace py = pybind11;

void bind_assets(py::module_& m) {
  m.def("assets_dir", &ft::assets_dir, "folder of the bundled assets (FREETALKER_ASSETS overrides it)");
  m.def("default_model_path", &ft::default_model_path,
        "the model generate() reads when none is named: assets/models/default.ftm, else tiny-random.ftm");
}
