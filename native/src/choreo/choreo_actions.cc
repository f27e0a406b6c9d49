// The choreographer's upper-body stage actions: wave, bow, point, clap, nod, shake head, shrug, raise
// hands, hands on hips, cross arms, look around, idle. Feet stay planted (weight shifts only).
//
// Each action eases in from the start pose, does its thing for a while and eases back; arm poses are
// wrist targets in the chest frame (two-bone IK in realise()), head and spine poses are local rotations.
// Only the LEFT-handed versions are written out: the right-handed ones are their mirror images.
#include <algorithm>
#include <cmath>

#include "choreo/choreo_performance.h"
#include "freetalker/base/error.h"

namespace ft::choreo {
namespace {

using A = StageAction;

Vec3 sided(int side, const Vec3& left_version) { return Vec3(side_sign(side) * left_version.x(), left_version.y(), left_version.z()); }

// Blend an IK pose into whatever the arm already does (relaxed or a start-pose reach) with weight w.
void blend_arm(ArmTrack& a, int t, double w, const Vec3& target, const Vec3& pole, const Vec3& palm) {
  if (w <= 0) return;
  if (a.reach[t] <= 0) {
    a.target[t] = target;
    a.pole[t] = pole;
    a.palm[t] = palm;
  } else {
    a.target[t] += w * (target - a.target[t]);
    a.pole[t] = (a.pole[t].normalized() + w * (pole.normalized() - a.pole[t].normalized())).normalized();
    a.palm[t] = (a.palm[t].normalized() + w * (palm.normalized() - a.palm[t].normalized())).normalized();
  }
  a.reach[t] += w * (1 - a.reach[t]);
}

void blend_curl(HandTrack& h, int t, double w, const std::array<double, 5>& curl, double spread) {
  for (int f = 0; f < 5; ++f) h.curl[t][f] += w * (curl[f] - h.curl[t][f]);
  h.spread[t] += w * (spread - h.spread[t]);
}

// The active part of an action: eased in at t0 over `rise`, out over `fall`, ending at t1.
struct Window {
  double t0, rise, t1, fall;
  double weight(double t) const { return envelope(t, t0, rise, t1, fall); }
  double hold_start() const { return t0 + rise; }
};

Window place_window(Rng& rng, double seconds, double active, double rise, double fall) {
  const double slack = std::max(0.0, seconds - active - rise - fall - 0.4);
  const double t0 = 0.2 + rng.uniform(0.15, 0.7) * slack;
  return {t0, rise, std::min(seconds - 0.2, t0 + rise + active + fall), fall};
}

// Head (and a little neck and chest) turned toward yaw/pitch with weight w.
void look(Performance& p, int t, double w, double yaw, double pitch) {
  p.head[t] += w * Vec3(0.55 * pitch, 0.5 * yaw, 0);
  p.neck[t] += w * Vec3(0.35 * pitch, 0.3 * yaw, 0);
  p.spine[2][t] += w * Vec3(0.1 * pitch, 0.12 * yaw, 0);
  p.spine[1][t] += w * Vec3(0, 0.08 * yaw, 0);
}

const std::array<double, 5> kOpenHand = {0.05, 0.04, 0.06, 0.08, 0.1};
const std::array<double, 5> kPointingHand = {0.55, 0.0, 0.88, 0.92, 0.95};

// What every upper-body action is scaled by: the clip's drawn length, and an overall amplitude and speed.
struct Take {
  double seconds = 0;
  double amplitude = 1, speed = 1;
};

// The clip's length, the stance width, then amplitude and speed: the first draws of every upper-body clip.
Performance draw_take(const Body& body, Rng& rng, const ChoreoOptions& options, Take& take, nlohmann::json& params) {
  take.seconds = rng.uniform(std::max(options.min_seconds, 2.5), std::max(2.5, std::min(options.max_seconds, 8.0)));
  const int frames = static_cast<int>(std::lround(take.seconds * options.fps)) + 1;
  Performance p = stand_still(body, frames, options.fps, rng.uniform(0.15, 0.26));
  take.amplitude = rng.uniform(0.7, 1.3);
  take.speed = rng.uniform(0.75, 1.3);
  params["amplitude"] = take.amplitude;
  params["speed"] = take.speed;
  return p;
}

// Start pose: arms at the sides (varied), or hands loosely clasped in front of the belly. Actions that use
// both hands from the start (clap, cross arms, hands on hips) never clasp, and do not draw for it.
void set_start_pose(Performance& p, StageAction action, Rng& rng, nlohmann::json& params) {
  const bool clasped = action != A::clap && action != A::cross_arms && action != A::hands_on_hips && rng.chance(0.25);
  params["start_pose"] = clasped ? "hands_clasped" : "arms_at_sides";
  for (int side = 0; side < 2; ++side) {
    const Vec3 relaxed(rng.uniform(0.08, 0.2), rng.uniform(0.0, 0.1), rng.uniform(0.15, 0.45));
    const Vec3 clasp(rng.uniform(0.03, 0.05), rng.uniform(-0.3, -0.22), rng.uniform(0.17, 0.22));
    for (int t = 0; t < p.frames; ++t) {
      p.arm[side].relaxed[t] = relaxed;
      if (clasped) blend_arm(p.arm[side], t, 1.0, sided(side, clasp), sided(side, Vec3(1, -0.6, -0.6)), sided(side, Vec3(-1, 0, 0.3)));
    }
  }
}

// Idle: livelier breathing and hand noise, and now and then a glance somewhere else and back.
// Returns the liveliness.
double idle(Performance& p, Rng& rng, const Take& take, nlohmann::json& params) {
  const double liveliness = rng.uniform(1.0, 1.6);
  const int glances = rng.below(3);
  for (int g = 0; g < glances; ++g) {
    const Window w = place_window(rng, take.seconds, rng.uniform(0.5, 1.5), 0.6, 0.7);
    const double yaw = deg(rng.uniform(-25, 25)), pitch = deg(rng.uniform(-6, 8));
    for (int t = 0; t < p.frames; ++t) look(p, t, w.weight(p.time(t)), yaw, pitch);
  }
  params["glances"] = glances;
  return liveliness;
}

// Wave with the left hand (or both): the raised hand sways side to side, the hand trailing the forearm.
void wave(Performance& p, Rng& rng, const Take& take, nlohmann::json& params, bool both) {
  const double hz = rng.uniform(1.4, 2.6) * take.speed, sway = rng.uniform(0.05, 0.1) * take.amplitude;
  int cycles = 2 + rng.below(5);
  cycles = std::max(2, std::min(cycles, static_cast<int>((take.seconds - 1.8) * hz)));
  const Window w = place_window(rng, take.seconds, cycles / hz, rng.uniform(0.4, 0.7), rng.uniform(0.5, 0.8));
  const Vec3 hand(rng.uniform(0.3, 0.42), rng.uniform(0.42, 0.6) + 0.08 * (take.amplitude - 1), rng.uniform(0.06, 0.2));
  const double gaze = deg(rng.uniform(-10, 10));
  for (int t = 0; t < p.frames; ++t) {
    const double time = p.time(t), weight = w.weight(time);
    const double phase = 2 * kPi * hz * std::max(0.0, time - w.hold_start());
    for (int side = 0; side < (both ? 2 : 1); ++side) {
      const Vec3 target = hand + Vec3(sway * std::sin(phase), -0.015 * std::abs(std::sin(phase)), 0);
      blend_arm(p.arm[side], t, weight, sided(side, target), sided(side, Vec3(0.6, -1, -0.3)), sided(side, Vec3(0.1, 0, 1)));
      p.arm[side].wrist_flex[t] += weight * 0.25 * std::sin(phase - 0.6);  // the hand trails the forearm
      blend_curl(p.hand[side], t, weight, kOpenHand, 0.15);
    }
    look(p, t, weight, gaze, deg(2));
    if (!both) p.spine[2][t].z() -= weight * deg(3);  // lean a touch away from the raised arm
  }
  params.update({{"hand", both ? "both" : "left"}, {"cycles", cycles}, {"hz", hz}});
}

// Bow from the hips and the spine, arms hanging with gravity (or a hand on the heart, or hands in front).
// hips_back: how far the hips go back to balance the chest, applied after the pelvis follows the feet.
void bow(Performance& p, Rng& rng, const Take& take, nlohmann::json& params, std::vector<double>& hips_back) {
  const double depth = deg(rng.uniform(28, 50)) * std::clamp(take.amplitude, 0.9, 1.15);
  const Window w = place_window(rng, take.seconds, rng.uniform(0.3, 1.2), rng.uniform(0.6, 1.1) / take.speed, rng.uniform(0.7, 1.2) / take.speed);
  const int hands = rng.below(3);  // 0: arms hang, 1: right hand on the heart, 2: hands in front
  for (int t = 0; t < p.frames; ++t) {
    const double weight = w.weight(p.time(t)), d = weight * depth;
    hips_back[t] = 0.12 * d;
    p.pelvis_tilt[t].x() += 0.35 * d;
    p.spine[0][t].x() += 0.25 * d;
    p.spine[1][t].x() += 0.2 * d;
    p.spine[2][t].x() += 0.15 * d;
    p.head[t].x() += 0.1 * d;
    for (int side = 0; side < 2; ++side) p.arm[side].relaxed[t].y() += 0.75 * d;  // arms hang with gravity
    if (hands == 1) {
      blend_arm(p.arm[1], t, envelope(p.time(t), w.t0 - 0.3, 0.5, w.t1 + 0.2, 0.6), Vec3(0.04, -0.03, 0.17), Vec3(-1, -0.5, -0.3), Vec3(0, 0, -1));
      blend_curl(p.hand[1], t, weight, kOpenHand, 0.02);
    } else if (hands == 2) {
      for (int side = 0; side < 2; ++side)
        blend_arm(p.arm[side], t, weight, sided(side, Vec3(0.05, -0.3, 0.2)), sided(side, Vec3(1, -0.5, -0.5)), sided(side, Vec3(-1, 0, 0.2)));
    }
  }
  params.update({{"depth_degrees", depth * 180 / kPi}, {"hands", hands == 0 ? "hanging" : hands == 1 ? "hand_on_heart" : "in_front"}});
}

// Point left, forward or at the audience: the arm stretches from the shoulder along a drawn direction,
// the head follows it; pointing at the audience may sweep across it.
void point(Performance& p, Rng& rng, const Take& take, nlohmann::json& params, StageAction action) {
  int side = 0;  // the left hand, or (pointing left) sometimes the right hand across the body
  Vec3 dir;
  if (action == A::point_left) {
    side = rng.chance(0.25) ? 1 : 0;
    dir = Vec3(1, rng.uniform(-0.1, 0.2), side == 0 ? rng.uniform(0.1, 0.5) : rng.uniform(0.4, 0.7));
  } else if (action == A::point_forward) {
    dir = Vec3(rng.uniform(0.0, 0.25), rng.uniform(-0.05, 0.2), 1);
  } else {
    dir = Vec3(rng.uniform(-0.2, 0.35), rng.uniform(-0.3, -0.1), 1);
  }
  dir.normalize();
  const bool sweep = action == A::point_audience && rng.chance(0.6);
  const Window w = place_window(rng, take.seconds, rng.uniform(0.8, 2.5) / take.speed, rng.uniform(0.4, 0.7), rng.uniform(0.5, 0.8));
  const Vec3 shoulder = sided(side, Vec3(0.17, 0.14, -0.02));
  for (int t = 0; t < p.frames; ++t) {
    const double time = p.time(t), weight = w.weight(time);
    Vec3 d = dir;
    if (sweep) {  // across the audience, person to person
      const double a = deg(18) * std::sin(kPi * clamp01((time - w.hold_start()) / (w.t1 - w.fall - w.hold_start())) - kPi / 2);
      d = Vec3(std::cos(a) * dir.x() + std::sin(a) * dir.z(), dir.y(), -std::sin(a) * dir.x() + std::cos(a) * dir.z());
    }
    blend_arm(p.arm[side], t, weight, shoulder + 0.8 * d, sided(side, Vec3(0.4, -1, -0.5)), Vec3(0, -1, 0.1));
    blend_curl(p.hand[side], t, weight, kPointingHand, 0.0);
    look(p, t, weight, 0.8 * std::atan2(d.x(), d.z()), 0.6 * std::asin(std::clamp(d.y(), -1.0, 1.0)));
  }
  params.update({{"hand", side == 0 ? "left" : "right"}, {"sweep", sweep}});
}

// Clap in front of the chest: the hands open and shut on a beat.
void clap(Performance& p, Rng& rng, const Take& take, nlohmann::json& params) {
  const double hz = rng.uniform(1.8, 3.0) * std::sqrt(take.speed);
  int claps = 3 + rng.below(8);
  claps = std::max(3, std::min(claps, static_cast<int>((take.seconds - 1.5) * hz)));
  const Window w = place_window(rng, take.seconds, claps / hz, rng.uniform(0.4, 0.6), rng.uniform(0.5, 0.7));
  const Vec3 centre(0, rng.uniform(-0.14, 0.04), rng.uniform(0.28, 0.36));
  const double open = rng.uniform(0.2, 0.3) * std::clamp(take.amplitude, 0.85, 1.2), shut = 0.045;
  for (int t = 0; t < p.frames; ++t) {
    const double time = p.time(t), weight = w.weight(time);
    // |sin| has sharp minima: the hands meet with a smack and bounce apart.
    const double beat = std::abs(std::sin(kPi * hz * std::max(0.0, time - w.hold_start())));
    const double gap = time < w.hold_start() ? open : shut + (open - shut) * beat;
    for (int side = 0; side < 2; ++side) {
      blend_arm(p.arm[side], t, weight, centre + sided(side, Vec3(gap / 2, 0, 0)), sided(side, Vec3(1, -1, -0.3)), sided(side, Vec3(-1, 0.15, 0.1)));
      blend_curl(p.hand[side], t, weight, kOpenHand, 0.03);
    }
    look(p, t, weight, 0, deg(-3));
  }
  params.update({{"claps", claps}, {"hz", hz}});
}

// Nod (chin down and back up) or shake the head (side to side), a few times.
void nod_or_shake(Performance& p, Rng& rng, const Take& take, nlohmann::json& params, bool nod) {
  const double hz = (nod ? rng.uniform(1.2, 2.0) : rng.uniform(1.4, 2.4)) * take.speed;
  const int count = 2 + rng.below(3);
  const double amp = deg(nod ? rng.uniform(9, 17) : rng.uniform(15, 30)) * take.amplitude;
  const Window w = place_window(rng, take.seconds, count / hz, 0.3, 0.35);
  for (int t = 0; t < p.frames; ++t) {
    const double time = p.time(t), weight = w.weight(time);
    const double phase = 2 * kPi * hz * std::max(0.0, time - w.t0);
    if (nod) {
      const double pitch = amp * (0.5 - 0.5 * std::cos(phase));  // chin down and back up
      p.head[t].x() += weight * 0.7 * pitch;
      p.neck[t].x() += weight * 0.3 * pitch;
    } else {
      const double yaw = amp * std::sin(phase);
      p.head[t] += weight * Vec3(deg(3), 0.7 * yaw, 0);
      p.neck[t].y() += weight * 0.3 * yaw;
    }
  }
  params.update({{"count", count}, {"hz", hz}, {"amplitude_degrees", amp * 180 / kPi}});
}

// Shrug once or twice: shoulders up, palms up, the head tilted.
void shrug(Performance& p, Rng& rng, const Take& take, nlohmann::json& params) {
  const int shrugs = rng.chance(0.3) ? 2 : 1;
  const double lift = rng.uniform(0.25, 0.4) * std::clamp(take.amplitude, 0.85, 1.2), tilt = rng.sign() * deg(rng.uniform(3, 10));
  const Window w = place_window(rng, take.seconds, shrugs * rng.uniform(0.4, 0.9), 0.4 / take.speed, 0.6 / take.speed);
  for (int t = 0; t < p.frames; ++t) {
    const double time = p.time(t), weight = w.weight(time);
    const double up = shrugs == 2 ? weight * (0.75 + 0.25 * std::cos(2 * kPi * clamp01((time - w.t0) / (w.t1 - w.t0)))) : weight;
    for (int side = 0; side < 2; ++side) {
      p.collar[side][t].z() += side_sign(side) * up * lift;
      // Elbows by the sides, forearms out and forward, palms up.
      blend_arm(p.arm[side], t, weight, sided(side, Vec3(0.33, -0.07, 0.15)), sided(side, Vec3(0.3, -0.6, -1)), sided(side, Vec3(0.25, 1, 0.2)));
      blend_curl(p.hand[side], t, weight, kOpenHand, 0.12);
    }
    p.head[t] += weight * Vec3(deg(-4), 0, tilt);
  }
  params.update({{"shrugs", shrugs}});
}

// Raise the left hand (or both) above the head, held with a slight wiggle.
void raise_hands(Performance& p, Rng& rng, const Take& take, nlohmann::json& params, bool both) {
  const Window w = place_window(rng, take.seconds, rng.uniform(1.0, 3.0), rng.uniform(0.5, 0.8) / take.speed, rng.uniform(0.6, 0.9) / take.speed);
  const Vec3 hand(rng.uniform(0.16, 0.26), rng.uniform(0.6, 0.78), rng.uniform(0.0, 0.15));
  Wiggle wiggle(rng, 0.7);
  for (int t = 0; t < p.frames; ++t) {
    const double time = p.time(t), weight = w.weight(time);
    for (int side = 0; side < (both ? 2 : 1); ++side) {
      blend_arm(p.arm[side], t, weight, sided(side, hand + Vec3(0.02 * wiggle(time), 0, 0)), sided(side, Vec3(1, -0.3, -0.6)), Vec3(0, 0, 1));
      blend_curl(p.hand[side], t, weight, kOpenHand, 0.1);
    }
    look(p, t, weight, 0, deg(6));
  }
  params.update({{"hand", both ? "both" : "left"}});
}

// Hands on the hips, or arms crossed over the chest (one forearm in front), held for a while.
void hold_arms(Performance& p, Rng& rng, const Take& take, nlohmann::json& params, bool hips) {
  const Window w = place_window(rng, take.seconds, rng.uniform(1.2, 4.0), rng.uniform(0.6, 0.9) / take.speed, rng.uniform(0.6, 0.9) / take.speed);
  const int over = rng.below(2);  // cross arms: which forearm lies in front
  for (int t = 0; t < p.frames; ++t) {
    const double weight = w.weight(p.time(t));
    for (int side = 0; side < 2; ++side) {
      if (hips) {
        blend_arm(p.arm[side], t, weight, sided(side, Vec3(0.2, -0.24, 0.0)), sided(side, Vec3(1, -0.1, -0.5)), sided(side, Vec3(-1, 0, 0)));
        p.arm[side].wrist_flex[t] += weight * 0.3;
        blend_curl(p.hand[side], t, weight, {0.25, 0.1, 0.12, 0.15, 0.18}, 0.0);
      } else {
        const bool front = side == over;
        blend_arm(p.arm[side], t, weight, sided(side, Vec3(-0.13, front ? -0.15 : -0.1, front ? 0.23 : 0.16)),
                  sided(side, Vec3(1, -0.8, 0.2)), Vec3(0, 0.3, -1));
        blend_curl(p.hand[side], t, weight, {0.3, 0.45, 0.5, 0.55, 0.6}, 0.0);
      }
    }
    if (!hips) p.spine[2][t].x() -= weight * deg(3);  // stand a little back
  }
  if (!hips) params["over"] = over == 0 ? "left" : "right";
}

// A sequence of glances that covers both sides: left, right, maybe up or back to the front.
void look_around(Performance& p, Rng& rng, const Take& take, nlohmann::json& params) {
  const double first = rng.sign();
  const int looks = 2 + rng.below(2);
  double t = rng.uniform(0.2, 0.7);
  const double per = (take.seconds - t - 0.6) / looks;
  std::vector<double> yaw(p.frames, 0.0), pitch(p.frames, 0.0);
  double prev_yaw = 0, prev_pitch = 0;
  for (int k = 0; k <= looks; ++k) {
    const double y = k == looks ? 0 : first * (k % 2 == 0 ? 1 : -1) * deg(rng.uniform(30, 60)) * take.amplitude;
    const double pi = k == looks ? 0 : deg(rng.uniform(-6, 10));
    const double move = std::min(per * 0.6, rng.uniform(0.4, 0.8) / take.speed);
    for (int f = 0; f < p.frames; ++f) {
      const double s = ease((p.time(f) - t) / move);
      if (p.time(f) >= t) {
        yaw[f] = prev_yaw + s * (y - prev_yaw);
        pitch[f] = prev_pitch + s * (pi - prev_pitch);
      }
    }
    prev_yaw = y;
    prev_pitch = pi;
    t += per;
  }
  for (int f = 0; f < p.frames; ++f) look(p, f, 1.0, yaw[f], pitch[f]);
  params.update({{"first", first > 0 ? "left" : "right"}, {"looks", looks}});
}

// The action itself, on top of the start pose. Returns the liveliness of the secondary motion.
double perform(StageAction action, Performance& p, Rng& rng, const Take& take, nlohmann::json& params,
               std::vector<double>& hips_back) {
  switch (action) {
    case A::idle: return idle(p, rng, take, params);
    case A::wave_left: case A::wave_both: wave(p, rng, take, params, action == A::wave_both); break;
    case A::bow: bow(p, rng, take, params, hips_back); break;
    case A::point_left: case A::point_forward: case A::point_audience: point(p, rng, take, params, action); break;
    case A::clap: clap(p, rng, take, params); break;
    case A::nod: case A::shake_head: nod_or_shake(p, rng, take, params, action == A::nod); break;
    case A::shrug: shrug(p, rng, take, params); break;
    case A::raise_left_hand: case A::raise_both_hands: raise_hands(p, rng, take, params, action == A::raise_both_hands); break;
    case A::hands_on_hips: case A::cross_arms: hold_arms(p, rng, take, params, action == A::hands_on_hips); break;
    case A::look_around: look_around(p, rng, take, params); break;
    default:
      throw Error("choreographer: " + stage_action_name(action) + " is not an upper-body action");
  }
  return 1.0;
}

}  // namespace

Performance build_upper_body(StageAction action, const Body& body, Rng& rng, const ChoreoOptions& options) {
  switch (action) {  // right-handed versions mirror the left ones
    case A::wave_right: case A::point_right: case A::raise_right_hand: {
      Performance p = build_upper_body(mirrored_action(action), body, rng, options);
      mirror(p);
      return p;
    }
    default:
      break;
  }
  // The draws happen in this order, and the seed fixes them: take, start pose, weight shifts, the action,
  // and last the soft-knee dip of the pelvis.
  nlohmann::json params;
  Take take;
  Performance p = draw_take(body, rng, options, take, params);
  set_start_pose(p, action, rng, params);
  add_weight_shifts(p, rng, action == A::idle ? rng.uniform(0.6, 1.0) : rng.uniform(0.1, 0.4));
  std::vector<double> hips_back(p.frames, 0.0);  // a bow sends the hips back to balance the chest
  const double liveliness = perform(action, p, rng, take, params, hips_back);
  pelvis_from_feet(p, body, rng.uniform(0.005, 0.015));
  for (int t = 0; t < p.frames; ++t) p.pelvis[t].z() -= hips_back[t];
  p.params = params;
  p.params["liveliness"] = liveliness;
  return p;
}

}  // namespace ft::choreo
