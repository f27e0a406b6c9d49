#include "motion_input.h"

#include <filesystem>

#include "freetalker/io/bvh.h"
#include "freetalker/base/error.h"
#include "freetalker/io/smplx_npz.h"
#include "freetalker/motion/world_frame.h"

namespace ft::cli {

LoadedMotion load_motion(const std::string& path, const Skeleton& skeleton, const std::string& up) {
  const std::string ext = std::filesystem::path(path).extension().string();
  MotionClip clip;
  if (ext == ".npz") {
    clip = read_smplx_npz(path).clip;
  } else if (ext == ".bvh") {
    clip = smplx_clip_from_bvh(read_bvh(path), skeleton);
  } else {
    throw Error(path + ": unsupported motion file (expected .npz with SMPL-X poses, or .bvh)");
  }
  UpAxis axis;
  if (up == "auto") {
    try {
      axis = detect_up_axis(skeleton, clip);
    } catch (const Error& e) {
      throw Error(path + ": " + e.what() + " (pass --up y or --up z)");
    }
  } else if (up == "y" || up == "Y") {
    axis = UpAxis::Y;
  } else if (up == "z" || up == "Z") {
    axis = UpAxis::Z;
  } else {
    throw Error("--up must be auto, y or z, got '" + up + "'");
  }
  return {to_y_up(skeleton, clip, axis), up_axis_name(axis)};
}

}  // namespace ft::cli
