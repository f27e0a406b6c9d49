// Retargeting any BVH skeleton onto SMPL-X (DESIGN §10): bone-name maps with aliases, rest-pose
// correction, units to metres, Y up, unmapped SMPL-X joints at rest.
//
//   ft::BvhFile bvh = ft::read_bvh("01_01.bvh");
//   ft::BoneMap map = ft::choose_bone_map(bvh, skeleton);       // bone_map.h: best of assets/bone_maps/ (cmu here)
//   ft::RetargetResult r = ft::retarget_bvh(bvh, ft::Skeleton::smplx_neutral(), map);
//   // r.clip: 55-joint SMPL-X clip at 20 fps, Y up, facing +Z; r.units == "cmu", r.mapped_joints == 22
//
// Rest-pose correction: a BVH's rest pose is its OFFSETS with all channels zero, which may be a
// T-pose, an A-pose or anything else. For each mapped SMPL-X joint the rotation A_j that turns the
// SMPL-X rest bone (joint → its mapped child) onto the source's rest bone is computed once (its parent's
// alignment plus the smallest extra swing, since one bone's direction cannot tell its twist); per frame
// the SMPL-X world rotation is G_j = C · G_src · A_j, where C is the small swing that lays the bone
// exactly along the source's posed bone (it absorbs unmapped in-between joints such as BEAT's Neck1).
// The pelvis is a Kabsch fit of the directions to both hips and to the first mapped spine joint (the
// hips alone leave its tilt free). Joints with no mapped child (head, feet, last finger segments) keep
// the source's own rotation through their nearest mapped ancestor's correction; unmapped joints (jaw,
// eyes, fingers of rigs without them) stay at rest.
#pragma once

#include <string>
#include <vector>

#include "freetalker/data/bone_map.h"
#include "freetalker/io/bvh.h"
#include "freetalker/motion/motion_clip.h"
#include "freetalker/motion/skeleton.h"

namespace ft {

struct RetargetConfig {
  // File units: "auto" (from the rest pelvis height: m, cm, mm, inch or cmu = CMU's 0.45-inch
  // unit), or one of those names. metres_per_unit > 0 overrides both.
  std::string units = "auto";
  double metres_per_unit = 0.0;
  // Root translation: "legs" scales the source's root path by SMPL-X leg length / source leg length so
  // planted feet stay planted on SMPL-X's legs; "metres" keeps the source's metres unchanged.
  std::string root_scale = "legs";
  // Per frame, move the body vertically so the lowest SMPL-X foot joint is as high as the source's
  // lowest mapped foot joint (scaled as the root): differing leg proportions would otherwise sink or
  // lift the feet in crouches and jumps.
  bool ground_feet = true;
  double fps = 20.0;                   // output rate (slerp resampling)
  void validate() const;               // throws ft::Error naming the bad field
};

struct RetargetResult {
  MotionClip clip;                     // SMPL-X, 55 joints, Y up, at config.fps
  std::string bone_map;
  int mapped_joints = 0;               // of 55
  std::vector<std::string> unmapped_body_joints;  // of the first 22 (their motion is lost)
  std::vector<std::string> map_problems;          // score_bone_map's anatomical contradictions (bone_map.h)
  std::string units;                   // as used
  double metres_per_unit = 1.0;
  double source_height_m = 0.0;        // rest pelvis height above the lowest joint, metres
  double root_scale = 1.0;             // applied to the source root path in metres
  std::string source_up;               // "+Y", "+Z", ... the source's up axis
  double source_fps = 0.0;
};

RetargetResult retarget_bvh(const BvhFile& bvh, const Skeleton& skeleton, const BoneMap& map,
                            const RetargetConfig& config = {});

}  // namespace ft
