#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <nlohmann/json.hpp>

#include "freetalker/timeline.h"

namespace py = pybind11;

namespace {

nlohmann::json to_json(const py::object& obj) {
  return nlohmann::json::parse(py::module_::import("json").attr("dumps")(obj).cast<std::string>());
}

py::object to_python(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

}  // namespace

// The timeline travels through Python as its JSON dict (docs/TIMELINE.md), validated by the core.
ft::Timeline timeline_from_python(const py::object& timeline, const std::string& base_dir) {
  if (py::isinstance<py::str>(timeline) || py::hasattr(timeline, "__fspath__"))
    return ft::load_timeline(py::str(py::module_::import("os").attr("fspath")(timeline)));
  return ft::parse_timeline(to_json(timeline), base_dir, "timeline");
}

void bind_timeline(py::module_& m) {
  m.def(
      "load_timeline",
      [](const py::object& timeline, const std::string& base_dir) {
        return to_python(ft::timeline_to_json(timeline_from_python(timeline, base_dir)));
      },
      py::arg("timeline"), py::arg("base_dir") = "",
      "Validate a timeline (a path to its JSON, or the dict itself; relative audio paths resolve against the\n"
      "JSON's folder or base_dir) and return it normalised: seconds, absolute audio paths, every key.\n"
      "Raises ValueError naming the segment at fault.");
}
