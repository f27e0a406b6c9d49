// Realising a choreographer Performance on the SMPL-X skeleton: root, two-bone IK for legs and arms,
// spine and head, hands; and the body measures the plan is made for. The shared pieces every action uses
// (standing, breathing, follow-through, mirroring, smoothing) are in choreo_performance.cc.
//
// Why IK: a planted foot must not move at all while the pelvis sways and bobs above it, and that is only
// exact when the leg angles are solved from the foot's place rather than keyed.
#include <algorithm>
#include <cmath>

#include "choreo/choreo_performance.h"
#include "freetalker/base/error.h"
#include "freetalker/motion/rotations.h"

namespace ft::choreo {
namespace {

// SMPL-X joint indices (skeleton.h order).
constexpr int kPelvis = 0, kSpine1 = 3, kSpine2 = 6, kSpine3 = 9, kNeck = 12, kHead = 15;
constexpr int kHip[2] = {1, 2}, kKnee[2] = {4, 5}, kAnkle[2] = {7, 8}, kFoot[2] = {10, 11};
constexpr int kCollar[2] = {13, 14}, kShoulder[2] = {16, 17}, kElbow[2] = {18, 19}, kWrist[2] = {20, 21};
// First joint of each finger chain (3 joints each): thumb, index, middle, ring, pinky.
constexpr int kFinger[2][5] = {{37, 25, 28, 34, 31}, {52, 40, 43, 49, 46}};

Quat aa(const Vec3& v) { return quat_from_axis_angle(v); }
Quat about(const Vec3& axis, double angle) { return Quat(Eigen::AngleAxisd(angle, axis.normalized())); }
// A left-side rotation as the right side does it: reflect x → −x (the axis-angle's y and z flip).
Quat mirror_quat(const Quat& q) { return Quat(q.w(), q.x(), -q.y(), -q.z()); }

Vec3 perpendicular_part(const Vec3& v, const Vec3& unit_axis, const Vec3& fallback) {
  Vec3 p = v - v.dot(unit_axis) * unit_axis;
  if (p.norm() < 1e-6) p = fallback - fallback.dot(unit_axis) * unit_axis;
  return p.normalized();
}

Mat3 frame(const Vec3& along, const Vec3& across) {
  Mat3 m;
  m.col(0) = along;
  m.col(1) = across;
  m.col(2) = along.cross(across);
  return m;
}

struct TwoBone {
  Quat upper, lower;  // world rotations of the root joint and the middle joint
};

// Two-bone IK. pole_rest: where the middle joint points in the rest pose (knee: forward, elbow: back);
// pole: where it should point. The target is reached exactly when within max_reach · (L1 + L2).
TwoBone solve_two_bone(const Vec3& root, const Vec3& upper_rest, const Vec3& lower_rest, const Vec3& target,
                       const Vec3& pole_rest, const Vec3& pole, double max_reach) {
  const double l1 = upper_rest.norm(), l2 = lower_rest.norm();
  Vec3 to = target - root;
  const double raw = to.norm();
  const Vec3 e = raw > 1e-9 ? Vec3(to / raw) : Vec3(0, -1, 0);
  const double d = std::clamp(raw, std::abs(l1 - l2) + 1e-4, max_reach * (l1 + l2));
  const Vec3 n = perpendicular_part(pole, e, Vec3(0, 0, 1));
  const double cos_a = std::clamp((l1 * l1 + d * d - l2 * l2) / (2 * l1 * d), -1.0, 1.0);
  const Vec3 mid = root + l1 * (cos_a * e + std::sqrt(1 - cos_a * cos_a) * n);
  const Vec3 u0 = upper_rest.normalized(), u1 = (mid - root).normalized();
  const Mat3 f0 = frame(u0, perpendicular_part(pole_rest, u0, Vec3(0, 1, 0)));
  const Mat3 f1 = frame(u1, perpendicular_part(n, u1, Vec3(0, 1, 0)));
  TwoBone out;
  out.upper = Quat(f1 * f0.transpose()).normalized();
  const Vec3 lower_now = out.upper * lower_rest;
  out.lower = (Quat::FromTwoVectors(lower_now, root + d * e - mid) * out.upper).normalized();
  return out;
}

// Relaxed arm of the LEFT side (mirror_quat for the right): lowered from the T-pose to `abduction`
// from vertical, swung forward, elbow flexed (the elbow's rest hinge is +Y; flexion is −Y for the left).
void relaxed_arm(const Vec3& params, double wrist_flex, Quat out[3]) {
  out[0] = about(Vec3::UnitX(), -params.y()) * about(Vec3::UnitZ(), -(kPi / 2 - params.x()));
  out[1] = about(Vec3::UnitY(), -params.z());
  out[2] = about(Vec3::UnitZ(), -wrist_flex);
}

}  // namespace

Body::Body(const Skeleton& s) : skeleton(&s) {
  if (s.num_joints() != kSmplxJoints) throw Error("choreographer: skeleton must have 55 SMPL-X joints");
  const double floor = std::min(s.rest(kFoot[0], 1), s.rest(kFoot[1], 1));
  stand_height = 1e9;
  leg_length = 1e9;
  for (int side = 0; side < 2; ++side) {
    ankle_clearance[side] = s.rest(kAnkle[side], 1) - s.rest(kFoot[side], 1);
    stand_height = std::min(stand_height, ankle_clearance[side] + s.rest(kPelvis, 1) - s.rest(kAnkle[side], 1));
    leg_length = std::min(leg_length, s.offset(kKnee[side]).norm() + s.offset(kAnkle[side]).norm());
  }
  (void)floor;
  hip_width = s.rest(kHip[0], 0) - s.rest(kHip[1], 0);
  const Vec3 toe = s.offset(kFoot[0]);
  toe_out = std::atan2(toe.x(), toe.z());
  ankle_back = 0.5 * (s.rest(kAnkle[0], 2) + s.rest(kAnkle[1], 2)) - s.rest(kPelvis, 2);
}

namespace {

// A little short of full extension, so the IK never snaps a leg or an arm straight.
constexpr double kLegReach = 0.995, kArmReach = 0.985;

Quat root_rotation(const Performance& p, int t) { return (quat_about_y(p.yaw[t]) * aa(p.pelvis_tilt[t])).normalized(); }

// Pelvis height: as wanted, but never so high that a foot is out of reach. The worst shortfall nearby is
// smoothed, so the pelvis is lowered ahead of time and smoothly rather than at the frame that needs it.
std::vector<double> pelvis_height(const Performance& p, const Skeleton& s) {
  std::vector<double> wanted(p.frames), allowed(p.frames);
  for (int t = 0; t < p.frames; ++t) {
    const Quat r0 = root_rotation(p, t);
    wanted[t] = p.pelvis[t].y();
    allowed[t] = 1e9;
    for (int side = 0; side < 2; ++side) {
      const Vec3 hip_offset = r0 * s.offset(kHip[side]);
      const Vec3 ankle = p.feet[side].ankle[t];
      const double reach = kLegReach * (s.offset(kKnee[side]).norm() + s.offset(kAnkle[side]).norm()) - 1e-4;
      const double dx = ankle.x() - (p.pelvis[t].x() + hip_offset.x()), dz = ankle.z() - (p.pelvis[t].z() + hip_offset.z());
      const double flat = std::max(0.0, reach * reach - dx * dx - dz * dz);
      allowed[t] = std::min(allowed[t], ankle.y() + std::sqrt(flat) - hip_offset.y());
    }
  }
  std::vector<double> deficit(p.frames);
  for (int t = 0; t < p.frames; ++t) {
    double worst = 0;
    for (int k = -3; k <= 3; ++k) {
      const int u = std::clamp(t + k, 0, p.frames - 1);
      worst = std::max(worst, wanted[u] - allowed[u]);
    }
    deficit[t] = worst;
  }
  deficit = smooth(deficit, 2.0);
  std::vector<double> height(p.frames);
  for (int t = 0; t < p.frames; ++t) height[t] = std::min(wanted[t] - std::max(0.0, deficit[t]), allowed[t]);
  return height;
}

// One frame's pose, joint by joint from the root down: placing a joint records its local rotation and
// works out its world rotation and position, which the IK of the joints below it starts from.
struct Poser {
  const Skeleton& s;
  MotionClip& clip;
  int t = 0;
  std::vector<Quat> global = std::vector<Quat>(kSmplxJoints);
  std::vector<Vec3> pos = std::vector<Vec3>(kSmplxJoints);

  void place(int j, const Quat& local) {
    clip.set_rotation(t, j, local.normalized());
    const int parent = s.parents[j];
    global[j] = (global[parent] * local).normalized();
    pos[j] = pos[parent] + global[parent] * s.offset(j);
  }
};

// 1. Root: the heading and tilt, at the reachable height.
void place_root(Poser& pose, const Performance& p, double height) {
  const int t = pose.t;
  Vec3 pelvis = p.pelvis[t];
  pelvis.y() = height;
  pose.global[kPelvis] = root_rotation(p, t);
  pose.pos[kPelvis] = pelvis;
  pose.clip.set_rotation(t, kPelvis, pose.global[kPelvis]);
  pose.clip.translation.row(t) = (pelvis - pose.s.rest_position(kPelvis)).transpose();
}

// 2. Legs: knee toward the mean of the body's and the foot's forward; ankle takes the foot's heading.
void place_legs(Poser& pose, const Performance& p) {
  const Skeleton& s = pose.s;
  const int t = pose.t;
  for (int side = 0; side < 2; ++side) {
    const FootTrack& f = p.feet[side];
    const Vec3 hip = pose.pos[kPelvis] + pose.global[kPelvis] * s.offset(kHip[side]);
    const Quat foot = quat_about_y(f.yaw[t]) * about(Vec3::UnitX(), f.pitch[t]);
    const Vec3 pole = pose.global[kPelvis] * Vec3(0, 0, 1) + quat_about_y(f.yaw[t]) * Vec3(0, 0, 1);
    const TwoBone leg = solve_two_bone(hip, s.offset(kKnee[side]), s.offset(kAnkle[side]), f.ankle[t],
                                       Vec3(0, 0, 1), pole, kLegReach);
    pose.place(kHip[side], pose.global[kPelvis].conjugate() * leg.upper);
    pose.place(kKnee[side], leg.upper.conjugate() * leg.lower);
    pose.place(kAnkle[side], leg.lower.conjugate() * foot);
    pose.place(kFoot[side], Quat::Identity());
  }
}

// 3. Spine, neck, head, collars: the plan's local rotations as they are.
void place_spine(Poser& pose, const Performance& p) {
  const int t = pose.t;
  pose.place(kSpine1, aa(p.spine[0][t]));
  pose.place(kSpine2, aa(p.spine[1][t]));
  pose.place(kSpine3, aa(p.spine[2][t]));
  pose.place(kNeck, aa(p.neck[t]));
  pose.place(kHead, aa(p.head[t]));
  for (int j : {22, 23, 24}) pose.place(j, Quat::Identity());  // jaw, eyes
  for (int side = 0; side < 2; ++side) pose.place(kCollar[side], aa(p.collar[side][t]));
}

// The arm's IK solution as local rotations (shoulder, elbow, wrist): the wrist at the chest-frame target,
// the elbow toward the pole; the hand continues the forearm, its palm turned toward the wanted direction,
// then flexed.
void arm_ik(const Poser& pose, const ArmTrack& a, int side, Quat ik[3]) {
  const Skeleton& s = pose.s;
  const int t = pose.t;
  const Quat chest = pose.global[kSpine3];
  const Vec3 shoulder = pose.pos[kCollar[side]] + pose.global[kCollar[side]] * s.offset(kShoulder[side]);
  const TwoBone arm = solve_two_bone(shoulder, s.offset(kElbow[side]), s.offset(kWrist[side]),
                                     pose.pos[kSpine3] + chest * a.target[t], Vec3(0, 0, -1), chest * a.pole[t], kArmReach);
  const Vec3 fingers = (arm.lower * s.offset(kWrist[side])).normalized();
  const Vec3 palm = perpendicular_part(chest * a.palm[t], fingers, chest * Vec3(0, 0, 1));
  Mat3 hand;
  hand.col(0) = side_sign(side) * fingers;  // rest fingers point along ±X, the palm along −Y
  hand.col(1) = -palm;
  hand.col(2) = hand.col(0).cross(hand.col(1));
  Quat flex = about(Vec3::UnitZ(), -a.wrist_flex[t]);
  if (side == 1) flex = mirror_quat(flex);
  ik[0] = pose.global[kCollar[side]].conjugate() * arm.upper;
  ik[1] = arm.upper.conjugate() * arm.lower;
  ik[2] = arm.lower.conjugate() * Quat(hand) * flex;
}

// 4. Arms: relaxed local pose slerped toward the IK solution by `reach`.
void place_arms(Poser& pose, const Performance& p) {
  const int t = pose.t;
  for (int side = 0; side < 2; ++side) {
    const ArmTrack& a = p.arm[side];
    Quat relaxed[3];
    relaxed_arm(a.relaxed[t], a.wrist_flex[t], relaxed);
    if (side == 1)
      for (auto& q : relaxed) q = mirror_quat(q);
    Quat local[3] = {relaxed[0], relaxed[1], relaxed[2]};
    const double w = clamp01(a.reach[t]);
    if (w > 0) {
      Quat ik[3];
      arm_ik(pose, a, side, ik);
      for (int k = 0; k < 3; ++k) local[k] = relaxed[k].slerp(w, ik[k]);
    }
    pose.place(kShoulder[side], local[0]);
    pose.place(kElbow[side], local[1]);
    pose.place(kWrist[side], local[2]);
  }
}

// 5. Fingers: curl about the palm-side axis, the thumb about its own; spread fans index ↔ pinky.
void place_fingers(Poser& pose, const Performance& p) {
  const int t = pose.t;
  for (int side = 0; side < 2; ++side) {
    const HandTrack& h = p.hand[side];
    const double spread_weight[5] = {0, -1.0, 0.0, 0.5, 1.0};
    for (int f = 0; f < 5; ++f) {
      const double c = clamp01(h.curl[t][f]);
      const Vec3 axis = f == 0 ? Vec3(0.8, 0, -0.6) : Vec3(0, 0, -1);
      const double angles[3] = {f == 0 ? deg(30) * c : deg(65) * c, f == 0 ? deg(35) * c : deg(85) * c,
                                f == 0 ? deg(40) * c : deg(55) * c};
      for (int k = 0; k < 3; ++k) {
        Quat q = about(axis, angles[k]);
        if (k == 0 && f > 0) q = about(Vec3::UnitY(), spread_weight[f] * h.spread[t]) * q;
        if (side == 1) q = mirror_quat(q);
        pose.place(kFinger[side][f] + k, q);
      }
    }
  }
}

}  // namespace

MotionClip realise(const Performance& p, const Body& body) {
  MotionClip clip(p.frames, kSmplxJoints, p.fps);
  const std::vector<double> height = pelvis_height(p, *body.skeleton);
  Poser pose{*body.skeleton, clip};
  for (int t = 0; t < p.frames; ++t) {  // parents before children: the IK starts from the posed parents
    pose.t = t;
    place_root(pose, p, height[t]);
    place_legs(pose, p);
    place_spine(pose, p);
    place_arms(pose, p);
    place_fingers(pose, p);
  }
  return clip;
}

}  // namespace ft::choreo
