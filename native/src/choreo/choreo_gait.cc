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

Performance build_locomotion(StageAction action, const Body& body, Rng& rng, const ChoreoOptions& options) {
  using A = StageAction;
  // Right-hand versions are the mirror images of the left ones.
  if (action == A::walk_right || action == A::turn_right || action == A::step_aside_right) {
    Performance p = build_locomotion(mirrored_action(action), body, rng, options);
    mirror(p);
    return p;
  }
  GaitStyle style;
  style.stance_width = rng.uniform(0.15, 0.24);
  style.start = rng.uniform(0.3, 0.9);
  style.step_seconds = rng.uniform(0.5, 0.68);
  style.swing_fraction = rng.uniform(0.68, 0.8);
  style.lift = rng.uniform(0.06, 0.1);
  style.sway = rng.uniform(0.25, 0.45);
  style.dip = rng.uniform(0.008, 0.02);
  const double settle = rng.uniform(0.6, 1.1);
  double seconds = rng.uniform(std::max(options.min_seconds, 3.0), std::max(options.max_seconds, 3.0));
  const auto steps_that_fit = [&](int lo, int hi) {
    const int n = static_cast<int>((seconds - style.start - settle) / style.step_seconds);
    return std::clamp(n, lo, hi);
  };
  std::vector<Station> stations;
  int first = 0;
  nlohmann::json params;
  const double arm_swing = rng.uniform(0.35, 0.6);
  double swing_gain = arm_swing;
  switch (action) {
    case A::walk_forward: case A::walk_backward: {
      const bool back = action == A::walk_backward;
      if (back) {
        style.step_seconds = rng.uniform(0.6, 0.8);
        style.lift *= 0.7;
      }
      const double step = back ? rng.uniform(0.22, 0.34) : rng.uniform(0.35, 0.55);
      const int n = steps_that_fit(3, 16);
      first = rng.below(2);
      stations = straight(0, back ? -step : step, n);
      params = {{"steps", n}, {"speed", step / style.step_seconds}, {"distance", step * (n - 1)}};
      break;
    }
    case A::walk_left: {
      const bool sidestep = rng.chance(0.4);
      if (sidestep) {  // facing the audience: lead foot out, trailing foot closes, repeat
        const double step = rng.uniform(0.2, 0.32);
        const int pairs = std::max(2, steps_that_fit(4, 14) / 2);
        for (int k = 1; k <= pairs; ++k) stations.insert(stations.end(), 2, Station{step * k, 0, 0});
        params = {{"style", "sidestep"}, {"steps", 2 * pairs}, {"speed", step / (2 * style.step_seconds)},
                  {"distance", step * pairs}};
        swing_gain *= 0.3;
        style.lift *= 0.5;  // sideways steps barely leave the floor
      } else {  // turn toward the left, walk there, maybe face the audience again at the end
        const double step = rng.uniform(0.35, 0.5);
        const bool face_back = rng.chance(0.5);
        const int n = steps_that_fit(4, 15) - (face_back ? 2 : 0);
        stations = {{0, 0, deg(45)}, {0.1, 0, deg(90)}};
        for (int k = 1; k < std::max(2, n - 2); ++k) stations.push_back({0.1 + step * k, 0, deg(90)});
        const double x = stations.back().x;
        stations.push_back({x, 0, deg(90)});
        if (face_back) {
          stations.push_back({x, 0, deg(45)});
          stations.push_back({x, 0, 0});
        }
        params = {{"style", face_back ? "turn_walk_face_front" : "turn_walk"}, {"steps", stations.size()},
                  {"speed", step / style.step_seconds}, {"distance", x}};
      }
      break;
    }
    case A::walk_circle: {
      // The radius follows from the steps there is time for, so the circle closes (or nearly).
      seconds = std::max(seconds, 5.5);
      const double step = rng.uniform(0.3, 0.45);
      const int n = steps_that_fit(8, 18);
      const double radius = std::max(0.5, (n - 1) * step / (2 * kPi * rng.uniform(0.8, 1.0)));
      for (int i = 1; i < n; ++i) {
        const double angle = std::min(2 * kPi, i * step / radius);
        stations.push_back({radius * (1 - std::cos(angle)), radius * std::sin(angle), angle});
      }
      stations.push_back(stations.back());
      first = rng.below(2);
      params = {{"radius", radius}, {"steps", n}, {"turning", "left"}, {"speed", step / style.step_seconds},
                {"angle_degrees", stations.back().yaw * 180 / kPi}};
      break;
    }
    case A::turn_left: case A::turn_around: {
      const bool around = action == A::turn_around;
      const double angle = around ? deg(rng.uniform(165, 195)) : deg(rng.uniform(75, 105));
      const int k = static_cast<int>(std::ceil(angle / deg(rng.uniform(38, 48))));
      for (int j = 1; j <= k; ++j) stations.push_back({0, 0, angle * j / k});
      stations.push_back(stations.back());
      style.step_seconds = rng.uniform(0.45, 0.62);
      swing_gain *= 0.3;
      style.lift *= 0.6;
      params = {{"angle_degrees", angle * 180 / kPi}, {"turning", "left"}, {"steps", k + 1}};
      break;
    }
    case A::step_aside_left: {
      const double step = rng.uniform(0.25, 0.5);
      const int times = rng.chance(0.3) ? 2 : 1;
      for (int k = 1; k <= times; ++k) stations.insert(stations.end(), 2, Station{step * k, 0, 0});
      style.step_seconds = rng.uniform(0.55, 0.75);
      swing_gain *= 0.3;
      style.lift *= 0.5;
      params = {{"distance", step * times}, {"steps", 2 * times}};
      break;
    }
    default:
      throw Error("choreographer: " + stage_action_name(action) + " is not a locomotion action");
  }
  const double needed = style.start + stations.size() * style.step_seconds + settle;
  seconds = std::max({seconds, needed, options.min_seconds});
  Performance p = stand_still(body, frames_for(seconds, options.fps), options.fps, style.stance_width);
  for (int side = 0; side < 2; ++side) {
    const Vec3 arm(rng.uniform(0.08, 0.2), rng.uniform(0.0, 0.08), rng.uniform(0.15, 0.4));
    for (auto& r : p.arm[side].relaxed) r = arm;
  }
  plan_steps(p, body, stations, first, style);
  add_weight_shifts(p, rng, 0.25);
  pelvis_from_feet(p, body, style.dip);
  add_walk_upper_body(p, body, swing_gain);
  if (action == A::step_aside_left || (action == A::walk_left && params["style"] == "sidestep")) {
    const double look = deg(rng.uniform(10, 30));  // a glance toward where the body goes
    for (int t = 0; t < p.frames; ++t) p.head[t].y() += look * envelope(p.time(t), style.start - 0.3, 0.5, seconds - 0.3, 0.8);
  }
  params["step_seconds"] = style.step_seconds;
  params["first_foot"] = first == 0 ? "left" : "right";
  p.params = params;
  return p;
}

}  // namespace ft::choreo
