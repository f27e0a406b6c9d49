// AMASS / BEAT2-style SMPL-X motion files (DESIGN §4): poses T×165 axis-angle in SMPL-X joint order,
// trans T×3, betas, mocap_frame_rate, gender.
//
//   ft::SmplxMotion m = ft::read_smplx_npz("2_scott_0_1_1.npz");   // m.clip at the file's rate
//   ft::write_smplx_npz("out.npz", m);
//
// Up axis: files are read as they are (AMASS is Z-up, BEAT2 is Y-up); callers convert.
#pragma once

#include <string>
#include <vector>

#include "freetalker/io/npy.h"
#include "freetalker/motion/motion_clip.h"

namespace ft {

struct SmplxMotion {
  MotionClip clip;               // 55 joints, rotations from `poses`, translation from `trans`
  std::vector<double> betas;     // as stored (may be empty)
  std::string gender = "neutral";
};

SmplxMotion read_smplx_npz(const std::string& path);
// The same from an archive already read (`path` labels errors), so callers need not read it twice.
SmplxMotion smplx_motion_from_npz(const NpzFile& file, const std::string& path);
void write_smplx_npz(const std::string& path, const SmplxMotion& motion);
// The members write_smplx_npz writes (poses, trans, betas, mocap_frame_rate, gender), for callers that add
// their own (generate adds joint positions and per-frame segment indices). `path` names errors.
NpzFile smplx_npz_members(const SmplxMotion& motion, const std::string& path);

}  // namespace ft
