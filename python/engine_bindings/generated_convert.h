// Internal to the engine bindings: what generate() and regenerate() share — the GenerateConfig from
// keyword arguments, the progress callback, and a GeneratedMotion ↔ the dict Python gets (and gives
// back as a regeneration's base).
#pragma once

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <string>

#include "freetalker/base/error.h"
#include "freetalker/engine/generate.h"
#include "freetalker/motion/rotations.h"
#include "freetalker/timeline/generated_motion.h"
#include "numpy_convert.h"
#include "path_convert.h"
#include "value_convert.h"

namespace ft::py_convert {

namespace py = pybind11;

// A flag Python code (another thread, a UI's Esc key) sets to stop a running generate().
struct CancelFlag {
  std::atomic<bool> value{false};
};

inline GenerateConfig generate_config(const PathText& model, int steps, const std::string& method, double eta,
                                      double smoothing, double speech_smoothing, double speech_guidance, const py::object& seed, int max_batch, int threads,
                                      const std::string& device, bool second_take, bool foot_planting,
                                      int text_guidance_from) {
  GenerateConfig config;
  config.model = model.path;
  config.steps = steps;
  config.method = method;
  config.eta = eta;
  config.smoothing = smoothing;
  config.speech_smoothing = speech_smoothing;
  config.speech_guidance = speech_guidance;
  if (!seed.is_none()) config.seed = seed_from_python(seed);
  config.max_batch = max_batch;
  config.threads = threads;
  config.device = device;
  config.second_take = second_take;
  config.foot_planting = foot_planting;
  config.text_guidance_from = text_guidance_from;
  return config;
}

// progress(stage, fraction), called from the worker with the GIL taken.
inline std::function<void(const GenerateProgress&)> progress_callback(const py::object& progress) {
  if (progress.is_none()) return {};
  return [progress](const GenerateProgress& p) {
    py::gil_scoped_acquire gil;
    progress(p.stage, p.fraction);
  };
}

inline py::dict motion_to_dict(const GeneratedMotion& motion) {
  const auto frames = py::ssize_t(motion.clip.frames()), joints = py::ssize_t(motion.clip.joints());
  py::dict out;
  out["fps"] = motion.fps;
  out["rotations"] = to_array(motion.clip.rotations, {frames, joints, 4});
  out["translation"] = to_array(motion.clip.translation, {frames, 3});
  out["poses"] = to_array(axis_angles_from_quats(motion.clip.rotations), {frames, joints * 3});
  out["joints"] = to_array(motion.positions, {frames, joints, 3});
  out["segment"] = py::array_t<int>(py::ssize_t(motion.frame_segment.size()), motion.frame_segment.data());
  out["transitions"] = motion.transitions;
  py::array_t<float> features({py::ssize_t(motion.features.rows()), py::ssize_t(motion.features.cols())});
  std::copy(motion.features.data(), motion.features.data() + motion.features.size(), features.mutable_data());
  out["features"] = features;
  out["report"] = py::module_::import("json").attr("loads")(motion.report.dump());
  return out;
}

// The dict an earlier generate() returned → the GeneratedMotion it came from (rotations, translation,
// joints and features exactly; poses are not read back: they are derived from the rotations).
inline GeneratedMotion motion_from_dict(const py::dict& d) {
  const auto member = [&](const char* key) -> py::object {
    if (!d.contains(key))
      throw Error(std::string("base: key '") + key + "' missing; pass the dict an earlier freetalker.generate returned");
    return d[key];
  };
  GeneratedMotion m;
  m.fps = member("fps").cast<double>();
  const Matrix rotations = with_trailing(member("rotations").cast<Array>(), {55, 4}, "base['rotations']");
  const Matrix translation = with_trailing(member("translation").cast<Array>(), {3}, "base['translation']");
  m.positions = with_trailing(member("joints").cast<Array>(), {55, 3}, "base['joints']");
  if (rotations.rows() != translation.rows() || rotations.rows() != m.positions.rows())
    throw Error("base: rotations, translation and joints must have the same number of frames");
  m.clip = MotionClip(int(rotations.rows()), 55, m.fps);
  m.clip.rotations = rotations;
  m.clip.translation = translation;
  m.features = with_trailing(member("features").cast<Array>(), {659}, "base['features']").cast<float>();
  if (d.contains("segment")) m.frame_segment = d["segment"].cast<std::vector<int>>();
  if (d.contains("report"))
    m.report = nlohmann::json::parse(py::module_::import("json").attr("dumps")(d["report"]).cast<std::string>());
  return m;
}

}  // namespace ft::py_convert
