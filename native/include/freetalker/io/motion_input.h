// One way in for a user's motion file: read it, find its up axis, bring it into the project's frame
// (Y up, +Z forward) and, for the model, to 20 fps. The CLI, Python (ft.load_motion) and the converters
// all read motion through here.
//
//   ft::MotionInput in = ft::load_motion("2_scott_0_1_1.npz", ft::Skeleton::smplx_neutral());  // "auto" up
//   in.clip;      // Y up, at the file's own rate;  in.up_axis == "Y" or "Z" as found in the file
//   ft::MotionClip m = ft::model_frame_motion(skeleton, clip, "take.npz");   // detected up → Y up → 20 fps
#pragma once

#include <string>

#include "freetalker/motion/motion_clip.h"
#include "freetalker/motion/skeleton.h"

namespace ft {

struct MotionInput {
  MotionClip clip;        // Y up, at the file's rate
  std::string up_axis;    // the file's up axis: "Y" or "Z"
};

// SMPL-X .npz (AMASS/BEAT2 layout) or a BVH on SMPL-X joint names. `up`: "auto" (detected by forward
// kinematics), "y" or "z" (either case). Throws ft::Error naming the file (unsupported extension,
// unreadable file, an up axis that cannot be detected).
MotionInput load_motion(const std::string& path, const Skeleton& skeleton, const std::string& up = "auto");

// A clip already read (any up axis, any rate) → Y up at the model's 20 fps; errors name `label`.
MotionClip model_frame_motion(const Skeleton& skeleton, const MotionClip& clip, const std::string& label);

}  // namespace ft
