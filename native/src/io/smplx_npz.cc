// AMASS / BEAT2 SMPL-X npz ↔ MotionClip (DESIGN §4).
//
// AMASS stores SMPL-X poses as T×165 (55 joints); SMPL+H-style exports may hold fewer joints, so
// anything from the 22 body joints up is accepted and the missing joints (hands, jaw, eyes) are
// padded with the identity. Files are written back as T×165 float64 so a round trip is lossless.
#include "freetalker/io/smplx_npz.h"

#include <climits>
#include <cmath>

#include "freetalker/base/error.h"
#include "freetalker/io/npy.h"
#include "freetalker/motion/rotations.h"
#include "io/npy_internal.h"

namespace ft {
namespace {

constexpr int kSmplxJoints = 55;
constexpr int kBodyJoints = 22;  // pelvis .. right wrist: the least a pose can hold

void require_numeric(const NpyArray& array, const std::string& key, const std::string& path) {
  if (array.is_text()) throw Error(path + ": key '" + key + "' holds text, expected numbers");
  for (double v : array.values)
    if (!std::isfinite(v)) throw Error(path + ": key '" + key + "' contains NaN or Inf");
}

Matrix read_poses(const NpzFile& file, const std::string& path) {
  const NpyArray& poses = npz_member(file, "poses", path);
  require_numeric(poses, "poses", path);
  if (poses.shape.size() != 2)
    throw Error(path + ": key 'poses' must be 2-D (frames × 3·joints), has " + std::to_string(poses.shape.size()) +
                " dimensions");
  const std::size_t frames = poses.shape[0], columns = poses.shape[1];
  if (columns % 3 != 0 || columns < 3 * kBodyJoints || columns > 3 * kSmplxJoints)
    throw Error(path + ": key 'poses' has " + std::to_string(columns) +
                " columns; expected 3 per joint for 22 to 55 SMPL-X joints (165 for all)");
  if (frames == 0) throw Error(path + ": key 'poses' has no frames");
  if (frames > static_cast<std::size_t>(INT_MAX)) throw Error(path + ": key 'poses' has too many frames");
  Matrix padded = Matrix::Zero(static_cast<Eigen::Index>(frames), 3 * kSmplxJoints);
  padded.leftCols(static_cast<Eigen::Index>(columns)) = poses.matrix();
  return padded;
}

Matrix read_translation(const NpzFile& file, Eigen::Index frames, const std::string& path) {
  if (!file.count("trans")) return Matrix::Zero(frames, 3);
  const NpyArray& trans = file.at("trans");
  require_numeric(trans, "trans", path);
  if (trans.shape.size() != 2 || trans.shape[1] != 3 || trans.shape[0] != static_cast<std::size_t>(frames))
    throw Error(path + ": key 'trans' must be " + std::to_string(frames) + "×3 to match 'poses', got " +
                describe_shape(trans.shape));
  return trans.matrix();
}

double read_frame_rate(const NpzFile& file, const std::string& path) {
  // BEAT2 spells it mocap_frame_rate, AMASS mocap_framerate.
  for (const char* key : {"mocap_frame_rate", "mocap_framerate"}) {
    const auto found = file.find(key);
    if (found == file.end()) continue;
    const NpyArray& rate = found->second;
    require_numeric(rate, key, path);
    if (rate.values.size() != 1 || !(rate.values[0] > 0.0))
      throw Error(path + ": key '" + key + "' must be one positive number");
    return rate.values[0];
  }
  throw Error(path + ": key 'mocap_frame_rate' (or 'mocap_framerate') missing; the frame rate is unknown");
}

std::string read_gender(const NpzFile& file, const std::string& path) {
  const auto found = file.find("gender");
  if (found == file.end()) return "neutral";
  // Unicode and byte-string genders both arrive as text (npy.cc reads '|S' into `text`).
  if (!found->second.is_text()) throw Error(path + ": key 'gender' must be text such as 'neutral'");
  return found->second.text.empty() ? "neutral" : found->second.text;
}

}  // namespace

SmplxMotion read_smplx_npz(const std::string& path) { return smplx_motion_from_npz(read_npz(path), path); }

SmplxMotion smplx_motion_from_npz(const NpzFile& file, const std::string& path) {
  const Matrix poses = read_poses(file, path);
  SmplxMotion motion;
  motion.clip.fps = read_frame_rate(file, path);
  motion.clip.rotations = quats_from_axis_angles(poses);
  motion.clip.translation = read_translation(file, poses.rows(), path);
  if (file.count("betas")) {
    const NpyArray& betas = file.at("betas");
    require_numeric(betas, "betas", path);
    motion.betas = betas.values;
  }
  motion.gender = read_gender(file, path);
  return motion;
}

NpzFile smplx_npz_members(const SmplxMotion& motion, const std::string& path) {
  const MotionClip& clip = motion.clip;
  try {
    clip.validate();
  } catch (const Error& e) {
    throw Error(path + ": " + e.what());
  }
  if (clip.joints() > kSmplxJoints)
    throw Error(path + ": SMPL-X npz holds at most 55 joints, the clip has " + std::to_string(clip.joints()));
  Matrix poses = Matrix::Zero(clip.frames(), 3 * kSmplxJoints);
  poses.leftCols(3 * clip.joints()) = axis_angles_from_quats(clip.rotations);

  NpzFile file;
  file["poses"] = NpyArray::from_matrix(poses, NpyDType::f64);
  file["trans"] = NpyArray::from_matrix(clip.translation, NpyDType::f64);
  if (!motion.betas.empty())
    file["betas"] = NpyArray::from_values({motion.betas.size()}, motion.betas, NpyDType::f64);
  file["mocap_frame_rate"] = NpyArray::from_scalar(clip.fps, NpyDType::f64);
  file["gender"] = NpyArray::from_string(motion.gender.empty() ? "neutral" : motion.gender);
  return file;
}

void write_smplx_npz(const std::string& path, const SmplxMotion& motion) {
  write_npz(path, smplx_npz_members(motion, path), /*compress=*/true);
}

}  // namespace ft
