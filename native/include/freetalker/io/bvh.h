// BVH motion capture files: a reader for any well-formed hierarchy and a writer for SMPL-X motion.
//
//   ft::BvhFile bvh = ft::read_bvh("01_01.bvh");              // any skeleton, any channel order
//   ft::Matrix world = ft::bvh_world_positions(bvh);         // T × 3J in the file's units
//
//   ft::write_smplx_bvh("talk.bvh", ft::Skeleton::smplx_neutral(), clip);   // metres, Y up, ZXY
//   ft::MotionClip back = ft::smplx_clip_from_bvh(ft::read_bvh("talk.bvh"), skeleton);  // lossless
#pragma once

#include <string>
#include <vector>

#include "freetalker/motion/motion_clip.h"
#include "freetalker/motion/skeleton.h"

namespace ft {

enum class BvhChannel { Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation };
const char* bvh_channel_name(BvhChannel channel);  // "Xposition", ... as written in files
inline int bvh_channel_axis(BvhChannel channel) { return static_cast<int>(channel) % 3; }  // 0 = X, 1 = Y, 2 = Z
inline bool is_rotation_channel(BvhChannel channel) { return static_cast<int>(channel) >= 3; }

struct BvhJoint {
  std::string name;
  int parent = -1;
  Vec3 offset = Vec3::Zero();
  std::vector<BvhChannel> channels;
  int channel_offset = 0;          // first column of this joint in `motion`
  bool has_end_site = false;
  Vec3 end_site = Vec3::Zero();
};

struct BvhFile {
  std::vector<BvhJoint> joints;    // in file order; parents precede children
  double frame_time = 1.0 / 30.0;  // seconds
  Matrix motion;                   // frames × total channels, rotations in degrees as in the file

  int num_frames() const { return static_cast<int>(motion.rows()); }
  int num_channels() const { return static_cast<int>(motion.cols()); }
  int index_of(const std::string& name) const;  // -1 when absent
  // Local rotation and translation of a joint in one frame (channel order honoured).
  Quat local_rotation(int frame, int joint) const;
  Vec3 local_translation(int frame, int joint) const;  // offset, or position channels when present
  // Throws ft::Error unless: one root, first; parents precede children; each joint's channel columns
  // lie inside `motion`, whose width is the total channel count; values finite; frame_time > 0.
  void validate() const;
};

BvhFile read_bvh(const std::string& path);
BvhFile parse_bvh(const std::string& text, const std::string& name);  // `name` labels errors
void write_bvh(const std::string& path, const BvhFile& bvh);  // atomic (temp file + rename)
// The text write_bvh writes: joints nested depth-first, each value as the shortest decimal that
// reads back to the same double: parse_bvh(format_bvh(b)) reproduces b exactly, joints in depth-first order.
std::string format_bvh(const BvhFile& bvh);
// A BVH written a chunk of frames at a time: the text up to "Frame Time:" for a file of `frames`
// frames, then the motion lines of each chunk (same joints, in order); together, format_bvh's text.
std::string format_bvh_header(const BvhFile& bvh, int frames);
void append_bvh_frames(std::string& out, const BvhFile& bvh);

Matrix bvh_world_positions(const BvhFile& bvh);  // T × 3J

enum class BvhRotationOrder { ZXY, XYZ };
// SMPL-X skeleton + clip → BVH (metres, Y up, joint names = SMPL-X names, root has 6 channels).
// Joints are listed depth-first; root position = rest pelvis + translation; leaves get an End Site.
// Angles are rounded to 1e-6° and positions to 1e-8 m so the written file stays compact.
BvhFile smplx_bvh(const Skeleton& skeleton, const MotionClip& clip, BvhRotationOrder order = BvhRotationOrder::ZXY);
void write_smplx_bvh(const std::string& path, const Skeleton& skeleton, const MotionClip& clip,
                     BvhRotationOrder order = BvhRotationOrder::ZXY);
// The inverse: a BVH on the SMPL-X joint names back to a clip (joints matched by name, each with
// its SMPL-X parent, else ft::Error listing them). fps = 1 / frame_time, snapped to a whole number
// within 1e-4 relative (files print frame times with few digits).
MotionClip smplx_clip_from_bvh(const BvhFile& bvh, const Skeleton& skeleton);

}  // namespace ft
