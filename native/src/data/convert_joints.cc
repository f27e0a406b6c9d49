// 3D joint-position files (HumanML3D new_joints) → SMPL-X fit → training dataset (joints_fit.h).
#include "freetalker/data/convert_joints.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "freetalker/base/constants.h"
#include "freetalker/base/error.h"
#include "freetalker/io/npy.h"

namespace ft {
namespace fs = std::filesystem;

namespace {

Matrix read_joint_positions(const std::string& path) {
  const NpyArray array = read_npy(path);
  const auto& shape = array.shape;
  const bool t_j_3 = shape.size() == 3 && shape[1] == kBodyJointCount && shape[2] == 3;
  const bool t_66 = shape.size() == 2 && shape[1] == 3 * kBodyJointCount;
  if ((!t_j_3 && !t_66) || array.is_text())
    throw Error(path + ": expected T × 22 × 3 joint positions (HumanML3D new_joints) or T × 66");
  const Eigen::Index frames = static_cast<Eigen::Index>(shape[0]);
  Matrix positions = Eigen::Map<const Matrix>(array.values.data(), frames, 3 * kBodyJointCount);
  if (!positions.allFinite()) throw Error(path + ": joint positions contain NaN or infinity");
  return positions;
}

}  // namespace

ConvertSummary convert_joints(const std::vector<std::string>& files, const JointsConvertOptions& joints,
                              const ConvertOptions& options) {
  joints.fit.validate();
  if (!(joints.fps > 0 && joints.fps <= 1000)) throw Error("convert joints: 'fps' must lie in (0, 1000]");
  if (files.empty()) throw Error("convert joints: no input files");
  std::vector<std::string> recordings;
  for (const auto& file : files) recordings.push_back(fs::path(file).stem().string());
  DatasetWriter writer(options, "joints", recordings);
  const Skeleton skeleton = Skeleton::smplx_neutral();
  for (const auto& file : files) {
    const std::string stem = fs::path(file).stem().string();
    writer.begin(file);
    writer.attempt(file, [&] {
      const Matrix positions = read_joint_positions(file);
      const JointsFit fit = fit_smplx_to_joints(skeleton, positions, joints.fps, joints.fit, {}, options.cancel);
      DatasetClip clip;
      clip.id = stem;
      clip.motion = dataset_motion_features(skeleton, resample(fit.clip, kModelFps));
      if (!joints.texts_dir.empty()) {
        std::ifstream in(fs::path(joints.texts_dir) / (stem + ".txt"));
        for (std::string line; std::getline(in, line);) {
          const std::string caption = line.substr(0, line.find('#'));
          if (caption.find_first_not_of(" \t\r") != std::string::npos) clip.captions.push_back(caption);
        }
      }
      char remark[256];
      std::snprintf(remark, sizeof remark, "%s: fit residual %.2f cm mean joint distance (worst frame %.2f cm); target "
                    "bones differ from SMPL-X's by %.2f cm on average", stem.c_str(), 100 * fit.mean_error_m,
                    100 * fit.max_error_m, 100 * fit.bone_length_mismatch_m);
      writer.add(stem, std::move(clip));
      writer.note(remark);
    });
  }
  return writer.finish();
}

}  // namespace ft
