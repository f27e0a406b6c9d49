#include "freetalker/io/motion_input.h"

#include <filesystem>

#include "freetalker/base/constants.h"
#include "freetalker/base/error.h"
#include "freetalker/io/bvh.h"
#include "freetalker/io/smplx_npz.h"
#include "freetalker/motion/world_frame.h"

namespace ft {
namespace {

UpAxis detected_up_axis(const Skeleton& skeleton, const MotionClip& clip, const std::string& label, const std::string& hint) {
  try {
    return detect_up_axis(skeleton, clip);
  } catch (const Error& e) {
    throw Error(label + ": " + e.what() + hint);
  }
}

}  // namespace

MotionInput load_motion(const std::string& path, const Skeleton& skeleton, const std::string& up) {
  const std::string ext = std::filesystem::path(path).extension().string();
  MotionClip clip;
  if (ext == ".npz") {
    clip = read_smplx_npz(path).clip;
  } else if (ext == ".bvh") {
    const BvhFile bvh = read_bvh(path);
    try {  // e.g. a BVH on another skeleton: say which file, and what to do
      clip = smplx_clip_from_bvh(bvh, skeleton);
    } catch (const Error& e) {
      throw Error(path + ": " + e.what() + " (a BVH on another skeleton is converted with `freetalker convert bvh`)");
    }
  } else {
    throw Error(path + ": unsupported motion file (expected .npz with SMPL-X poses, or .bvh)");
  }
  UpAxis axis;
  if (up == "auto") {
    axis = detected_up_axis(skeleton, clip, path, " (pass --up y or --up z)");
  } else if (up == "y" || up == "Y") {
    axis = UpAxis::Y;
  } else if (up == "z" || up == "Z") {
    axis = UpAxis::Z;
  } else {
    throw Error("up axis must be auto, y or z, got '" + up + "'");
  }
  return {to_y_up(skeleton, clip, axis), up_axis_name(axis)};
}

MotionClip model_frame_motion(const Skeleton& skeleton, const MotionClip& clip, const std::string& label) {
  return resample(to_y_up(skeleton, clip, detected_up_axis(skeleton, clip, label, "")), kModelFps);
}

}  // namespace ft
