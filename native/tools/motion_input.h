// Loading a motion for CLI commands: SMPL-X npz (AMASS/BEAT2 layout) or a BVH on SMPL-X joint names,
// brought into the project's Y-up frame.
#pragma once

#include <string>

#include "freetalker/motion/motion_clip.h"
#include "freetalker/motion/skeleton.h"

namespace ft::cli {

struct LoadedMotion {
  MotionClip clip;        // Y up, at the file's rate
  std::string up_axis;    // as found in the file
};

// up: "auto" (detect by FK), "y" or "z".
LoadedMotion load_motion(const std::string& path, const Skeleton& skeleton, const std::string& up);

}  // namespace ft::cli
