#include "freetalker/motion/motion_clip.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "freetalker/base/error.h"
#include "freetalker/motion/rotations.h"

namespace ft {

MotionClip::MotionClip(int frames, int joints, double fps_) : fps(fps_) {
  if (frames < 0 || joints <= 0) throw Error("motion clip: frames must be ≥ 0 and joints > 0");
  rotations = Matrix::Zero(frames, 4 * joints);
  for (int j = 0; j < joints; ++j) rotations.col(4 * j).setOnes();
  translation = Matrix::Zero(frames, 3);
}

Quat MotionClip::rotation(int t, int j) const { return quat_from_wxyz(&rotations(t, 4 * j)); }

void MotionClip::set_rotation(int t, int j, const Quat& q) { quat_to_wxyz(q, &rotations(t, 4 * j)); }

void MotionClip::validate() const {
  if (!(fps > 0.0) || !std::isfinite(fps)) throw Error("motion clip: fps must be a positive number, got " + std::to_string(fps));
  if (rotations.cols() % 4 != 0 || rotations.cols() == 0)
    throw Error("motion clip: rotations must have 4 columns per joint, got " + std::to_string(rotations.cols()));
  if (translation.cols() != 3 || translation.rows() != rotations.rows())
    throw Error("motion clip: translation must be " + std::to_string(rotations.rows()) + "×3, got " +
                std::to_string(translation.rows()) + "×" + std::to_string(translation.cols()));
  if (!rotations.allFinite()) throw Error("motion clip: rotations contain NaN or Inf");
  if (!translation.allFinite()) throw Error("motion clip: translation contains NaN or Inf");
  for (int t = 0; t < frames(); ++t)
    for (int j = 0; j < joints(); ++j) {
      const double n = rotations.block<1, 4>(t, 4 * j).norm();
      if (std::abs(n - 1.0) > 1e-3)
        throw Error("motion clip: rotation of joint " + std::to_string(j) + " at frame " + std::to_string(t) +
                    " is not a unit quaternion (norm " + std::to_string(n) + ")");
    }
}

int resampled_frame_count(int in_frames, double in_fps, double out_fps) {
  if (in_frames <= 0) return 0;
  // The small epsilon keeps e.g. 30→20 fps of 31 frames at exactly 21 frames despite rounding.
  return static_cast<int>(std::floor((in_frames - 1) * out_fps / in_fps + 1e-9)) + 1;
}

ResampleTap resample_tap(int out_frame, int in_frames, double in_fps, double out_fps) {
  const double src = out_frame * in_fps / out_fps;
  ResampleTap tap;
  tap.i0 = static_cast<int>(std::floor(src));
  if (tap.i0 >= in_frames - 1) tap.i0 = std::max(0, in_frames - 2);
  tap.i1 = std::min(tap.i0 + 1, in_frames - 1);
  tap.u = std::clamp(src - tap.i0, 0.0, 1.0);
  return tap;
}

MotionClip resample(const MotionClip& clip, double fps) {
  clip.validate();
  if (!(fps > 0.0) || !std::isfinite(fps)) throw Error("resample: target fps must be positive");
  const int in_frames = clip.frames();
  MotionClip out(resampled_frame_count(in_frames, clip.fps, fps), clip.joints(), fps);
  for (int k = 0; k < out.frames(); ++k) {
    const ResampleTap tap = resample_tap(k, in_frames, clip.fps, fps);
    out.translation.row(k) = (1.0 - tap.u) * clip.translation.row(tap.i0) + tap.u * clip.translation.row(tap.i1);
    for (int j = 0; j < clip.joints(); ++j)
      out.set_rotation(k, j, slerp(clip.rotation(tap.i0, j), clip.rotation(tap.i1, j), tap.u));
  }
  return out;
}

}  // namespace ft
