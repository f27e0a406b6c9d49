// A motion clip: local joint rotations and root translation over time (DESIGN §4).
//
//   ft::MotionClip clip(/*frames=*/60, /*joints=*/55, /*fps=*/30.0);   // identity pose, zero root
//   clip.set_rotation(t, j, ft::quat_from_axis_angle({0, 0, 0.3}));
//   clip.translation.row(t) << 0.0, 0.1, 0.0;
//   ft::MotionClip at20 = ft::resample(clip, 20.0);                     // slerp + linear, never decimation
//
// Translation is SMPL-X `trans`: the posed pelvis sits at rest_pelvis + trans, and the root rotation
// turns the body about the pelvis joint.
#pragma once

#include "freetalker/base/types.h"

namespace ft {

struct MotionClip {
  double fps = 20.0;
  Matrix rotations;    // T × 4J, joint j's local rotation as (w, x, y, z) at columns 4j..4j+3
  Matrix translation;  // T × 3

  MotionClip() = default;
  MotionClip(int frames, int joints, double fps);  // identity rotations, zero translation

  int frames() const { return static_cast<int>(rotations.rows()); }
  int joints() const { return static_cast<int>(rotations.cols() / 4); }
  double duration() const { return frames() / fps; }
  Quat rotation(int t, int j) const;
  void set_rotation(int t, int j, const Quat& q);
  void validate() const;  // throws ft::Error for bad fps, shapes, NaN or non-unit quaternions
};

// Resample to `fps` by slerp (rotations) and linear interpolation (translation). The output covers
// the same duration: frame k sits at time k / fps, frames = floor((T − 1) · fps / fps_in) + 1.
MotionClip resample(const MotionClip& clip, double fps);

// resample()'s arithmetic, for code that resamples a stream chunk by chunk (motion_stream.h):
// how many frames it gives, and which two input frames (and weight u of the second) output frame k blends.
int resampled_frame_count(int in_frames, double in_fps, double out_fps);
struct ResampleTap {
  int i0 = 0, i1 = 0;
  double u = 0;
};
ResampleTap resample_tap(int out_frame, int in_frames, double in_fps, double out_fps);

}  // namespace ft
