#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "freetalker/timeline/timeline_plan.h"
#include "timeline_convert.h"

namespace py = pybind11;


void bind_timeline_plan(py::module_& m) {
  m.def(
      "plan_timeline",
      [](const py::object& timeline, const ft::py_convert::PathText& base_dir, int max_frames) {
        ft::PlanConfig config;
        config.max_frames = max_frames;
        const ft::TimelinePlan plan = ft::plan_timeline(ft::py_convert::timeline_from_python(timeline, base_dir.path), config);
        py::list clips;
        for (const auto& c : plan.clips) {
          py::dict d;
          d["start"] = c.start;
          d["length"] = c.length;
          d["segment"] = c.segment;
          d["padded"] = c.padded;
          clips.append(d);
        }
        py::dict out;
        out["total_frames"] = plan.total_frames;
        out["clips"] = clips;
        out["notes"] = plan.notes;
        out["frame_segment"] = plan.frame_segment;
        return out;
      },
      py::arg("timeline"), py::arg("base_dir") = ft::py_convert::PathText{}, py::arg("max_frames") = 180,
      "How a timeline becomes model clips (20 fps): clips (start, length, segment, padded), notes on what\n"
      "was merged or padded, and the active segment per frame. The add-on shows the notes before generating.");
}
