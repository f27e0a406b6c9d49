// Joint-position files (HumanML3D new_joints) → a training dataset (DESIGN §10): SMPL-X fitted to the
// positions by joints_fit.h.
//
//   ft::convert_joints({"new_joints/012314.npy"}, {}, opt);     // opt: ft::ConvertOptions (dataset_writer.h)
#pragma once

#include <string>
#include <vector>

#include "freetalker/data/dataset_writer.h"
#include "freetalker/data/joints_fit.h"

namespace ft {

struct JointsConvertOptions {
  double fps = 20.0;                 // rate of the position files (HumanML3D: 20)
  std::string texts_dir;             // HumanML3D texts/ (<stem>.txt, whole-clip captions only); optional
  JointsFitConfig fit;
};

// .npy files of T × 22 × 3 (or T × 66) positions → fitted SMPL-X → one clip each (id = file stem),
// source "joints"; each file's residual is a line of the summary's notes.
ConvertSummary convert_joints(const std::vector<std::string>& files, const JointsConvertOptions& joints,
                              const ConvertOptions& options);

}  // namespace ft
