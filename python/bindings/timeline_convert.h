// Internal to the bindings (both modules): a timeline given from Python as a path or as its JSON dict.
#pragma once

#include <pybind11/pybind11.h>

#include <nlohmann/json.hpp>
#include <string>

#include "freetalker/timeline/segment_label.h"
#include "freetalker/timeline/timeline.h"
#include "path_convert.h"
#include "value_convert.h"

namespace ft::py_convert {

// The dict as JSON with its values named as parse_timeline names them — "timeline: 'fps'", "timeline:
// segment 2: 'gamma'" (segments counted from 1, timeline/segment_label.h) — so a NaN refused on the way
// reads like the validator's own messages.
inline nlohmann::json timeline_json(const pybind11::handle& timeline, const std::string& source) {
  namespace py = pybind11;
  const py::handle segments = PyDict_Check(timeline.ptr()) ? PyDict_GetItemString(timeline.ptr(), "segments") : nullptr;
  if (!segments || !(PyList_Check(segments.ptr()) || PyTuple_Check(segments.ptr()))) return json_from_python(timeline, source);
  py::dict others = py::reinterpret_borrow<py::dict>(timeline).attr("copy")();
  others.attr("pop")("segments");
  nlohmann::json j = json_from_python(others, source);
  nlohmann::json named = nlohmann::json::array();
  int index = 0;
  for (const py::handle segment : segments) named.push_back(json_from_python(segment, source + ": " + ft::segment_label(index++)));
  j["segments"] = std::move(named);
  return j;
}

inline Timeline timeline_from_python(const pybind11::handle& timeline, const std::string& base_dir) {
  if (looks_like_path(timeline)) return load_timeline(path_text(timeline));  // load_timeline checks the file
  return parse_timeline(timeline_json(timeline, "timeline"), base_dir, "timeline");
}

}  // namespace ft::py_convert
