// The shared pieces of a choreographer Performance that every action uses: standing still, the pelvis
// over the feet, breathing and hand noise, follow-through, mirroring and smoothing. Realising the plan on
// the skeleton is choreo_realise.cc.
#include <algorithm>
#include <cmath>
#include <utility>

#include "choreo/choreo_performance.h"
#include "freetalker/motion/rotations.h"

namespace ft::choreo {
namespace {

// Mirror images in the body's sagittal plane (x → −x): a point flips x, an axis-angle its y and z.
Vec3 mirror_aa(const Vec3& v) { return Vec3(v.x(), -v.y(), -v.z()); }
Vec3 mirror_point(const Vec3& v) { return Vec3(-v.x(), v.y(), v.z()); }

}  // namespace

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

}  // namespace ft::choreo
