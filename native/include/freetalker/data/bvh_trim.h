// Calibration frames at the ends of a mocap take (DESIGN §10): the T-pose or rest pose a performer
// holds (or an exporter writes) before and after the motion, found and cut before retargeting so a
// training clip does not start by lowering its arms from a T-pose.
//
//   ft::BvhFile bvh = ft::read_bvh("dab.bvh");
//   ft::CalibrationTrim trim = ft::find_calibration_frames(bvh, skeleton, ft::choose_bone_map(bvh, skeleton));
//   // AnimatedDrawings dab: trim.start == 45 (1.2 s of held T-pose, 0.3 s leaving it), trim.end == 0
//   ft::BvhFile kept = ft::trim_bvh(bvh, trim);              // frames [start, frames − end)
//
// A frame is a calibration pose when
//   - it is the file's rest pose: the mean local rotation of the non-root joints is below 3° (an
//     exporter's "all channels zero" frame, e.g. CMU cgspeed files' frame 0 with legs ±17° apart), or
//   - it is a T-pose: both upper arms within 30° of the body's sideways axis (the hips' line, level)
//     and both elbows within 45° of straight (held arms sag, and relaxed elbows bend: AnimatedDrawings'
//     wave_hello holds its T-pose for 3 s with one elbow at 15–35°);
// and the body holds it: no mapped joint moves faster than 0.5 leg lengths per second relative to
// the root (≈ 0.4 m/s on an adult; a held pose jitters at a tenth of that). The leading run of such
// frames (frame 0 counts as held: there is nothing before it) is trimmed together with the frames
// after it that are still in the pose as the body leaves it (arms still out while they start to
// drop: a clip should not teach that motion begins from a T-pose); the same at the end. Standing
// still in any other pose is motion (100STYLE takes end with a second of it), and a take that starts
// moving in a T-pose without holding it keeps it.
#pragma once

#include "freetalker/data/bone_map.h"
#include "freetalker/io/bvh.h"
#include "freetalker/motion/skeleton.h"

namespace ft {

struct CalibrationTrim {
  int start = 0, end = 0;              // source frames dropped at the start and at the end
  double start_s = 0, end_s = 0;       // the same in seconds
};

// Throws ft::Error when every frame is a held calibration pose (nothing would be left), or when the
// map lacks the pelvis and hips.
CalibrationTrim find_calibration_frames(const BvhFile& bvh, const Skeleton& skeleton, const BoneMap& map);
BvhFile trim_bvh(const BvhFile& bvh, const CalibrationTrim& trim);

}  // namespace ft
