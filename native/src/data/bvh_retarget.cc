// BVH → SMPL-X retargeting: source frame and units, rest-pose corrected rotations, the root path
// (bvh_retarget.h; the bone maps themselves are bone_map.cc).
#include "freetalker/data/bvh_retarget.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "freetalker/base/error.h"
#include "freetalker/motion/rotations.h"

namespace ft {

namespace {

// The signed coordinate axis closest to v: 0..2 = +X..+Z, 3..5 = −X..−Z.
int snapped_axis(const Vec3& v) {
  int axis = 0;
  v.cwiseAbs().maxCoeff(&axis);
  return v[axis] >= 0 ? axis : axis + 3;
}
Vec3 axis_vector(int snapped) { return (snapped < 3 ? 1.0 : -1.0) * Vec3::Unit(snapped % 3); }
std::string axis_label(int snapped) { return std::string(snapped < 3 ? "+" : "-") + "XYZ"[snapped % 3]; }

struct UnitChoice {
  const char* name;
  double metres;
};
// Two source joints closer than this fraction of the rest hip width are one point: a bone between
// them has no direction (CMU's LowerBack, LHipJoint, lowerneck and collars start where their parent is).
constexpr double kApartFraction = 0.01;

constexpr UnitChoice kUnits[] = {{"m", 1.0}, {"cm", 0.01}, {"mm", 0.001}, {"inch", 0.0254}, {"cmu", 0.0254 / 0.45}};

}  // namespace

void RetargetConfig::validate() const {
  bool known = units == "auto";
  for (const auto& unit : kUnits) known = known || units == unit.name;
  if (!known) throw Error("retarget: 'units' must be auto, m, cm, mm, inch or cmu, got '" + units + "'");
  if (!(metres_per_unit >= 0) || !std::isfinite(metres_per_unit)) throw Error("retarget: 'metres_per_unit' must be ≥ 0");
  if (root_scale != "legs" && root_scale != "metres")
    throw Error("retarget: 'root_scale' must be legs or metres, got '" + root_scale + "'");
  if (!(fps > 0 && fps <= 1000)) throw Error("retarget: 'fps' must lie in (0, 1000]");
}

namespace {

// SMPL-X joint → source joint (−1 = unmapped). The pelvis and both hips are required: they fix the
// body's axes and carry the root path.
std::vector<int> resolve_sources(const BvhFile& bvh, const Skeleton& skeleton, const BoneMap& map, RetargetResult& result) {
  const std::vector<int> src = map.resolve(bvh, skeleton);
  for (int j : {0, 1, 2})
    if (src[j] < 0) throw Error("bone map '" + map.name + "' finds no source bone for '" + skeleton.names[j] + "' in this BVH");
  result.bone_map = map.name;
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    if (src[j] >= 0) result.mapped_joints++;
    else if (j < kSmplxBodyJoints) result.unmapped_body_joints.push_back(skeleton.names[j]);
  }
  result.map_problems = score_bone_map(bvh, skeleton, map).problems;
  return src;
}

// Source frame → SMPL-X frame (Y up, left +X, facing +Z), snapped to a signed axis permutation so a
// slightly leaning rest pose does not tilt the whole clip.
Mat3 source_frame(const Skeleton& skeleton, const BoneMap& map, const std::vector<int>& src, const std::vector<Vec3>& rest,
                  RetargetResult& result) {
  int up_joint = -1;
  for (const char* name : {"head", "neck", "spine3", "spine2", "spine1"})
    if (up_joint < 0) up_joint = src[skeleton.index_of(name)];
  if (up_joint < 0) throw Error("bone map '" + map.name + "' maps no spine, neck or head joint, so the up axis is unknown");
  const int up = snapped_axis(rest[up_joint] - rest[src[0]]);
  const int across = snapped_axis(rest[src[1]] - rest[src[2]]);
  if (up % 3 == across % 3) throw Error("BVH rest pose: the hips line up with the spine; cannot tell the body's axes");
  const Vec3 a = axis_vector(across), u = axis_vector(up);
  Mat3 world;
  world.row(0) = a.transpose();
  world.row(1) = u.transpose();
  world.row(2) = a.cross(u).transpose();
  result.source_up = axis_label(up);
  return world;
}

// Units from the rest pelvis height: the given ones, else the one that puts the pelvis nearest 0.95 m
// (config.units picks one by name; "auto" fails when none comes within a factor of 1.5).
void choose_units(const RetargetConfig& config, double pelvis_height, RetargetResult& result) {
  result.metres_per_unit = config.metres_per_unit;
  result.units = "given";
  if (result.metres_per_unit <= 0) {
    double best = 1e300;
    for (const auto& unit : kUnits) {
      const double miss = std::abs(std::log(std::max(pelvis_height * unit.metres, 1e-12) / 0.95));
      if ((config.units == "auto" && miss < best) || config.units == unit.name) best = miss, result.units = unit.name, result.metres_per_unit = unit.metres;
    }
    if (config.units == "auto" && best > std::log(1.5))
      throw Error("BVH units: the rest pelvis is " + std::to_string(pelvis_height) +
                  " file units above the feet, which fits none of m, cm, mm, inch or cmu; pass --units or --scale");
  }
}

// The rest pose in the SMPL-X frame and in metres; the pelvis height above the lowest joint or end
// site decides the units.
std::vector<Vec3> rest_in_metres(const BvhFile& bvh, const RetargetConfig& config, const Mat3& world,
                                 const std::vector<Vec3>& rest, int pelvis, RetargetResult& result) {
  const int S = static_cast<int>(bvh.joints.size());
  std::vector<Vec3> rest_w(S);
  double lowest = std::numeric_limits<double>::infinity();
  for (int s = 0; s < S; ++s) {
    rest_w[s] = world * rest[s];
    lowest = std::min(lowest, rest_w[s].y());
    if (bvh.joints[s].has_end_site) lowest = std::min(lowest, (world * (rest[s] + bvh.joints[s].end_site)).y());
  }
  const double pelvis_height = rest_w[pelvis].y() - lowest;
  choose_units(config, pelvis_height, result);
  const double mpu = result.metres_per_unit;
  result.source_height_m = pelvis_height * mpu;
  for (auto& p : rest_w) p *= mpu;
  return rest_w;
}

Vec3 smplx_dir(const Skeleton& skeleton, int j, int c) { return Vec3(skeleton.rest_position(c) - skeleton.rest_position(j)); }

// The pelvis rotation that best turns SMPL-X's pelvis → target directions into the source's (positions
// `p` per source joint, in the SMPL-X frame). Unmapped joints between the pelvis and a target move with
// the pelvis, so SMPL-X's rest direction to the target is also its posed one in the pelvis frame.
Quat pelvis_rotation(const Skeleton& skeleton, const std::vector<int>& src, const std::vector<int>& targets,
                     const std::vector<Vec3>& p) {
  std::vector<Vec3> from, to;
  for (int c : targets) from.push_back(smplx_dir(skeleton, 0, c)), to.push_back(p[src[c]] - p[src[0]]);
  return align_directions(from, to);
}

// The pelvis's fit targets: per SMPL-X child of the pelvis (hips, spine1), the first mapped joint down
// that chain (spine1, else spine2, spine3, neck, head) that lies below the source pelvis and away from
// it in the rest pose. The spine target is what pins the pelvis's tilt: the two hips alone lie on one
// line, which leaves the rotation about that line free. It came out flipped for 100STYLE mapped without
// a spine1 (trunk upside down, head 0.84 m above the feet) and tilted for CMU, whose LowerBack starts
// exactly at the root (a zero direction, which the fit ignores): spine2 stands in for it there.
std::vector<int> pelvis_targets(const BvhFile& bvh, const std::vector<int>& src, const std::vector<std::vector<int>>& children,
                                const std::vector<Vec3>& rest_w) {
  const double apart = kApartFraction * (rest_w[src[1]] - rest_w[src[2]]).norm();
  std::vector<int> targets;
  for (int c : children[0]) {
    for (int j = c; j >= 0;) {
      if (src[j] >= 0 && is_bvh_ancestor(bvh, src[0], src[j]) && (rest_w[src[j]] - rest_w[src[0]]).norm() > apart) {
        targets.push_back(j);
        break;
      }
      j = children[j].empty() ? -1 : children[j].front();  // spine3's first child is the neck
    }
  }
  return targets;
}

// The SMPL-X child whose direction defines joint j's alignment: the first mapped child that lies below
// j in the source too; spine3 tries the neck first, a wrist its middle, index, ring and pinky fingers.
int primary_child(const BvhFile& bvh, const Skeleton& skeleton, const std::vector<int>& src,
                  const std::vector<int>& children, int j) {
  std::vector<int> order = children;
  const auto prefer = [&](const char* name) {
    const int k = skeleton.index_of(name);
    if (std::find(order.begin(), order.end(), k) != order.end()) order.insert(order.begin(), k);
  };
  if (skeleton.names[j] == "spine3") prefer("neck");
  if (skeleton.names[j].find("wrist") != std::string::npos) {
    const std::string side = skeleton.names[j].substr(0, skeleton.names[j].find('_'));
    for (const char* finger : {"_pinky1", "_ring1", "_index1", "_middle1"}) prefer((side + finger).c_str());
  }
  for (int c : order)
    if (src[c] >= 0 && src[c] != src[j] && is_bvh_ancestor(bvh, src[j], src[c])) return c;
  return -1;
}

// The source joint that joint j's primary bone aims at: the primary child's, or, where that one sits
// on top of j in the rest pose (CMU's lowerneck starts exactly at Chest2), the next mapped joint down
// the same SMPL-X chain that does not: a zero-length source bone has no direction to follow.
int aim_of(const BvhFile& bvh, const std::vector<int>& src, const std::vector<std::vector<int>>& children,
           const std::vector<Vec3>& rest_w, double apart, int j, int primary) {
  for (int c = primary; c >= 0; c = children[c].empty() ? -1 : children[c].front()) {
    if (src[c] >= 0 && is_bvh_ancestor(bvh, src[j], src[c]) && (rest_w[src[c]] - rest_w[src[j]]).norm() > apart) return src[c];
  }
  return src[primary];
}

// Per SMPL-X joint: the rest alignment A_j and the child whose direction defines it.
struct RestAlignment {
  std::vector<int> primary;          // −1: no mapped child to aim at (the joint keeps its ancestor's A)
  std::vector<int> aim;              // per primary: the source joint its bone follows (aim_of)
  std::vector<int> pelvis_targets;   // pelvis_targets()
  std::vector<Quat> align;
};

RestAlignment rest_alignment(const BvhFile& bvh, const Skeleton& skeleton, const std::vector<int>& src,
                             const std::vector<Vec3>& rest_w) {
  const int J = skeleton.num_joints();
  std::vector<std::vector<int>> children(J);
  for (int j = 1; j < J; ++j) children[skeleton.parents[j]].push_back(j);
  RestAlignment rest;
  rest.primary.assign(J, -1);
  rest.aim.assign(J, -1);
  const double apart = kApartFraction * (rest_w[src[1]] - rest_w[src[2]]).norm();
  for (int j = 1; j < J; ++j) {
    if (src[j] >= 0) rest.primary[j] = primary_child(bvh, skeleton, src, children[j], j);
    if (rest.primary[j] >= 0) rest.aim[j] = aim_of(bvh, src, children, rest_w, apart, j, rest.primary[j]);
  }
  rest.pelvis_targets = pelvis_targets(bvh, src, children, rest_w);
  rest.align.assign(J, Quat::Identity());
  rest.align[0] = pelvis_rotation(skeleton, src, rest.pelvis_targets, rest_w);
  // Each alignment starts from its nearest mapped ancestor's and adds only the swing this bone needs:
  // one bone's direction cannot tell its twist, and inheriting keeps a chain (arm, fingers) consistent,
  // so a rigidly lowered arm (A-pose) is undone exactly.
  const std::vector<int>& primary = rest.primary;
  std::vector<Quat>& align = rest.align;
  for (int j = 1; j < J; ++j) {
    if (src[j] < 0) continue;
    int k = skeleton.parents[j];
    while (k > 0 && src[k] < 0) k = skeleton.parents[k];
    align[j] = align[k];
    if (primary[j] >= 0)
      align[j] = (Quat::FromTwoVectors(align[k] * smplx_dir(skeleton, j, primary[j]), rest_w[rest.aim[j]] - rest_w[src[j]]) * align[k]).normalized();
  }
  return rest;
}

// Root path scale: SMPL-X leg length over the source's (hip → knee → ankle, both sides); 1 unless
// root_scale is "legs" and the source maps both legs.
double root_path_scale(const Skeleton& skeleton, const std::vector<int>& src, const std::vector<Vec3>& rest_w,
                       const RetargetConfig& config) {
  const auto leg = [&](const char* side, bool smplx) {
    const std::string s(side);
    const int h = skeleton.index_of(s + "_hip"), k = skeleton.index_of(s + "_knee"), f = skeleton.index_of(s + "_ankle");
    if (smplx) return (skeleton.rest_position(k) - skeleton.rest_position(h)).norm() + (skeleton.rest_position(f) - skeleton.rest_position(k)).norm();
    if (src[k] < 0 || src[f] < 0) return -1.0;
    return (rest_w[src[k]] - rest_w[src[h]]).norm() + (rest_w[src[f]] - rest_w[src[k]]).norm();
  };
  const double source_legs = leg("left", false) + leg("right", false);
  if (config.root_scale == "legs" && leg("left", false) > 0 && leg("right", false) > 0)
    return (leg("left", true) + leg("right", true)) / source_legs;
  return 1.0;
}

// The joints that ground the body, per side: the ball of the foot, else the ankle.
std::vector<int> ground_joints(const std::vector<int>& src) {
  std::vector<int> ground;
  for (const auto& pair : {std::pair<int, int>{10, 7}, {11, 8}})
    if (src[pair.first] >= 0) ground.push_back(pair.first);
    else if (src[pair.second] >= 0) ground.push_back(pair.second);
  return ground;
}

// 1 / frame time, snapped to a whole number when it is one up to the file's rounding.
double source_fps(const BvhFile& bvh) {
  double fps = 1.0 / bvh.frame_time;
  if (std::abs(fps - std::round(fps)) < 1e-4 * fps) fps = std::round(fps);
  return fps;
}

// Frame t of the source by forward kinematics (g_src global rotations, p_src positions), then into the
// SMPL-X frame: G' = W·G·Wᵀ (rest = identity stays identity), p' = W·p in metres.
void source_pose(const BvhFile& bvh, int t, const Mat3& world, const Quat& world_q, double mpu, std::vector<Quat>& g_src,
                 std::vector<Vec3>& p_src) {
  const int S = static_cast<int>(bvh.joints.size());
  for (int s = 0; s < S; ++s) {
    const int parent = bvh.joints[s].parent;
    const Quat local = bvh.local_rotation(t, s);
    const Vec3 offset = bvh.local_translation(t, s);
    g_src[s] = parent < 0 ? local : g_src[parent] * local;
    p_src[s] = parent < 0 ? offset : Vec3(p_src[parent] + g_src[parent] * offset);
  }
  for (int s = 0; s < S; ++s) g_src[s] = (world_q * g_src[s] * world_q.conjugate()).normalized(), p_src[s] = world * p_src[s] * mpu;
}

// SMPL-X global rotations g of one source frame: a mapped joint takes its source bone's rotation times
// its rest alignment, then swings so its primary bone points where the source's does; an unmapped joint
// moves with its parent.
void smplx_rotations(const Skeleton& skeleton, const std::vector<int>& src, const RestAlignment& rest,
                     const std::vector<Quat>& g_src, const std::vector<Vec3>& p_src, std::vector<Quat>& g) {
  g[0] = pelvis_rotation(skeleton, src, rest.pelvis_targets, p_src);
  for (int j = 1; j < skeleton.num_joints(); ++j) {
    const int s = src[j], primary = rest.primary[j];
    if (s < 0) {
      g[j] = g[skeleton.parents[j]];
      continue;
    }
    Quat q = (g_src[s] * rest.align[j]).normalized();
    if (primary >= 0) {
      const Vec3 target = p_src[rest.aim[j]] - p_src[s];
      if (target.norm() > 1e-9) q = (Quat::FromTwoVectors(q * smplx_dir(skeleton, j, primary), target) * q).normalized();
    }
    g[j] = q;
  }
}

// The pelvis follows the source hips' midpoint (the legs carry the body), scaled to SMPL-X's legs.
Vec3 pelvis_position(const Skeleton& skeleton, const std::vector<int>& src, const RetargetConfig& config, double root_scale,
                     const std::vector<int>& ground, const std::vector<Quat>& g, const std::vector<Vec3>& p_src) {
  const Vec3 smplx_hip_mid = 0.5 * (skeleton.rest_position(1) + skeleton.rest_position(2));
  Vec3 hip_mid = 0.5 * (p_src[src[1]] + p_src[src[2]]);
  if (config.root_scale == "legs") hip_mid *= root_scale;
  Vec3 pelvis = hip_mid + g[0] * (skeleton.rest_position(0) - smplx_hip_mid);
  if (config.ground_feet && !ground.empty()) {
    // Legs whose thigh : shin proportions differ from SMPL-X's reach a different depth when bent (a
    // crouch would push a foot through the floor); lift or lower the body so the lowest foot is as
    // high as the source's, scaled.
    const int J = skeleton.num_joints();
    std::vector<Vec3> p(J);
    p[0] = pelvis;
    for (int j = 1; j < J; ++j) p[j] = p[skeleton.parents[j]] + g[skeleton.parents[j]] * skeleton.offset(j);
    double source_low = 1e300, smplx_low = 1e300;
    for (int j : ground) source_low = std::min(source_low, p_src[src[j]].y()), smplx_low = std::min(smplx_low, p[j].y());
    pelvis.y() += (config.root_scale == "legs" ? root_scale : 1.0) * source_low - smplx_low;
  }
  return pelvis;
}

}  // namespace

RetargetResult retarget_bvh(const BvhFile& bvh, const Skeleton& skeleton, const BoneMap& map, const RetargetConfig& config) {
  config.validate();
  bvh.validate();
  if (bvh.num_frames() < 1) throw Error("BVH has no frames");
  // The rest pose decides the mapping, the source's axes and units, and each joint's alignment...
  RetargetResult result;
  const std::vector<int> src = resolve_sources(bvh, skeleton, map, result);
  const std::vector<Vec3> rest = bvh_rest_pose(bvh);
  const Mat3 world = source_frame(skeleton, map, src, rest, result);
  const Quat world_q(world);
  const std::vector<Vec3> rest_w = rest_in_metres(bvh, config, world, rest, src[0], result);
  const RestAlignment alignment = rest_alignment(bvh, skeleton, src, rest_w);
  result.root_scale = root_path_scale(skeleton, src, rest_w, config);
  const std::vector<int> ground = ground_joints(src);

  // ...then every frame is posed through them at the source's rate and resampled once at the end.
  const double fps = source_fps(bvh);
  result.source_fps = fps;
  const int T = bvh.num_frames(), J = skeleton.num_joints(), S = static_cast<int>(bvh.joints.size());
  MotionClip clip(T, J, fps);
  std::vector<Quat> g_src(S), g(J);
  std::vector<Vec3> p_src(S);
  for (int t = 0; t < T; ++t) {
    source_pose(bvh, t, world, world_q, result.metres_per_unit, g_src, p_src);
    smplx_rotations(skeleton, src, alignment, g_src, p_src, g);
    for (int j = 0; j < J; ++j) {
      const Quat local = j == 0 ? g[0] : Quat(g[skeleton.parents[j]].conjugate() * g[j]);
      clip.set_rotation(t, j, local.normalized());
    }
    const Vec3 pelvis = pelvis_position(skeleton, src, config, result.root_scale, ground, g, p_src);
    clip.translation.row(t) = (pelvis - skeleton.rest_position(0)).transpose();
  }
  result.clip = std::abs(fps - config.fps) < 1e-9 ? clip : resample(clip, config.fps);
  return result;
}

}  // namespace ft
