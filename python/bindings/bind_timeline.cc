#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <nlohmann/json.hpp>

#include "freetalker/timeline/timeline.h"
#include "timeline_convert.h"

namespace py = pybind11;

namespace {

py::object to_python(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

}  // namespace

void bind_timeline(py::module_& m) {
  m.def(
      "load_timeline",
      [](const py::object& timeline, const ft::py_convert::PathText& base_dir) {
        return to_python(ft::timeline_to_json(ft::py_convert::timeline_from_python(timeline, base_dir.path)));
      },
      py::arg("timeline"), py::arg("base_dir") = ft::py_convert::PathText{},
      "Validate a timeline (a path to its JSON, or the dict itself; relative audio paths resolve against the\n"
      "JSON's folder or base_dir) and return it normalised: seconds, absolute audio paths, every key.\n"
      "Raises ValueError naming the segment and field at fault (FileNotFoundError for a missing file).");
}
