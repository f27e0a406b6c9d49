// The choreographer's locomotion: footstep plans (walk forward / back / left / right / in a circle, turn,
// step aside), the pelvis path that follows the feet, idle weight shifts and the arm swing of a walk.
//
// A step lifts one foot off its planted place, carries it on an eased arc to the next station and puts it
// down flat; the other foot does not move at all meanwhile. The pelvis rides over the weighted centre of
// the feet (swaying toward the support foot), and realise() lowers it wherever a leg could not reach,
// which is what gives a walk its bob: lowest in double support, highest over the support foot.
#include <algorithm>
#include <cmath>

#include "choreo/choreo_performance.h"
#include "freetalker/base/error.h"
#include "freetalker/motion/rotations.h"

namespace ft::choreo {
namespace {

struct StepPose {
  Vec3 ankle;
  double yaw;
};

StepPose foot_at(const Body& body, const Station& s, int side, double width) {
  const Vec3 offset = quat_about_y(s.yaw) * Vec3(side_sign(side) * width / 2, 0, body.ankle_back);
  return {Vec3(s.x + offset.x(), body.ankle_clearance[side], s.z + offset.z()),
          s.yaw - side_sign(side) * 0.6 * body.toe_out};
}

int frames_for(double seconds, double fps) { return static_cast<int>(std::lround(seconds * fps)) + 1; }

// Stations along a path: every step puts a foot beside the next one; the last is repeated for the
// closing step that brings the feet together.
std::vector<Station> straight(double dx, double dz, int steps, double yaw = 0) {
  std::vector<Station> out;
  for (int i = 1; i < steps; ++i) out.push_back({dx * i, dz * i, yaw});
  out.push_back(out.back());
  return out;
}

}  // namespace

bool is_locomotion(StageAction a) {
  switch (a) {
    case StageAction::walk_forward: case StageAction::walk_backward: case StageAction::walk_left:
    case StageAction::walk_right: case StageAction::walk_circle: case StageAction::turn_left:
    case StageAction::turn_right: case StageAction::turn_around: case StageAction::step_aside_left:
    case StageAction::step_aside_right:
      return true;
    default:
      return false;
  }
}

double plan_steps(Performance& p, const Body& body, const std::vector<Station>& stations, int first_side,
                  const GaitStyle& style) {
  double end = style.start;
  StepPose current[2] = {{p.feet[0].ankle[0], p.feet[0].yaw[0]}, {p.feet[1].ankle[0], p.feet[1].yaw[0]}};
  for (size_t i = 0; i < stations.size(); ++i) {
    const int side = static_cast<int>((first_side + i) % 2);
    const StepPose from = current[side], to = foot_at(body, stations[i], side, style.stance_width);
    const double t0 = style.start + i * style.step_seconds, t1 = t0 + style.swing_fraction * style.step_seconds;
    const double distance = (to.ankle - from.ankle).norm();
    const double lift = style.lift * std::clamp(distance / 0.3, 0.35, 1.0);
    // Toe pitch bounded so the toe never dips below the floor: the lift grows as fast as the pitch.
    const double pitch = std::min(0.2, 0.4 * lift / 0.24);
    FootTrack& f = p.feet[side];
    for (int t = 0; t < p.frames; ++t) {
      const double time = p.time(t);
      if (time < t0) continue;
      if (time >= t1) {
        f.ankle[t] = to.ankle;
        f.yaw[t] = to.yaw;
        f.pitch[t] = 0;
        f.planted[t] = true;
        continue;
      }
      // The foot leaves the floor a moment before it travels and lands a moment after (no toe drag).
      const double phase = (time - t0) / (t1 - t0), s = ease((phase - 0.08) / 0.84);
      f.ankle[t] = from.ankle + s * (to.ankle - from.ankle);
      f.ankle[t].y() += lift * std::sin(kPi * phase);
      f.yaw[t] = from.yaw + s * (to.yaw - from.yaw);
      f.pitch[t] = pitch * std::sin(2 * kPi * phase);
      f.planted[t] = false;
      p.support[t] = (side == 1 ? 1.0 : -1.0) * style.sway;  // weight over the other foot
    }
    current[side] = to;
    end = t1;
  }
  return end;
}

void add_weight_shifts(Performance& p, Rng& rng, double amount) {
  // Weight goes to one foot, stays a few seconds, goes to the other: eased plateaus, never a stepwise jump.
  double t = rng.uniform(-0.5, 0.5), side = rng.sign(), level = -side * rng.uniform(0.5, 1.0);
  std::vector<double> shift(p.frames, 0.0);
  double previous = side * rng.uniform(0.3, 0.8);
  while (t < p.seconds() + 2) {
    const double move = rng.uniform(0.8, 1.6), hold = rng.uniform(1.2, 3.5);
    for (int f = 0; f < p.frames; ++f) {
      const double time = p.time(f);
      if (time >= t) shift[f] = previous + ease((time - t) / move) * (level - previous);
    }
    previous = level;
    side = -side;
    level = side * rng.uniform(0.3, 1.0);
    t += move + hold;
  }
  for (int f = 0; f < p.frames; ++f) p.support[f] += amount * 0.55 * shift[f];
}

void add_walk_upper_body(Performance& p, const Body& body, double swing_gain) {
  (void)body;
  // Which foot leads, in the body's heading frame, two frames late: the arms and the chest answer the legs.
  std::vector<double> lead(p.frames);
  for (int t = 0; t < p.frames; ++t) {
    const int u = std::max(0, t - 2);
    const Vec3 forward = quat_about_y(p.yaw[u]) * Vec3(0, 0, 1);
    lead[t] = std::clamp((p.feet[0].ankle[u] - p.feet[1].ankle[u]).dot(forward), -0.7, 0.7);
  }
  lead = smooth(lead, 1.5);
  for (int t = 0; t < p.frames; ++t) {
    const double d = lead[t];
    for (int side = 0; side < 2; ++side) {
      const double swing = -side_sign(side) * swing_gain * d;  // the left arm goes forward with the right leg
      Vec3& r = p.arm[side].relaxed[t];
      r.y() += swing;
      r.z() += 0.35 * std::max(0.0, swing);  // a forward-swinging arm bends a little more at the elbow
    }
    p.pelvis_tilt[t].y() -= 0.14 * d;  // the hip of the leading leg comes forward
    p.spine[1][t].y() += 0.1 * d;      // and the chest turns the other way
    p.spine[2][t].y() += 0.12 * d;
    p.head[t].y() -= 0.06 * d;
  }
}

namespace {

// A locomotion action as it is planned: the gait, the footstep stations and what the clip records. The
// planning helpers below adjust the gait (a turn steps quicker, a side step barely lifts the feet).
struct Walk {
  GaitStyle style;
  double settle = 0;      // seconds standing after the last step
  double seconds = 0;     // wanted clip length (the steps may need more)
  std::vector<Station> stations;
  int first = 0;          // 0 = the left foot steps first
  double swing_gain = 0;  // arm swing
  nlohmann::json params;

  // Steps that fit the clip between the start and the settle, at the current step length in time.
  int steps_that_fit(int lo, int hi) const {
    const int n = static_cast<int>((seconds - style.start - settle) / style.step_seconds);
    return std::clamp(n, lo, hi);
  }
};

// The gait, the settle time, the clip length and the arm swing: the first draws of every walk, in this order.
Walk draw_walk(Rng& rng, const ChoreoOptions& options) {
  Walk w;
  w.style.stance_width = rng.uniform(0.15, 0.24);
  w.style.start = rng.uniform(0.3, 0.9);
  w.style.step_seconds = rng.uniform(0.5, 0.68);
  w.style.swing_fraction = rng.uniform(0.68, 0.8);
  w.style.lift = rng.uniform(0.06, 0.1);
  w.style.sway = rng.uniform(0.25, 0.45);
  w.style.dip = rng.uniform(0.008, 0.02);
  w.settle = rng.uniform(0.6, 1.1);
  w.seconds = rng.uniform(std::max(options.min_seconds, 3.0), std::max(options.max_seconds, 3.0));
  w.swing_gain = rng.uniform(0.35, 0.6);
  return w;
}

// Straight forward or backward; backward steps are shorter, slower and lower.
void walk_straight(Walk& w, Rng& rng, bool back) {
  if (back) {
    w.style.step_seconds = rng.uniform(0.6, 0.8);
    w.style.lift *= 0.7;
  }
  const double step = back ? rng.uniform(0.22, 0.34) : rng.uniform(0.35, 0.55);
  const int n = w.steps_that_fit(3, 16);
  w.first = rng.below(2);
  w.stations = straight(0, back ? -step : step, n);
  w.params = {{"steps", n}, {"speed", step / w.style.step_seconds}, {"distance", step * (n - 1)}};
}

// Facing the audience: lead foot out, trailing foot closes, repeat.
void sidestep_left(Walk& w, Rng& rng) {
  const double step = rng.uniform(0.2, 0.32);
  const int pairs = std::max(2, w.steps_that_fit(4, 14) / 2);
  for (int k = 1; k <= pairs; ++k) w.stations.insert(w.stations.end(), 2, Station{step * k, 0, 0});
  w.params = {{"style", "sidestep"}, {"steps", 2 * pairs}, {"speed", step / (2 * w.style.step_seconds)},
              {"distance", step * pairs}};
  w.swing_gain *= 0.3;
  w.style.lift *= 0.5;  // sideways steps barely leave the floor
}

// Turn toward the left, walk there, maybe face the audience again at the end.
void turn_and_walk_left(Walk& w, Rng& rng) {
  const double step = rng.uniform(0.35, 0.5);
  const bool face_back = rng.chance(0.5);
  const int n = w.steps_that_fit(4, 15) - (face_back ? 2 : 0);
  w.stations = {{0, 0, deg(45)}, {0.1, 0, deg(90)}};
  for (int k = 1; k < std::max(2, n - 2); ++k) w.stations.push_back({0.1 + step * k, 0, deg(90)});
  const double x = w.stations.back().x;
  w.stations.push_back({x, 0, deg(90)});
  if (face_back) {
    w.stations.push_back({x, 0, deg(45)});
    w.stations.push_back({x, 0, 0});
  }
  w.params = {{"style", face_back ? "turn_walk_face_front" : "turn_walk"}, {"steps", w.stations.size()},
              {"speed", step / w.style.step_seconds}, {"distance", x}};
}

// The radius follows from the steps there is time for, so the circle closes (or nearly).
void walk_circle(Walk& w, Rng& rng) {
  w.seconds = std::max(w.seconds, 5.5);  // before counting the steps that fit
  const double step = rng.uniform(0.3, 0.45);
  const int n = w.steps_that_fit(8, 18);
  const double radius = std::max(0.5, (n - 1) * step / (2 * kPi * rng.uniform(0.8, 1.0)));
  for (int i = 1; i < n; ++i) {
    const double angle = std::min(2 * kPi, i * step / radius);
    w.stations.push_back({radius * (1 - std::cos(angle)), radius * std::sin(angle), angle});
  }
  w.stations.push_back(w.stations.back());
  w.first = rng.below(2);
  w.params = {{"radius", radius}, {"steps", n}, {"turning", "left"}, {"speed", step / w.style.step_seconds},
              {"angle_degrees", w.stations.back().yaw * 180 / kPi}};
}

// Turn left (about 90°) or around (about 180°) on the spot, in steps of about 40° each.
void turn_in_place(Walk& w, Rng& rng, bool around) {
  const double angle = around ? deg(rng.uniform(165, 195)) : deg(rng.uniform(75, 105));
  const int k = static_cast<int>(std::ceil(angle / deg(rng.uniform(38, 48))));
  for (int j = 1; j <= k; ++j) w.stations.push_back({0, 0, angle * j / k});
  w.stations.push_back(w.stations.back());
  w.style.step_seconds = rng.uniform(0.45, 0.62);
  w.swing_gain *= 0.3;
  w.style.lift *= 0.6;
  w.params = {{"angle_degrees", angle * 180 / kPi}, {"turning", "left"}, {"steps", k + 1}};
}

// One (sometimes two) side steps to the left, the trailing foot closing each time.
void step_aside_left(Walk& w, Rng& rng) {
  const double step = rng.uniform(0.25, 0.5);
  const int times = rng.chance(0.3) ? 2 : 1;
  for (int k = 1; k <= times; ++k) w.stations.insert(w.stations.end(), 2, Station{step * k, 0, 0});
  w.style.step_seconds = rng.uniform(0.55, 0.75);
  w.swing_gain *= 0.3;
  w.style.lift *= 0.5;
  w.params = {{"distance", step * times}, {"steps", 2 * times}};
}

// The footstep plan of a (left-handed) locomotion action.
void plan_walk(StageAction action, Walk& w, Rng& rng) {
  using A = StageAction;
  switch (action) {
    case A::walk_forward: case A::walk_backward: walk_straight(w, rng, action == A::walk_backward); break;
    case A::walk_left:
      if (rng.chance(0.4)) sidestep_left(w, rng);
      else turn_and_walk_left(w, rng);
      break;
    case A::walk_circle: walk_circle(w, rng); break;
    case A::turn_left: case A::turn_around: turn_in_place(w, rng, action == A::turn_around); break;
    case A::step_aside_left: step_aside_left(w, rng); break;
    default:
      throw Error("choreographer: " + stage_action_name(action) + " is not a locomotion action");
  }
}

// Walk the plan: a clip long enough for every step, relaxed arms, the feet, weight shifts, the pelvis over
// the feet, the arm swing, and for side steps a glance toward where the body goes.
Performance perform_walk(StageAction action, const Body& body, Rng& rng, const ChoreoOptions& options, Walk& w) {
  using A = StageAction;
  const double needed = w.style.start + w.stations.size() * w.style.step_seconds + w.settle;
  w.seconds = std::max({w.seconds, needed, options.min_seconds});
  Performance p = stand_still(body, frames_for(w.seconds, options.fps), options.fps, w.style.stance_width);
  for (int side = 0; side < 2; ++side) {
    const Vec3 arm(rng.uniform(0.08, 0.2), rng.uniform(0.0, 0.08), rng.uniform(0.15, 0.4));
    for (auto& r : p.arm[side].relaxed) r = arm;
  }
  plan_steps(p, body, w.stations, w.first, w.style);
  add_weight_shifts(p, rng, 0.25);
  pelvis_from_feet(p, body, w.style.dip);
  add_walk_upper_body(p, body, w.swing_gain);
  if (action == A::step_aside_left || (action == A::walk_left && w.params["style"] == "sidestep")) {
    const double look = deg(rng.uniform(10, 30));  // a glance toward where the body goes
    for (int t = 0; t < p.frames; ++t) p.head[t].y() += look * envelope(p.time(t), w.style.start - 0.3, 0.5, w.seconds - 0.3, 0.8);
  }
  w.params["step_seconds"] = w.style.step_seconds;
  w.params["first_foot"] = w.first == 0 ? "left" : "right";
  p.params = w.params;
  return p;
}

}  // namespace

Performance build_locomotion(StageAction action, const Body& body, Rng& rng, const ChoreoOptions& options) {
  using A = StageAction;
  // Right-hand versions are the mirror images of the left ones.
  if (action == A::walk_right || action == A::turn_right || action == A::step_aside_right) {
    Performance p = build_locomotion(mirrored_action(action), body, rng, options);
    mirror(p);
    return p;
  }
  // Draws in this order, which the seed fixes: the gait, the footstep plan, then the walk's own (arms,
  // weight shifts, a glance).
  Walk w = draw_walk(rng, options);
  plan_walk(action, w, rng);
  return perform_walk(action, body, rng, options, w);
}

}  // namespace ft::choreo
