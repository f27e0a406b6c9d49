// The SMPL-X skeleton (DESIGN §4): 55 joint names, parents and rest joint positions (metres, Y up,
// facing +Z, subject's left = +X).
//
//   ft::Skeleton s = ft::Skeleton::smplx_neutral();          // shipped assets/skeletons/ file
//   int wrist = s.index_of("left_wrist");                     // 20
//   ft::Vec3 off = s.offset(wrist);                           // rest offset from its parent
//
//   // A user's own licensed SMPL-X model file and body shape:
//   ft::SmplxModel model = ft::SmplxModel::load("SMPLX_NEUTRAL.npz");
//   ft::Skeleton fitted = model.skeleton({0.5, -1.0});        // first betas; the rest are zero
#pragma once

#include <string>
#include <vector>

#include "freetalker/base/types.h"

namespace ft {

constexpr int kSmplxJoints = 55;

struct Skeleton {
  std::vector<std::string> names;
  std::vector<int> parents;  // parents[0] == -1; parents[j] < j
  Matrix rest;               // J×3 rest joint positions in metres

  int num_joints() const { return static_cast<int>(names.size()); }
  int index_of(const std::string& name) const;  // throws ft::Error naming the joint when unknown
  Vec3 rest_position(int j) const { return rest.row(j).transpose(); }
  Vec3 offset(int j) const;  // rest(j) − rest(parent(j)); the root's own position for j = 0
  void validate() const;     // throws ft::Error when sizes or parent order are inconsistent

  static Skeleton smplx_neutral();                      // the bundled neutral rest skeleton
  static Skeleton from_json_file(const std::string& path);
};

// A user's SMPL-X model file (never shipped): v_template V×3, shapedirs V×3×B, J_regressor J×V,
// kintree_table 2×J. Only the first 55 joints are used.
struct SmplxModel {
  Matrix v_template;                // V×3
  std::vector<Matrix> shapedirs;    // B matrices of V×3
  Matrix j_regressor;               // J×V
  std::vector<int> parents;         // from kintree_table[0], root = -1

  static SmplxModel load(const std::string& npz_path);
  int num_betas() const { return static_cast<int>(shapedirs.size()); }
  // Rest joints for `betas` (missing trailing betas are zero; extra ones are an error).
  Matrix rest_joints(const std::vector<double>& betas) const;
  Skeleton skeleton(const std::vector<double>& betas) const;
};

}  // namespace ft
