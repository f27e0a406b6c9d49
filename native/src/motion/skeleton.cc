#include "freetalker/motion/skeleton.h"

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "freetalker/base/assets.h"
#include "freetalker/base/file_checks.h"
#include "freetalker/base/error.h"
#include "freetalker/io/npy.h"

namespace ft {

int Skeleton::index_of(const std::string& name) const {
  for (int j = 0; j < num_joints(); ++j)
    if (names[j] == name) return j;
  throw Error("skeleton: no joint named '" + name + "'");
}

Vec3 Skeleton::offset(int j) const {
  const int p = parents[j];
  return p < 0 ? rest_position(j) : Vec3(rest_position(j) - rest_position(p));
}

void Skeleton::validate() const {
  const int n = num_joints();
  if (n == 0) throw Error("skeleton: no joints");
  if (static_cast<int>(parents.size()) != n || rest.rows() != n || rest.cols() != 3)
    throw Error("skeleton: " + std::to_string(n) + " names but " + std::to_string(parents.size()) + " parents and " +
                std::to_string(rest.rows()) + "×" + std::to_string(rest.cols()) + " rest positions");
  if (parents[0] != -1) throw Error("skeleton: joint 0 must be the root (parent -1)");
  for (int j = 1; j < n; ++j)
    if (parents[j] < 0 || parents[j] >= j)
      throw Error("skeleton: joint " + std::to_string(j) + " ('" + names[j] + "') has parent " +
                  std::to_string(parents[j]) + "; parents must precede their children");
  if (!rest.allFinite()) throw Error("skeleton: rest positions contain NaN or Inf");
}

Skeleton Skeleton::from_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open skeleton file (" + os_error_text(errno) + ")");
  nlohmann::json doc;
  try {
    in >> doc;
    Skeleton s;
    s.names = doc.at("joint_names").get<std::vector<std::string>>();
    s.parents = doc.at("parents").get<std::vector<int>>();
    const auto rows = doc.at("rest_positions_m").get<std::vector<std::vector<double>>>();
    s.rest.resize(static_cast<Eigen::Index>(rows.size()), 3);
    for (std::size_t j = 0; j < rows.size(); ++j) {
      if (rows[j].size() != 3) throw Error(path + ": rest_positions_m[" + std::to_string(j) + "] must have 3 numbers");
      for (int c = 0; c < 3; ++c) s.rest(static_cast<Eigen::Index>(j), c) = rows[j][c];
    }
    s.validate();
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": not a valid skeleton file: " + e.what());
  } catch (const Error& e) {
    const std::string what = e.what();
    throw Error(what.rfind(path, 0) == 0 ? what : path + ": " + what);
  }
}

Skeleton Skeleton::smplx_neutral() {
  static const Skeleton cached = from_json_file(assets_dir() + "/skeletons/smplx_neutral_rest_skeleton.json");
  return cached;
}

namespace {

const std::vector<std::string>& smplx_joint_names() {
  static const std::vector<std::string> names = Skeleton::smplx_neutral().names;
  return names;
}

}  // namespace

SmplxModel SmplxModel::load(const std::string& npz_path) {
  const NpzFile file = read_npz(npz_path);
  SmplxModel m;
  const NpyArray& vt = npz_member(file, "v_template", npz_path);
  if (vt.shape.size() != 2 || vt.shape[1] != 3)
    throw Error(npz_path + ": v_template must be V×3");
  m.v_template = vt.matrix();
  const Eigen::Index verts = m.v_template.rows();

  const NpyArray& jr = npz_member(file, "J_regressor", npz_path);
  if (jr.shape.size() != 2 || jr.shape[1] != static_cast<std::size_t>(verts))
    throw Error(npz_path + ": J_regressor must be J×" + std::to_string(verts) + " (a dense array)");
  if (jr.shape[0] < static_cast<std::size_t>(kSmplxJoints))
    throw Error(npz_path + ": J_regressor has " + std::to_string(jr.shape[0]) + " joints, SMPL-X needs 55");
  m.j_regressor = jr.matrix().topRows(kSmplxJoints);

  const NpyArray& sd = npz_member(file, "shapedirs", npz_path);
  if (sd.shape.size() != 3 || sd.shape[0] != static_cast<std::size_t>(verts) || sd.shape[1] != 3)
    throw Error(npz_path + ": shapedirs must be " + std::to_string(verts) + "×3×B");
  const std::size_t betas = sd.shape[2];
  m.shapedirs.assign(betas, Matrix::Zero(verts, 3));
  for (std::size_t v = 0; v < static_cast<std::size_t>(verts); ++v)
    for (std::size_t c = 0; c < 3; ++c)
      for (std::size_t b = 0; b < betas; ++b) m.shapedirs[b](v, c) = sd.values[(v * 3 + c) * betas + b];

  const NpyArray& kt = npz_member(file, "kintree_table", npz_path);
  if (kt.shape.size() != 2 || kt.shape[0] != 2 || kt.shape[1] < static_cast<std::size_t>(kSmplxJoints))
    throw Error(npz_path + ": kintree_table must be 2×J with J ≥ 55");
  const std::size_t cols = kt.shape[1];
  m.parents.resize(kSmplxJoints);
  for (int j = 0; j < kSmplxJoints; ++j) {
    const double p = kt.values[j];  // row 0; the root is stored as -1 or as uint32 max
    m.parents[j] = (j == 0 || p < 0 || p >= static_cast<double>(cols)) ? -1 : static_cast<int>(p);
  }
  if (!m.v_template.allFinite() || !m.j_regressor.allFinite())
    throw Error(npz_path + ": model arrays contain NaN or Inf");
  return m;
}

Matrix SmplxModel::rest_joints(const std::vector<double>& betas) const {
  if (static_cast<int>(betas.size()) > num_betas())
    throw Error("SMPL-X model: " + std::to_string(betas.size()) + " betas given but the model has " +
                std::to_string(num_betas()) + " shape components");
  Matrix vertices = v_template;
  for (std::size_t b = 0; b < betas.size(); ++b) vertices += betas[b] * shapedirs[b];
  return j_regressor * vertices;
}

Skeleton SmplxModel::skeleton(const std::vector<double>& betas) const {
  Skeleton s;
  s.names = smplx_joint_names();
  s.parents = parents;
  s.rest = rest_joints(betas);
  s.validate();
  return s;
}

}  // namespace ft
