// Internal to the bindings (both modules): a timeline given from Python as a path or as its JSON dict.
#pragma once

#include <pybind11/pybind11.h>

#include <nlohmann/json.hpp>
#include <string>

#include "freetalker/timeline/timeline.h"

namespace ft::py_convert {

inline Timeline timeline_from_python(const pybind11::object& timeline, const std::string& base_dir) {
  namespace py = pybind11;
  if (py::isinstance<py::str>(timeline) || py::hasattr(timeline, "__fspath__"))
    return load_timeline(py::str(py::module_::import("os").attr("fspath")(timeline)));
  const std::string text = py::module_::import("json").attr("dumps")(timeline).cast<std::string>();
  return parse_timeline(nlohmann::json::parse(text), base_dir, "timeline");
}

}  // namespace ft::py_convert
