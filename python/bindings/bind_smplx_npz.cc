#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "freetalker/io/smplx_npz.h"
#include "path_convert.h"

namespace py = pybind11;
using ft::py_convert::InputFile;
using ft::py_convert::OutputFile;

void bind_smplx_npz(py::module_& m) {
  py::class_<ft::SmplxMotion>(m, "SmplxMotion", "An AMASS/BEAT2-style SMPL-X motion: clip, betas, gender")
      .def(py::init<>())
      .def_readwrite("clip", &ft::SmplxMotion::clip)
      .def_readwrite("betas", &ft::SmplxMotion::betas)
      .def_readwrite("gender", &ft::SmplxMotion::gender);
  m.def("read_smplx_npz", [](const InputFile& file) { return ft::read_smplx_npz(file.path); }, py::arg("path"),
        py::call_guard<py::gil_scoped_release>(),
        "poses T×165 axis-angle, trans, betas, mocap_frame_rate, gender → SmplxMotion (file's own up axis)");
  m.def("write_smplx_npz", [](const OutputFile& file, const ft::SmplxMotion& motion) { ft::write_smplx_npz(file.path, motion); },
        py::arg("path"), py::arg("motion"),
        py::call_guard<py::gil_scoped_release>());
}
