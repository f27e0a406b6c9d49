// Realising a choreographer Performance on the SMPL-X skeleton: root, two-bone IK for legs and arms,
// spine and head, hands. Also the shared pieces every action uses: standing, breathing, follow-through,
// mirroring and smoothing.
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
Vec3 mirror_aa(const Vec3& v) { return Vec3(v.x(), -v.y(), -v.z()); }
Vec3 mirror_point(const Vec3& v) { return Vec3(-v.x(), v.y(), v.z()); }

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

std::vector<double> smooth(const std::vector<double>& x, double sigma) {
  if (sigma <= 0 || x.size() < 2) return x;
  const int radius = static_cast<int>(std::ceil(3 * sigma)), n = static_cast<int>(x.size());
  std::vector<double> w(2 * radius + 1), out(x.size());
  for (int k = -radius; k <= radius; ++k) w[k + radius] = std::exp(-0.5 * k * k / (sigma * sigma));
  for (int i = 0; i < n; ++i) {
    double sum = 0, total = 0;
    for (int k = -radius; k <= radius; ++k) {
      sum += w[k + radius] * x[std::clamp(i + k, 0, n - 1)];
      total += w[k + radius];
    }
    out[i] = sum / total;
  }
  return out;
}

std::vector<Vec3> smooth(const std::vector<Vec3>& x, double sigma) {
  std::vector<Vec3> out(x.size());
  for (int c = 0; c < 3; ++c) {
    std::vector<double> column(x.size());
    for (size_t i = 0; i < x.size(); ++i) column[i] = x[i][c];
    column = smooth(column, sigma);
    for (size_t i = 0; i < x.size(); ++i) out[i][c] = column[i];
  }
  return out;
}

Performance stand_still(const Body& body, int frames, double fps, double stance_width) {
  Performance p;
  p.frames = frames;
  p.fps = fps;
  const auto n = static_cast<size_t>(frames);
  p.pelvis.assign(n, Vec3(0, body.stand_height - 0.01, 0));
  p.yaw.assign(n, 0.0);
  p.pelvis_tilt.assign(n, Vec3::Zero());
  p.support.assign(n, 0.0);
  for (int side = 0; side < 2; ++side) {
    FootTrack& f = p.feet[side];
    f.ankle.assign(n, Vec3(side_sign(side) * stance_width / 2, body.ankle_clearance[side], body.ankle_back));
    f.yaw.assign(n, -side_sign(side) * 0.6 * body.toe_out);  // keep ~40 % of the rest toe-out
    f.pitch.assign(n, 0.0);
    f.planted.assign(n, true);
    ArmTrack& a = p.arm[side];
    a.reach.assign(n, 0.0);
    a.target.assign(n, Vec3(side_sign(side) * 0.2, -0.3, 0.2));
    a.pole.assign(n, Vec3(side_sign(side) * 0.5, -1, -0.5));
    a.palm.assign(n, Vec3(0, 0, 1));
    a.relaxed.assign(n, Vec3(0.12, 0.04, 0.25));
    a.wrist_flex.assign(n, 0.1);
    p.hand[side].curl.assign(n, {0.2, 0.25, 0.32, 0.38, 0.45});
    p.hand[side].spread.assign(n, 0.04);
    p.collar[side].assign(n, Vec3::Zero());
  }
  for (auto& s : p.spine) s.assign(n, Vec3::Zero());
  p.neck.assign(n, Vec3::Zero());
  p.head.assign(n, Vec3::Zero());
  return p;
}

void pelvis_from_feet(Performance& p, const Body& body, double dip) {
  p.support = smooth(p.support, 0.09 * p.fps);
  std::vector<Vec3> centre(p.frames);
  std::vector<double> yaw(p.frames);
  for (int t = 0; t < p.frames; ++t) {
    const Vec3& l = p.feet[0].ankle[t];
    const Vec3& r = p.feet[1].ankle[t];
    const double w = std::clamp(p.support[t], -1.0, 1.0);
    centre[t] = 0.5 * (l + r) + 0.5 * w * (l - r);
    yaw[t] = 0.5 * (p.feet[0].yaw[t] + p.feet[1].yaw[t]);  // the toe-in offsets cancel
  }
  yaw = smooth(yaw, 0.12 * p.fps);
  centre = smooth(centre, 0.1 * p.fps);
  for (int t = 0; t < p.frames; ++t) {
    const Vec3 back = quat_about_y(yaw[t]) * Vec3(0, 0, body.ankle_back);
    p.pelvis[t] = Vec3(centre[t].x() - back.x(), body.stand_height - dip, centre[t].z() - back.z());
    p.yaw[t] = yaw[t];
    // Weight on the left raises the left hip and drops the unloaded right one; the spine levels the chest.
    const double roll = 0.07 * std::clamp(p.support[t], -1.0, 1.0);
    p.pelvis_tilt[t].z() += roll;
    p.spine[0][t].z() -= 0.5 * roll;
    p.spine[1][t].z() -= 0.35 * roll;
  }
}

void add_breathing_and_hands(Performance& p, Rng& rng, double liveliness) {
  const double breath_hz = rng.uniform(0.2, 0.33), breath_phase = rng.uniform(0, 2 * kPi);
  const double breath = rng.uniform(0.008, 0.018);
  Wiggle head_yaw(rng, 0.12), head_pitch(rng, 0.15), finger[2][5], elbow[2];
  for (auto& hand : finger)
    for (auto& f : hand) f = Wiggle(rng, rng.uniform(0.35, 0.8));
  for (auto& e : elbow) e = Wiggle(rng, 0.25);
  for (int t = 0; t < p.frames; ++t) {
    const double time = p.time(t);
    const double b = std::sin(2 * kPi * breath_hz * time + breath_phase);
    p.spine[1][t].x() -= 0.5 * breath * b;  // inhaling lifts the chest (a slight extension)
    p.spine[2][t].x() -= breath * b;
    p.head[t].x() += 0.8 * breath * b;
    p.head[t].y() += liveliness * deg(2.0) * head_yaw(time);
    p.head[t].x() += liveliness * deg(1.5) * head_pitch(time);
    for (int side = 0; side < 2; ++side) {
      p.collar[side][t].z() += side_sign(side) * 0.4 * breath * b;
      p.arm[side].relaxed[t].z() += 0.05 * liveliness * elbow[side](time);
      for (int f = 0; f < 5; ++f) {
        double& c = p.hand[side].curl[t][f];
        c = clamp01(c + 0.09 * liveliness * finger[side][f](time));
      }
    }
  }
}

void add_follow_through(Performance& p) {
  // A damped spring (2.2 Hz, ζ = 0.5) chases the torso's summed rotation; the head and neck get the lag
  // (target − spring), so they trail a bow or a turn of the chest and settle with a small overshoot.
  const double omega = 2 * kPi * 2.2, zeta = 0.5, dt = 1.0 / p.fps;
  Vec3 pos = p.spine[0][0] + p.spine[1][0] + p.spine[2][0], vel = Vec3::Zero();
  for (int t = 0; t < p.frames; ++t) {
    const Vec3 target = p.spine[0][t] + p.spine[1][t] + p.spine[2][t];
    for (int sub = 0; sub < 4; ++sub) {  // sub-steps keep the explicit integration stable at 20 fps
      const Vec3 acc = omega * omega * (target - pos) - 2 * zeta * omega * vel;
      vel += acc * (dt / 4);
      pos += vel * (dt / 4);
    }
    const Vec3 lag = pos - target;
    p.neck[t] += 0.35 * lag;
    p.head[t] += 0.45 * lag;
  }
}

void mirror(Performance& p) {
  for (auto& v : p.pelvis) v = mirror_point(v);
  for (auto& y : p.yaw) y = -y;
  for (auto& v : p.pelvis_tilt) v = mirror_aa(v);
  for (auto& s : p.support) s = -s;
  std::swap(p.feet[0], p.feet[1]);
  for (auto& f : p.feet) {
    for (auto& v : f.ankle) v = mirror_point(v);
    for (auto& y : f.yaw) y = -y;
  }
  for (auto& chain : p.spine)
    for (auto& v : chain) v = mirror_aa(v);
  for (auto& v : p.neck) v = mirror_aa(v);
  for (auto& v : p.head) v = mirror_aa(v);
  std::swap(p.collar[0], p.collar[1]);
  for (auto& c : p.collar)
    for (auto& v : c) v = mirror_aa(v);
  std::swap(p.arm[0], p.arm[1]);
  for (auto& a : p.arm)
    for (auto* track : {&a.target, &a.pole, &a.palm})
      for (auto& v : *track) v = mirror_point(v);
  std::swap(p.hand[0], p.hand[1]);
  // Recorded variation names sides too ("hand": "left"): the mirror image uses the other one.
  for (auto& [key, value] : p.params.items()) {
    if (value == "left") value = "right";
    else if (value == "right") value = "left";
  }
}

MotionClip realise(const Performance& p, const Body& body) {
  const Skeleton& s = *body.skeleton;
  MotionClip clip(p.frames, kSmplxJoints, p.fps);
  constexpr double kLegReach = 0.995, kArmReach = 0.985;
  const auto root_rotation = [&](int t) { return (quat_about_y(p.yaw[t]) * aa(p.pelvis_tilt[t])).normalized(); };

  // 1. Pelvis height: as wanted, but never so high that a foot is out of reach (smoothly lowered).
  std::vector<double> wanted(p.frames), allowed(p.frames);
  for (int t = 0; t < p.frames; ++t) {
    const Quat r0 = root_rotation(t);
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

  std::vector<Quat> global(kSmplxJoints);
  std::vector<Vec3> pos(kSmplxJoints);
  const auto place = [&](int t, int j, const Quat& local) {
    clip.set_rotation(t, j, local.normalized());
    const int parent = s.parents[j];
    global[j] = (global[parent] * local).normalized();
    pos[j] = pos[parent] + global[parent] * s.offset(j);
  };
  for (int t = 0; t < p.frames; ++t) {
    Vec3 pelvis = p.pelvis[t];
    pelvis.y() = std::min(wanted[t] - std::max(0.0, deficit[t]), allowed[t]);
    global[kPelvis] = root_rotation(t);
    pos[kPelvis] = pelvis;
    clip.set_rotation(t, kPelvis, global[kPelvis]);
    clip.translation.row(t) = (pelvis - s.rest_position(kPelvis)).transpose();

    // 2. Legs: knee toward the mean of the body's and the foot's forward; ankle takes the foot's heading.
    for (int side = 0; side < 2; ++side) {
      const FootTrack& f = p.feet[side];
      const Vec3 hip = pos[kPelvis] + global[kPelvis] * s.offset(kHip[side]);
      const Quat foot = quat_about_y(f.yaw[t]) * about(Vec3::UnitX(), f.pitch[t]);
      const Vec3 pole = global[kPelvis] * Vec3(0, 0, 1) + quat_about_y(f.yaw[t]) * Vec3(0, 0, 1);
      const TwoBone leg = solve_two_bone(hip, s.offset(kKnee[side]), s.offset(kAnkle[side]), f.ankle[t],
                                         Vec3(0, 0, 1), pole, kLegReach);
      place(t, kHip[side], global[kPelvis].conjugate() * leg.upper);
      place(t, kKnee[side], leg.upper.conjugate() * leg.lower);
      place(t, kAnkle[side], leg.lower.conjugate() * foot);
      place(t, kFoot[side], Quat::Identity());
    }
    // 3. Spine, neck, head, collars.
    place(t, kSpine1, aa(p.spine[0][t]));
    place(t, kSpine2, aa(p.spine[1][t]));
    place(t, kSpine3, aa(p.spine[2][t]));
    place(t, kNeck, aa(p.neck[t]));
    place(t, kHead, aa(p.head[t]));
    for (int j : {22, 23, 24}) place(t, j, Quat::Identity());  // jaw, eyes
    for (int side = 0; side < 2; ++side) place(t, kCollar[side], aa(p.collar[side][t]));

    // 4. Arms: relaxed local pose slerped toward the IK solution by `reach`.
    for (int side = 0; side < 2; ++side) {
      const ArmTrack& a = p.arm[side];
      Quat relaxed[3];
      relaxed_arm(a.relaxed[t], a.wrist_flex[t], relaxed);
      if (side == 1)
        for (auto& q : relaxed) q = mirror_quat(q);
      Quat local[3] = {relaxed[0], relaxed[1], relaxed[2]};
      const double w = clamp01(a.reach[t]);
      if (w > 0) {
        const Quat chest = global[kSpine3];
        const Vec3 shoulder = pos[kCollar[side]] + global[kCollar[side]] * s.offset(kShoulder[side]);
        const TwoBone arm = solve_two_bone(shoulder, s.offset(kElbow[side]), s.offset(kWrist[side]),
                                           pos[kSpine3] + chest * a.target[t], Vec3(0, 0, -1), chest * a.pole[t], kArmReach);
        // The hand continues the forearm; its palm turns toward the wanted direction, then flexes.
        const Vec3 fingers = (arm.lower * s.offset(kWrist[side])).normalized();
        const Vec3 palm = perpendicular_part(chest * a.palm[t], fingers, chest * Vec3(0, 0, 1));
        Mat3 hand;
        hand.col(0) = side_sign(side) * fingers;  // rest fingers point along ±X, the palm along −Y
        hand.col(1) = -palm;
        hand.col(2) = hand.col(0).cross(hand.col(1));
        Quat flex = about(Vec3::UnitZ(), -a.wrist_flex[t]);
        if (side == 1) flex = mirror_quat(flex);
        const Quat ik[3] = {global[kCollar[side]].conjugate() * arm.upper, arm.upper.conjugate() * arm.lower,
                            arm.lower.conjugate() * Quat(hand) * flex};
        for (int k = 0; k < 3; ++k) local[k] = relaxed[k].slerp(w, ik[k]);
      }
      place(t, kShoulder[side], local[0]);
      place(t, kElbow[side], local[1]);
      place(t, kWrist[side], local[2]);
    }
    // 5. Fingers: curl about the palm-side axis, the thumb about its own; spread fans index ↔ pinky.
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
          place(t, kFinger[side][f] + k, q);
        }
      }
    }
  }
  return clip;
}

}  // namespace ft::choreo
