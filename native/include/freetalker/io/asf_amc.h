// Acclaim ASF skeletons and AMC motions (CMU, HDM05) read into an ft::BvhFile in metres, so the BVH
// retargeter (data/bvh_retarget.h) applies unchanged.
//
//   ft::AsfSkeleton asf = ft::read_asf("asf/HDM_bd.asf");
//   ft::AmcMotion amc = ft::read_amc("amc/HDM_bd_squat1Reps_001_120.amc", asf);
//   ft::BvhFile bvh = ft::asf_amc_bvh(asf, amc, 120.0);    // AMC has no frame rate; HDM05 and CMU are 120 fps
//   ft::RetargetResult r = ft::retarget_bvh(bvh, smplx, ft::BoneMap::builtin("asf", smplx));
//
// The format, as the Acclaim ASF/AMC specification defines it:
// - ASF sections `:units` (mass, length, angle deg|rad), `:root` (order of the AMC root values, e.g.
//   `TX TY TZ RX RY RZ`; axis = the order of `orientation`'s angles; position; orientation),
//   `:bonedata` (`begin` … `end` per bone: id, name, direction (unit, world frame at rest), length,
//   `axis ax ay az ORDER` (the bone's local frame C in world), dof (rx ry rz; tx ty tz l are refused),
//   limits) and `:hierarchy` (`parent child child …` between begin and end).
// - AMC: `:FULLY-SPECIFIED`, `:DEGREES` or `:RADIANS`, then per frame its number on a line of its own
//   and one line `bone v1 v2 …` per bone with dofs, values in the bone's dof order.
// - A bone's local rotation is L = C · M · C⁻¹, with C from `axis` (angles applied in ORDER about the
//   fixed axes: XYZ gives Rz·Ry·Rx) and M from the frame's dof values likewise (dof rx ry rz gives
//   Rz(rz)·Ry(ry)·Rx(rx)). The root's C comes from `orientation` in `axis` order. A bone starts where
//   its parent ends: its BVH offset is the parent bone's direction · length (zero under the root).
// - Units: lengths are in 1/length inches (VICON's `length 0.45`: 1 unit = 2.54/0.45 cm), turned into
//   metres here; the AMC root translation is added to the ASF root position in the same units.
// Errors name the file and line (or frame) and the field.
#pragma once

#include <string>
#include <vector>

#include "freetalker/base/types.h"
#include "freetalker/io/bvh.h"

namespace ft {

struct AsfBone {
  int id = 0;
  std::string name;
  Vec3 direction = Vec3::UnitY();       // unit, world frame at rest
  double length = 0;                    // file units
  Vec3 axis = Vec3::Zero();             // angles of C, in axis_order, file angle units
  std::string axis_order = "XYZ";
  std::vector<std::string> dof;         // "rx", "ry", "rz" in AMC value order
  int parent = -1;                      // index into bones, −1 = the root
};

struct AsfSkeleton {
  std::string name;
  double mass = 1.0;
  double length = 1.0;                  // `:units length`: 1 file unit = 1/length inch
  bool degrees = true;                  // `:units angle`
  std::vector<std::string> root_order = {"TX", "TY", "TZ", "RX", "RY", "RZ"};
  std::string root_axis = "XYZ";
  Vec3 root_position = Vec3::Zero(), root_orientation = Vec3::Zero();
  std::vector<AsfBone> bones;           // file order; parents from :hierarchy
  double metres_per_unit() const { return 0.0254 / length; }
  int index_of(const std::string& bone) const;  // −1 when absent
};

AsfSkeleton read_asf(const std::string& path);
AsfSkeleton parse_asf(const std::string& text, const std::string& name);  // `name` labels errors

struct AmcMotion {
  bool degrees = true;                  // :DEGREES / :RADIANS (the ASF's angle unit when neither is given)
  std::vector<int> frame_numbers;       // as written (1, 2, …)
  Matrix root;                          // frames × root_order.size(), in the root's order
  std::vector<Matrix> bones;            // per ASF bone: frames × dof.size() (0 columns for bones without dofs)
  int num_frames() const { return static_cast<int>(root.rows()); }
};

// Values are checked against the skeleton: unknown bones, wrong value counts and frames that miss a
// bone with dofs are errors naming the file, line and frame.
AmcMotion read_amc(const std::string& path, const AsfSkeleton& skeleton);
AmcMotion parse_amc(const std::string& text, const std::string& name, const AsfSkeleton& skeleton);

// The motion as a BVH in metres: joint "root" (the ASF root, 6 channels), then one joint per bone,
// named as the bone, depth first in :hierarchy order, rotation channels for bones with dofs; bones
// without children end in an End Site at their own end.
BvhFile asf_amc_bvh(const AsfSkeleton& skeleton, const AmcMotion& motion, double fps = 120.0);

}  // namespace ft
