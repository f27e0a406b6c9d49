// Real motion for the data-stage tests, read from ../shared/data.
#pragma once

#include "freetalker/io/smplx_npz.h"
#include "freetalker/motion/motion_clip.h"
#include "test_support.h"

namespace ft_test {

// 90 frames (3 s at 30 fps) of the real BEAT2 talk: arms, fingers and head move.
inline ft::MotionClip beat2_excerpt() {
  const ft::MotionClip full = ft::read_smplx_npz(ft_test::shared_path("data/beat2/2_scott_0_1_1.npz")).clip;
  ft::MotionClip clip(90, 55, full.fps);
  clip.rotations = full.rotations.topRows(90);
  clip.translation = full.translation.topRows(90);
  return clip;
}

}  // namespace ft_test
