// SmartBody skeletons (.sk) and motions (.skm) read into an ft::BvhFile, so the BVH retargeter
// (data/bvh_retarget.h) applies unchanged.
//
//   ft::SmartBodySkeleton sk = ft::read_smartbody_skeleton("Gestures2/skeletons/ChrBrad2.sk");  // or a .bvh
//   ft::SmartBodyMotion m = ft::read_smartbody_motion("Gestures2/motions/ChrBrad@Idle01_BeatLowBt01.skm");
//   ft::BvhFile bvh = ft::smartbody_bvh(sk, m);      // rest pose = the .sk rest pose, metres, 30 fps
//   ft::RetargetResult r = ft::retarget_bvh(bvh, smplx, ft::BoneMap::builtin("smartbody", smplx));
//
// What the files hold (checked on the USC ICT sets in ../shared/data/smartbody):
// - .sk: `root NAME { ... }` / `joint NAME { ... }` blocks nested as the tree, each with
//   `offset x y z` (in the parent's frame), `prerot axis x y z ang DEGREES` (a fixed rotation: the
//   joint's frame before its channel turns it) and `channel XPos|YPos|ZPos|Quat [value] [free | lim a b]`;
//   `set_name`, `skeleton` and `end` at the top. A joint's local rotation is prerot · q, its local
//   translation offset + (XPos, YPos, ZPos).
// - .skm: `SkMotion`, `name "..."`, `channels N` then N lines `JOINT TYPE` (the joints named as in the
//   skeleton, in any order), `frames N` then N lines `kt TIME fr VALUES`: one number per position
//   channel, three per Quat channel — the rotation vector (axis · angle in radians). Lines after the
//   frames (`ready time: 0.43`, `stroke time: ...`, `noise_joints: "..."`) are kept as metadata.
// - PNGestures' skeleton is a BVH (`pnskeleton.bvh`): prerot is identity and the motion's position
//   channels add to the BVH offsets in the BVH's units (cm).
//
// smartbody_bvh bakes prerot into the result: with C_j the product of prerots from the root down to
// j (the joint's rest frame), the BVH offset is C_parent · offset, the BVH local rotation is
// C_j · q · C_j⁻¹ and the BVH rest pose (channels zero) is the SmartBody rest pose, so the retargeter's
// rest-pose correction sees the real standing pose rather than an arbitrary tangle of joint frames.
// Errors name the file and line (or frame) and the field.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "freetalker/base/types.h"
#include "freetalker/io/bvh.h"

namespace ft {

enum class SkChannel { XPos, YPos, ZPos, Quat };
const char* sk_channel_name(SkChannel channel);  // "XPos", ... as written in the files

struct SmartBodyJoint {
  std::string name;
  int parent = -1;
  Vec3 offset = Vec3::Zero();           // in the parent's frame
  Quat prerot = Quat::Identity();
  std::vector<SkChannel> channels;      // declared in the skeleton
  std::vector<double> initial;          // each channel's value in the .sk (0 when not given; unused for Quat)
  bool has_end_site = false;            // BVH skeletons only
  Vec3 end_site = Vec3::Zero();
};

struct SmartBodySkeleton {
  std::string name;                     // set_name, else the file stem
  std::vector<SmartBodyJoint> joints;   // parents precede children; joint 0 is the root
  int index_of(const std::string& joint) const;  // −1 when absent
};

// .sk text; `.bvh` files go through read_bvh (identity prerots). Throws ft::Error naming the file and line.
SmartBodySkeleton read_smartbody_skeleton(const std::string& path);
SmartBodySkeleton parse_smartbody_skeleton(const std::string& text, const std::string& name);
SmartBodySkeleton smartbody_skeleton_from_bvh(const BvhFile& bvh, const std::string& name);

struct SmartBodyMotion {
  struct Channel {
    std::string joint;
    SkChannel type = SkChannel::Quat;
    int column = 0;                     // first column in `values` (Quat channels take three)
  };
  std::string name;                     // the `name` line, else the file stem
  std::vector<Channel> channels;
  std::vector<double> times;            // kt of each frame, seconds
  Matrix values;                        // frames × columns
  std::vector<std::pair<std::string, std::string>> metadata;  // "ready time" → "0.433333", ...
  // Frames per second from the first and last kt (30 or 24 in the ICT sets), snapped to a whole
  // number within 1e-3 relative since kt is printed with 6 decimals; 30 for a single frame.
  double fps() const;
};

SmartBodyMotion read_smartbody_motion(const std::string& path);
SmartBodyMotion parse_smartbody_motion(const std::string& text, const std::string& name);

// The motion on the skeleton as a BVH (prerots baked as above). Joints keep their skeleton names and
// order; a joint gets rotation channels when the skeleton or the motion gives it a Quat, position
// channels when either gives it a position (the root always). Motion channels whose joint the
// skeleton lacks are skipped and, when `ignored` is given, their joint names listed there.
// Channels the motion leaves out stay at the skeleton's initial value (rest).
BvhFile smartbody_bvh(const SmartBodySkeleton& skeleton, const SmartBodyMotion& motion,
                      std::vector<std::string>* ignored = nullptr);

}  // namespace ft
