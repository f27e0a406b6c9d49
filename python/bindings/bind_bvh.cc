#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "freetalker/io/bvh.h"
#include "numpy_convert.h"
#include "path_convert.h"

namespace py = pybind11;
using namespace ft::py_convert;

namespace {

const char* channel_name(ft::BvhChannel c) {
  switch (c) {
    case ft::BvhChannel::Xposition: return "Xposition";
    case ft::BvhChannel::Yposition: return "Yposition";
    case ft::BvhChannel::Zposition: return "Zposition";
    case ft::BvhChannel::Xrotation: return "Xrotation";
    case ft::BvhChannel::Yrotation: return "Yrotation";
    case ft::BvhChannel::Zrotation: return "Zrotation";
  }
  return "?";
}

ft::BvhRotationOrder parse_order(const std::string& order) {
  if (order == "ZXY") return ft::BvhRotationOrder::ZXY;
  if (order == "XYZ") return ft::BvhRotationOrder::XYZ;
  throw ft::Error("rotation order must be 'ZXY' or 'XYZ', got '" + order + "'");
}

}  // namespace

void bind_bvh(py::module_& m) {
  py::class_<ft::BvhJoint>(m, "BvhJoint")
      .def_readonly("name", &ft::BvhJoint::name)
      .def_readonly("parent", &ft::BvhJoint::parent)
      .def_readonly("offset", &ft::BvhJoint::offset)
      .def_readonly("channel_offset", &ft::BvhJoint::channel_offset)
      .def_property_readonly("channels", [](const ft::BvhJoint& j) {
        std::vector<std::string> names;
        for (auto c : j.channels) names.push_back(channel_name(c));
        return names;
      });
  py::class_<ft::BvhFile>(m, "BvhFile", "A parsed BVH: joints in file order, frame time, motion (frames × channels)")
      .def_readonly("joints", &ft::BvhFile::joints)
      .def_readonly("frame_time", &ft::BvhFile::frame_time)
      .def_property_readonly("motion", [](const ft::BvhFile& b) { return to_array(b.motion, {b.motion.rows(), b.motion.cols()}); })
      .def_property_readonly("num_frames", &ft::BvhFile::num_frames)
      .def_property_readonly("names", [](const ft::BvhFile& b) {
        std::vector<std::string> n;
        for (const auto& j : b.joints) n.push_back(j.name);
        return n;
      })
      .def("index_of", &ft::BvhFile::index_of, py::arg("name"));
  m.def("read_bvh", [](const InputFile& file) { return ft::read_bvh(file.path); }, py::arg("path"),
        py::call_guard<py::gil_scoped_release>());
  m.def("write_bvh", [](const OutputFile& file, const ft::BvhFile& bvh) { ft::write_bvh(file.path, bvh); },
        py::arg("path"), py::arg("bvh"), py::call_guard<py::gil_scoped_release>());
  m.def(
      "bvh_world_positions",
      [](const ft::BvhFile& b) {
        const ft::Matrix p = ft::bvh_world_positions(b);
        return to_array(p, {p.rows(), static_cast<py::ssize_t>(b.joints.size()), 3});
      },
      py::arg("bvh"), "(frames, joints, 3) in the file's units");
  m.def(
      "write_smplx_bvh",
      [](const OutputFile& file, const ft::Skeleton& s, const ft::MotionClip& c, const std::string& order) {
        ft::write_smplx_bvh(file.path, s, c, parse_order(order));
      },
      py::arg("path"), py::arg("skeleton"), py::arg("clip"), py::arg("order") = "ZXY",
      "Write a SMPL-X clip as BVH (metres, Y up, SMPL-X joint names)");
  m.def("smplx_clip_from_bvh", &ft::smplx_clip_from_bvh, py::arg("bvh"), py::arg("skeleton"),
        "A BVH on SMPL-X joint names → MotionClip");
}
