#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "freetalker/motion/skeleton.h"
#include "path_convert.h"

namespace py = pybind11;
using ft::py_convert::InputFile;

void bind_skeleton(py::module_& m) {
  py::class_<ft::Skeleton>(m, "Skeleton", "Joint names, parents and rest joint positions (metres, Y up, facing +Z)")
      .def(py::init<>())
      .def_readwrite("names", &ft::Skeleton::names)
      .def_readwrite("parents", &ft::Skeleton::parents)
      .def_readwrite("rest", &ft::Skeleton::rest, "J×3 rest joint positions")
      .def_property_readonly("num_joints", &ft::Skeleton::num_joints)
      .def("index_of", &ft::Skeleton::index_of, py::arg("name"))
      .def("offset", &ft::Skeleton::offset, py::arg("joint"), "rest offset from the parent joint")
      .def("validate", &ft::Skeleton::validate)
      .def_static("smplx_neutral", &ft::Skeleton::smplx_neutral, "the bundled SMPL-X neutral skeleton (55 joints)")
      .def_static("from_json_file", [](const InputFile& file) { return ft::Skeleton::from_json_file(file.path); },
                  py::arg("path"))
      .def("__repr__", [](const ft::Skeleton& s) { return "<Skeleton " + std::to_string(s.num_joints()) + " joints>"; });

  py::class_<ft::SmplxModel>(m, "SmplxModel", "A user's own SMPL-X model file (.npz), for body shapes")
      .def_static("load", [](const InputFile& file) { return ft::SmplxModel::load(file.path); }, py::arg("npz_path"),
                  py::call_guard<py::gil_scoped_release>())
      .def_property_readonly("num_betas", &ft::SmplxModel::num_betas)
      .def_readonly("parents", &ft::SmplxModel::parents)
      .def("rest_joints", &ft::SmplxModel::rest_joints, py::arg("betas") = std::vector<double>{})
      .def("skeleton", &ft::SmplxModel::skeleton, py::arg("betas") = std::vector<double>{});

}
