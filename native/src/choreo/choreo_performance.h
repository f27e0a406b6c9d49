// Internal to the choreographer: the Performance (a plan of a clip before it meets the skeleton), the
// random draws, easing and smoothing helpers, and the builders the action files share.
//
// Frames of reference: world = Y up, floor y = 0, subject starts facing +Z. Side index 0 = left (+X),
// 1 = right (−X); sign(side) = +1 / −1 turns a left-side number into the right side's.
// Arm targets, poles and palms are in the CHEST frame (spine3 joint, its world rotation), so a
// gesture travels with the torso.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "freetalker/base/types.h"
#include "freetalker/choreo/choreographer.h"
#include "freetalker/motion/skeleton.h"

namespace ft::choreo {

constexpr double kPi = 3.14159265358979323846;
inline double deg(double degrees) { return degrees * kPi / 180.0; }
inline double side_sign(int side) { return side == 0 ? 1.0 : -1.0; }

// Draws from the engine's raw output (std:: distributions differ between standard libraries).
struct Rng {
  std::mt19937_64 engine;
  explicit Rng(std::uint64_t seed) : engine(seed) {}
  double unit() { return static_cast<double>(engine() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * unit(); }
  int below(int n) { return static_cast<int>(unit() * n) % n; }
  bool chance(double p) { return unit() < p; }
  double sign() { return chance(0.5) ? 1.0 : -1.0; }
};

// Easing: smootherstep has zero velocity and acceleration at both ends, so key poses ease in and out.
inline double clamp01(double x) { return x < 0 ? 0 : (x > 1 ? 1 : x); }
inline double ease(double x) {
  x = clamp01(x);
  return x * x * x * (x * (6 * x - 15) + 10);
}
// 0 before t0, eased up to 1 over [t0, t0 + rise], held, eased down to 0 over [t1 − fall, t1].
inline double envelope(double t, double t0, double rise, double t1, double fall) {
  return ease((t - t0) / rise) * (1.0 - ease((t - (t1 - fall)) / fall));
}

// Smooth random wiggle in about [−1, 1]: three incommensurate sines with random phases.
struct Wiggle {
  double f[3], p[3];
  Wiggle() = default;
  Wiggle(Rng& rng, double base_hz) {
    const double ratios[3] = {1.0, 1.73, 2.61};
    for (int i = 0; i < 3; ++i) {
      f[i] = base_hz * ratios[i] * rng.uniform(0.8, 1.25);
      p[i] = rng.uniform(0, 2 * kPi);
    }
  }
  double operator()(double t) const {
    return 0.55 * std::sin(2 * kPi * f[0] * t + p[0]) + 0.3 * std::sin(2 * kPi * f[1] * t + p[1]) +
           0.15 * std::sin(2 * kPi * f[2] * t + p[2]);
  }
};

struct FootTrack {
  std::vector<Vec3> ankle;      // world ankle position; y = floor clearance of the ankle joint when flat
  std::vector<double> yaw;      // foot heading about +Y
  std::vector<double> pitch;    // toe down (+) / up (−) about the foot's lateral axis
  std::vector<bool> planted;    // on the floor, not moving
};

struct ArmTrack {
  std::vector<double> reach;    // 0 = relaxed local pose, 1 = IK to target (local rotations slerped)
  std::vector<Vec3> target;     // wrist target, chest frame
  std::vector<Vec3> pole;       // where the elbow points, chest frame
  std::vector<Vec3> palm;       // palm normal, chest frame
  std::vector<Vec3> relaxed;    // (abduction, forward swing, elbow flex) radians, side-agnostic
  std::vector<double> wrist_flex;  // + bends the palm side, side-agnostic
};

struct HandTrack {
  std::vector<std::array<double, 5>> curl;  // thumb, index, middle, ring, pinky in [0, 1]
  std::vector<double> spread;               // finger abduction, radians
};

struct Performance {
  int frames = 0;
  double fps = 20.0;
  std::vector<Vec3> pelvis;        // world pelvis joint position (y: wanted height; IK may lower it)
  std::vector<double> yaw;         // body heading
  std::vector<Vec3> pelvis_tilt;   // axis-angle after the heading (x: pitch forward, z: roll)
  std::array<FootTrack, 2> feet;
  std::array<std::vector<Vec3>, 3> spine;  // spine1..3 local axis-angle
  std::vector<Vec3> neck, head;
  std::array<std::vector<Vec3>, 2> collar;
  std::array<ArmTrack, 2> arm;
  std::array<HandTrack, 2> hand;
  std::vector<double> support;     // weight over the left (+) or right (−) foot, in [−1, 1]
  nlohmann::json params = nlohmann::json::object();

  double time(int t) const { return t / fps; }
  double seconds() const { return (frames - 1) / fps; }
};

// Body measures of the skeleton the plan is made for.
struct Body {
  const Skeleton* skeleton = nullptr;
  double stand_height = 0;       // pelvis y with straight legs and flat feet on the floor
  double ankle_clearance[2] = {0, 0};  // ankle joint height when the foot is flat
  double hip_width = 0;          // x distance between the hip joints
  double leg_length = 0;         // hip → knee → ankle, the shorter leg
  double toe_out = 0;            // rest foot heading away from +Z (the left foot's; the right mirrors)
  double ankle_back = 0;         // rest ankle z relative to the pelvis (the ankles sit a little behind it)
  explicit Body(const Skeleton& skeleton);
};

// A blank performance: standing still with feet under the hips, relaxed arms, relaxed hands.
Performance stand_still(const Body& body, int frames, double fps, double stance_width);

// Secondary motion every clip gets: breathing, finger-curl noise, a slight head drift.
void add_breathing_and_hands(Performance& p, Rng& rng, double liveliness);
// Spine/head follow-through: delay and slightly overshoot the head and neck after torso motion.
void add_follow_through(Performance& p);
// Arm swing counter to the legs and a counter-rotating upper spine, from the feet tracks.
void add_walk_upper_body(Performance& p, const Body& body, double swing_gain);

// A body station a footstep is planned to: position of the body centre and heading.
struct Station {
  double x = 0, z = 0, yaw = 0;
};
struct GaitStyle {
  double step_seconds = 0.55;   // one step (swing + double support)
  double swing_fraction = 0.75; // of a step in the air
  double lift = 0.08;           // ankle lift (m)
  double stance_width = 0.18;   // distance between the feet centres
  double sway = 0.35;           // how far the pelvis moves over the support foot (fraction)
  double start = 0.5;           // seconds standing before the first step
  double dip = 0.012;           // pelvis lowered below straight legs (soft knees); IK lowers more when needed
};
// Steps alternate from `first_side` (0 = left foot first); each puts the stepping foot beside station i.
// Returns the time the last foot lands. Fills the feet and p.support; call pelvis_from_feet once at the end.
double plan_steps(Performance& p, const Body& body, const std::vector<Station>& stations, int first_side,
                  const GaitStyle& style);
// Idle weight shifts: the weight moves slowly from foot to foot (amount in [0, 1]), feet stay planted.
void add_weight_shifts(Performance& p, Rng& rng, double amount);
// Pelvis position, heading and roll from the feet and the weight signal p.support (call once, last).
void pelvis_from_feet(Performance& p, const Body& body, double dip);

// Mirror the plan in the body's sagittal plane (x → −x; left ↔ right).
void mirror(Performance& p);
// Realise the plan on the skeleton: root, two-bone IK legs and arms, spine, hands → a MotionClip.
MotionClip realise(const Performance& p, const Body& body);

// Action builders (choreo_actions.cc, choreo_gait.cc): each fills a performance for the
// AUTHORED label (before mirroring) and records its variation in p.params.
Performance build_locomotion(StageAction action, const Body& body, Rng& rng, const ChoreoOptions& options);
Performance build_upper_body(StageAction action, const Body& body, Rng& rng, const ChoreoOptions& options);
bool is_locomotion(StageAction action);

// Captions (choreo_captions.cc).
std::vector<std::string> caption_action(const std::string& label, const nlohmann::json& params, Rng& rng, int count);

// Gaussian smoothing over frames with edge clamping.
std::vector<double> smooth(const std::vector<double>& x, double sigma_frames);
std::vector<Vec3> smooth(const std::vector<Vec3>& x, double sigma_frames);

}  // namespace ft::choreo
