// Bone maps: which joint of a BVH rig stands for each SMPL-X joint (DESIGN §10), and the automatic
// choice among the built-in maps by how much of the body a map finds AND whether what it finds is a
// body (the chains hang together, left is left, legs are below the spine).
//
//   ft::BvhFile bvh = ft::read_bvh("Angry_FW.bvh");
//   ft::BoneMapScore s = ft::score_bone_map(bvh, skeleton, ft::BoneMap::builtin("cmu", skeleton));
//   // s.body_joints == 21 (cmu finds no spine1 in 100STYLE), s.problems empty
//   ft::BoneMap map = ft::choose_bone_map(bvh, skeleton);      // "100style": 22 body joints, no problems
//
// Files (assets/bone_maps/<name>.txt, format in docs/DATASETS.md): one line per SMPL-X joint,
//   smplx_joint  SourceName [AliasName ...]      # comment
// The first alias present in the BVH and not taken by an earlier line wins; names compare without
// case and without a "namespace:" prefix (Mixamo's "mixamorig:").
#pragma once

#include <string>
#include <vector>

#include "freetalker/io/bvh.h"
#include "freetalker/motion/skeleton.h"

namespace ft {

// SMPL-X's body: the first 22 joints (pelvis … wrists); the rest are jaw, eyes and fingers.
inline constexpr int kSmplxBodyJoints = 22;

struct BoneMap {
  struct Entry {
    std::string smplx;                 // SMPL-X joint name
    std::vector<std::string> aliases;  // source names, in order of preference
  };
  std::string name;                    // "cmu", or the file's stem
  std::vector<Entry> entries;

  // Throws ft::Error naming `label` and the line for unknown SMPL-X joints, duplicates or empty lines.
  static BoneMap parse(const std::string& text, const std::string& label, const Skeleton& skeleton);
  static BoneMap load(const std::string& path, const Skeleton& skeleton);
  // assets/bone_maps/<name>.txt, one per rig naming (builtin_names(); SOURCES.md there says where each
  // rig's names come from): "100style", "animated_drawings", "beat", "cmu" (both CMU name sets),
  // "mixamo", "perception_neuron", "smplx" (SMPL-X's own names, e.g. BVH files freetalker wrote), ...
  static BoneMap builtin(const std::string& name, const Skeleton& skeleton);
  static std::vector<std::string> builtin_names();

  // SMPL-X joint index → BVH joint index, −1 when unmapped.
  std::vector<int> resolve(const BvhFile& bvh, const Skeleton& skeleton) const;
};

// How well a map fits a BVH. `problems` are anatomical contradictions in the rest pose, e.g.
// "left_shoulder ← LeftHip does not hang below left_collar ← LeftCollar" (an arm mapped to a leg),
// "left_knee ← RightKnee is on the body's right" or "left_ankle ← LeftWrist is not below the hips".
struct BoneMapScore {
  std::string map;
  int body_joints = 0;                 // of the first 22 SMPL-X joints, resolved
  int joints = 0;                      // of all 55
  int entries_resolved = 0, entries = 0;
  bool pelvis_and_hips = false;        // resolved: they fix the body's axes and carry the root path
  std::vector<std::string> problems;
  bool usable() const;                 // pelvis_and_hips
  // body_joints − 3 per problem: one contradiction outweighs a few more joints found, so a map that
  // finds every name but wires an arm to a leg loses to one that finds a little less, consistently.
  int score() const;
};

BoneMapScore score_bone_map(const BvhFile& bvh, const Skeleton& skeleton, const BoneMap& map);

// The built-in map with the best score(); ties go to more joints in all, then to the map whose
// entries the file resolves most completely (the map written for this rig), then to builtin_names()
// order. Throws when no map finds the pelvis and both hips (the file is then not a humanoid any map knows).
BoneMap choose_bone_map(const BvhFile& bvh, const Skeleton& skeleton);

// Whether BVH joint `ancestor` is `joint` or lies above it in the hierarchy.
bool is_bvh_ancestor(const BvhFile& bvh, int ancestor, int joint);
// The rest pose a map is judged on: every joint at its parent + OFFSET, in file units and axes (not
// the all-channels-zero frame, which collapses rigs whose joints have position channels, such as
// Perception Neuron's).
std::vector<Vec3> bvh_rest_pose(const BvhFile& bvh);

}  // namespace ft
