// Moving whole motions between world frames: Z-up datasets (AMASS) into the project's Y-up frame.
//
//   ft::UpAxis up = ft::detect_up_axis(skel, clip);             // from where the head is, by FK
//   ft::MotionClip y_up = ft::to_y_up(skel, clip, up);          // identity when already Y up
//   ft::MotionClip turned = ft::transform_world(skel, clip, ft::quat_about_y(M_PI), ft::Vec3::Zero());
#pragma once

#include "freetalker/motion/motion_clip.h"
#include "freetalker/motion/skeleton.h"

namespace ft {

enum class UpAxis { Y, Z };

// p' = rotation · (p − shift) applied to the whole body: root rotation pre-multiplied, SMPL-X
// translation adjusted so the pelvis lands where the rotated pelvis should be.
MotionClip transform_world(const Skeleton& skeleton, const MotionClip& clip, const Quat& rotation, const Vec3& shift);

// The axis along which the head sits above the pelvis, averaged over the clip (throws for an
// upside-down or lying clip where neither +Y nor +Z dominates).
UpAxis detect_up_axis(const Skeleton& skeleton, const MotionClip& clip);
MotionClip to_y_up(const Skeleton& skeleton, const MotionClip& clip, UpAxis up);
const char* up_axis_name(UpAxis up);

}  // namespace ft
