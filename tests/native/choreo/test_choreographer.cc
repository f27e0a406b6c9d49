// The procedural choreographer: every action's clips are labelled right (a simple geometric check per
// action), feet stay planted and above the floor, no NaN, deterministic for a seed, captions agree.
#include "freetalker/choreo/choreographer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "freetalker/base/error.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/motion/rotations.h"

namespace {

using ft::StageAction;
using ft::Vec3;
constexpr double kPi = 3.14159265358979323846;
constexpr int kSeeds = 4;  // per action and check; both mirrorings occur among them

const ft::Skeleton& skel() {
  static const ft::Skeleton s = ft::Skeleton::smplx_neutral();
  return s;
}

struct Posed {
  ft::ChoreoClip c;
  ft::Matrix pos, rot;
  int frames() const { return static_cast<int>(pos.rows()); }
  Vec3 at(int t, int j) const { return ft::joint_at(pos, t, j); }
  ft::Quat global(int t, int j) const { return ft::quat_from_wxyz(&rot(t, 4 * j)); }
  // Body heading from the hips (left − right) × up: 0 = facing +Z, + = turned toward the subject's left.
  double facing(int t) const {
    const Vec3 across = at(t, 1) - at(t, 2);
    const Vec3 f = across.cross(Vec3::UnitY());
    return std::atan2(f.x(), f.z());
  }
  // A point in the body's frame at frame t (x = subject's left, z = forward, origin at the pelvis).
  Vec3 local(int t, const Vec3& p) const { return ft::quat_about_y(-facing(t)) * (p - at(t, 0)); }
};

Posed make(StageAction a, std::uint64_t seed, double mirror = 0.5) {
  ft::ChoreoOptions o;
  o.mirror_probability = mirror;
  Posed p{ft::choreograph(a, seed, skel(), o), {}, {}};
  p.pos = ft::forward_kinematics(skel(), p.c.clip, &p.rot);
  return p;
}

double unwrap_delta(double a, double b) {
  double d = b - a;
  while (d > kPi) d -= 2 * kPi;
  while (d < -kPi) d += 2 * kPi;
  return d;
}

// Accumulated heading change over the clip (handles more than half a turn).
double total_turn(const Posed& p) {
  double sum = 0;
  for (int t = 1; t < p.frames(); ++t) sum += unwrap_delta(p.facing(t - 1), p.facing(t));
  return sum;
}

// Head direction (eyes midpoint − head joint... rotated) relative to the chest: pitch (+ = chin down) and yaw.
std::pair<double, double> head_angles(const Posed& p, int t) {
  const Vec3 f = p.global(t, 9).conjugate() * (p.global(t, 15) * Vec3(0, 0, 1));
  return {std::asin(std::clamp(-f.y(), -1.0, 1.0)), std::atan2(f.x(), f.z())};
}

int sign_changes(const std::vector<double>& v, double dead_band) {
  int changes = 0, last = 0;
  for (size_t i = 1; i < v.size(); ++i) {
    const double d = v[i] - v[i - 1];
    const int s = d > dead_band ? 1 : d < -dead_band ? -1 : 0;
    if (s != 0 && last != 0 && s != last) ++changes;
    if (s != 0) last = s;
  }
  return changes;
}

constexpr int kLeftWrist = 20, kRightWrist = 21, kLeftShoulder = 16, kRightShoulder = 17, kHead = 15;

TEST(ChoreoVocabulary, NamesRoundTripAndMirrorSwapsSides) {
  ASSERT_EQ(ft::stage_action_names().size(), static_cast<size_t>(ft::kStageActionCount));
  for (int i = 0; i < ft::kStageActionCount; ++i) {
    const auto a = static_cast<StageAction>(i);
    EXPECT_EQ(ft::stage_action_from_name(ft::stage_action_name(a)), a);
    EXPECT_EQ(ft::mirrored_action(ft::mirrored_action(a)), a);
  }
  EXPECT_EQ(ft::mirrored_action(StageAction::wave_left), StageAction::wave_right);
  EXPECT_EQ(ft::mirrored_action(StageAction::bow), StageAction::bow);
  EXPECT_THROW(ft::stage_action_from_name("moonwalk"), ft::Error);
  ft::ChoreoOptions bad;
  bad.max_seconds = 1.5;
  EXPECT_THROW(bad.validate(), ft::Error);
}

TEST(ChoreoLabels, WalksMoveTheRootInTheStatedDirection) {
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const auto dz = [](const Posed& p) { return p.at(p.frames() - 1, 0).z() - p.at(0, 0).z(); };
    const auto dx = [](const Posed& p) { return p.at(p.frames() - 1, 0).x() - p.at(0, 0).x(); };
    const Posed f = make(StageAction::walk_forward, seed), b = make(StageAction::walk_backward, seed);
    EXPECT_GT(dz(f), 0.5) << seed;
    EXPECT_LT(std::abs(dx(f)), 0.2 * dz(f)) << seed;
    EXPECT_LT(dz(b), -0.3) << seed;
    EXPECT_LT(std::abs(dx(b)), 0.3 * std::abs(dz(b))) << seed;
    const Posed l = make(StageAction::walk_left, seed), r = make(StageAction::walk_right, seed);
    EXPECT_GT(dx(l), 0.3) << seed << " " << l.c.params.dump();
    EXPECT_LT(dx(r), -0.3) << seed << " " << r.c.params.dump();
    const Posed c = make(StageAction::walk_circle, seed);
    EXPECT_GT(std::abs(total_turn(c)), 0.9 * kPi) << seed;  // heading keeps turning one way
    double path = 0;
    for (int t = 1; t < c.frames(); ++t) path += (c.at(t, 0) - c.at(t - 1, 0)).norm();
    EXPECT_GT(path, 2.0) << seed;  // ≥ 0.8 of a turn on a circle of ≥ 0.5 m radius
  }
}

TEST(ChoreoLabels, TurnsChangeFacingByTheStatedSignAndAngle) {
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const double left = total_turn(make(StageAction::turn_left, seed)) * 180 / kPi;
    const double right = total_turn(make(StageAction::turn_right, seed)) * 180 / kPi;
    const double around = total_turn(make(StageAction::turn_around, seed)) * 180 / kPi;
    EXPECT_GT(left, 60) << seed;
    EXPECT_LT(left, 120) << seed;
    EXPECT_LT(right, -60) << seed;
    EXPECT_GT(right, -120) << seed;
    EXPECT_GT(std::abs(around), 150) << seed;
    EXPECT_LT(std::abs(around), 210) << seed;
  }
}

TEST(ChoreoLabels, StepAsideMovesSidewaysWithoutTurning) {
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    for (auto a : {StageAction::step_aside_left, StageAction::step_aside_right}) {
      const Posed p = make(a, seed);
      const double dx = p.at(p.frames() - 1, 0).x() - p.at(0, 0).x();
      EXPECT_GT(a == StageAction::step_aside_left ? dx : -dx, 0.18) << seed;
      EXPECT_LT(std::abs(total_turn(p)), 15 * kPi / 180) << seed;
    }
  }
}

TEST(ChoreoLabels, WaveRaisesThatHandAboveTheShoulderAndOscillates) {
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    for (auto a : {StageAction::wave_left, StageAction::wave_right, StageAction::wave_both}) {
      const Posed p = make(a, seed);
      for (int side = 0; side < 2; ++side) {
        const bool waving = a == StageAction::wave_both || (side == 0) == (a == StageAction::wave_left);
        const int wrist = side == 0 ? kLeftWrist : kRightWrist, shoulder = side == 0 ? kLeftShoulder : kRightShoulder;
        int raised = 0;
        std::vector<double> lateral;
        for (int t = 0; t < p.frames(); ++t) {
          if (p.at(t, wrist).y() > p.at(t, shoulder).y() + 0.1) {
            ++raised;
            lateral.push_back(p.local(t, p.at(t, wrist)).x());
          }
        }
        if (waving) {
          EXPECT_GE(raised, 16) << ft::stage_action_name(a) << " seed " << seed;  // at least 0.8 s up there
          EXPECT_GE(sign_changes(lateral, 0.003), 3) << ft::stage_action_name(a) << " seed " << seed;
        } else {
          EXPECT_EQ(raised, 0) << ft::stage_action_name(a) << " seed " << seed << " side " << side;
        }
      }
    }
  }
}

TEST(ChoreoLabels, BowPitchesTheSpineForwardAndComesBack) {
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const Posed p = make(StageAction::bow, seed);
    const auto lean = [&](int t) {
      const Vec3 up = p.local(t, p.at(t, 12)) - p.local(t, p.at(t, 0));
      return std::atan2(up.z(), up.y()) * 180 / kPi;
    };
    double most = -90;
    for (int t = 0; t < p.frames(); ++t) most = std::max(most, lean(t));
    EXPECT_GT(most, 10) << seed;  // idle stands within ~3°
    EXPECT_LT(std::abs(lean(p.frames() - 1)), 8) << seed;
  }
}

TEST(ChoreoLabels, PointExtendsThatArmInTheStatedDirection) {
  const double arm = skel().offset(18).norm() + skel().offset(20).norm();
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    for (auto a : {StageAction::point_left, StageAction::point_right, StageAction::point_forward, StageAction::point_audience}) {
      const Posed p = make(a, seed);
      const bool left_hand = p.c.params["hand"] == "left";
      const int wrist = left_hand ? kLeftWrist : kRightWrist, shoulder = left_hand ? kLeftShoulder : kRightShoulder;
      // The most extended frame with the hand lifted (a hanging arm is nearly straight too).
      int best = -1;
      double reach = 0;
      for (int t = 0; t < p.frames(); ++t) {
        const double r = (p.at(t, wrist) - p.at(t, shoulder)).norm();
        if (p.at(t, wrist).y() > p.at(t, shoulder).y() - 0.25 && r > reach) best = t, reach = r;
      }
      ASSERT_GE(best, 0) << ft::stage_action_name(a) << " seed " << seed;
      const Vec3 d = p.local(best, p.at(best, wrist)) - p.local(best, p.at(best, shoulder));
      EXPECT_GT(d.norm(), 0.93 * arm) << ft::stage_action_name(a) << " seed " << seed;
      const Vec3 u = d.normalized();
      const std::string what = ft::stage_action_name(a) + " seed " + std::to_string(seed) + " " + p.c.params.dump();
      if (a == StageAction::point_left) EXPECT_GT(u.x(), 0.5) << what;
      if (a == StageAction::point_right) EXPECT_LT(u.x(), -0.5) << what;
      if (a == StageAction::point_forward) EXPECT_GT(u.z(), 0.75) << what;
      if (a == StageAction::point_audience) EXPECT_GT(u.z(), 0.6) << what;  // a sweep reaches the side seats
      if (a == StageAction::point_audience) EXPECT_LT(u.y(), 0.0) << seed;  // down at people in front
    }
  }
}

TEST(ChoreoLabels, ClapBringsTheHandsTogetherRepeatedly) {
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const Posed p = make(StageAction::clap, seed);
    std::vector<double> gap;
    for (int t = 0; t < p.frames(); ++t) gap.push_back((p.at(t, kLeftWrist) - p.at(t, kRightWrist)).norm());
    int meetings = 0;
    bool apart = true;
    for (double g : gap) {
      if (apart && g < 0.1) ++meetings, apart = false;
      if (g > 0.14) apart = true;
    }
    EXPECT_GE(meetings, 3) << seed << " " << p.c.params.dump();
  }
}

TEST(ChoreoLabels, NodPitchesAndShakeYawsTheHead) {
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    for (auto a : {StageAction::nod, StageAction::shake_head}) {
      const Posed p = make(a, seed);
      double pmin = 9, pmax = -9, ymin = 9, ymax = -9;
      for (int t = 0; t < p.frames(); ++t) {
        const auto [pitch, yaw] = head_angles(p, t);
        pmin = std::min(pmin, pitch), pmax = std::max(pmax, pitch), ymin = std::min(ymin, yaw), ymax = std::max(ymax, yaw);
      }
      const double pitch_range = (pmax - pmin) * 180 / kPi, yaw_range = (ymax - ymin) * 180 / kPi;
      if (a == StageAction::nod) {
        EXPECT_GT(pitch_range, 8) << seed;
        EXPECT_LT(yaw_range, 0.6 * pitch_range) << seed;
      } else {
        EXPECT_GT(yaw_range, 20) << seed;
        EXPECT_LT(pitch_range, 0.6 * yaw_range) << seed;
      }
    }
  }
}

TEST(ChoreoLabels, ShrugRaisesBothShoulders) {
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const Posed p = make(StageAction::shrug, seed);
    for (int shoulder : {kLeftShoulder, kRightShoulder}) {
      const auto height = [&](int t) { return (p.global(t, 9).conjugate() * (p.at(t, shoulder) - p.at(t, 9))).y(); };
      double most = -1;
      for (int t = 0; t < p.frames(); ++t) most = std::max(most, height(t) - height(0));
      EXPECT_GT(most, 0.02) << seed;
    }
  }
}

TEST(ChoreoLabels, RaiseHandLiftsThatHandAboveTheHead) {
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    for (auto a : {StageAction::raise_left_hand, StageAction::raise_right_hand, StageAction::raise_both_hands}) {
      const Posed p = make(a, seed);
      for (int side = 0; side < 2; ++side) {
        const bool up = a == StageAction::raise_both_hands || (side == 0) == (a == StageAction::raise_left_hand);
        const int wrist = side == 0 ? kLeftWrist : kRightWrist, shoulder = side == 0 ? kLeftShoulder : kRightShoulder;
        int above = 0, above_shoulder = 0;
        for (int t = 0; t < p.frames(); ++t) {
          above += p.at(t, wrist).y() > p.at(t, kHead).y();
          above_shoulder += p.at(t, wrist).y() > p.at(t, shoulder).y();
        }
        if (up) EXPECT_GT(above, p.frames() / 6) << ft::stage_action_name(a) << " " << seed;
        else EXPECT_EQ(above_shoulder, 0) << ft::stage_action_name(a) << " " << seed;
      }
    }
  }
}

TEST(ChoreoLabels, HandsOnHipsAndCrossedArms) {
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const Posed hips = make(StageAction::hands_on_hips, seed), crossed = make(StageAction::cross_arms, seed);
    int on_hips = 0, arms_crossed = 0;
    for (int t = 0; t < hips.frames(); ++t) {
      const Vec3 l = hips.local(t, hips.at(t, kLeftWrist)), r = hips.local(t, hips.at(t, kRightWrist));
      const Vec3 le = hips.local(t, hips.at(t, 18)), re = hips.local(t, hips.at(t, 19));
      on_hips += std::abs(l.y()) < 0.12 && std::abs(r.y()) < 0.12 && l.x() > 0.12 && r.x() < -0.12 && le.x() > 0.25 && re.x() < -0.25;
    }
    for (int t = 0; t < crossed.frames(); ++t) {
      const Vec3 l = crossed.local(t, crossed.at(t, kLeftWrist)), r = crossed.local(t, crossed.at(t, kRightWrist));
      arms_crossed += l.x() < -0.03 && r.x() > 0.03 && l.z() > 0.05 && r.z() > 0.05;
    }
    EXPECT_GT(on_hips, hips.frames() / 5) << seed;
    EXPECT_GT(arms_crossed, crossed.frames() / 5) << seed;
  }
}

TEST(ChoreoLabels, LookAroundTurnsTheHeadBothWays) {
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const Posed p = make(StageAction::look_around, seed);
    double lo = 9, hi = -9;
    for (int t = 0; t < p.frames(); ++t) {
      const Vec3 f = p.global(t, 15) * Vec3(0, 0, 1);
      const double yaw = unwrap_delta(p.facing(t), std::atan2(f.x(), f.z()));
      lo = std::min(lo, yaw), hi = std::max(hi, yaw);
    }
    EXPECT_GT(hi * 180 / kPi, 15) << seed;
    EXPECT_LT(lo * 180 / kPi, -15) << seed;
    EXPECT_GT((hi - lo) * 180 / kPi, 40) << seed;
  }
}

TEST(ChoreoLabels, IdleStaysInPlaceAndShiftsWeight) {
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const Posed p = make(StageAction::idle, seed);
    double lo = 9, hi = -9, feet = 0;
    for (int t = 0; t < p.frames(); ++t) {
      lo = std::min(lo, p.at(t, 0).x()), hi = std::max(hi, p.at(t, 0).x());
      for (int j : {7, 8, 10, 11}) feet = std::max(feet, (p.at(t, j) - p.at(0, j)).norm());
    }
    EXPECT_LT(feet, 1e-6) << seed;
    EXPECT_GT(hi - lo, 0.01) << seed;  // the pelvis sways over one foot, then the other
    EXPECT_LT(hi - lo, 0.15) << seed;
  }
}

// Sliding: per-frame horizontal motion of a foot joint while it touches the floor (within 5 mm of its
// flat height in both frames; a lifting toe is higher within a frame).
struct FootStats {
  double worst_slide = 0, mean_slide = 0, lowest = 1e9, start_floor = 0;
  int contact_frames = 0;
};

FootStats foot_stats(const Posed& p) {
  FootStats s;
  double sum = 0;
  const int joints[4] = {7, 10, 8, 11};
  double flat[4];
  for (int k = 0; k < 4; ++k) flat[k] = p.at(0, joints[k]).y();
  s.start_floor = std::min(flat[1], flat[3]);
  for (int t = 0; t < p.frames(); ++t)
    for (int k = 0; k < 4; ++k) {
      s.lowest = std::min(s.lowest, p.at(t, joints[k]).y());
      if (t == 0) continue;
      const Vec3 a = p.at(t - 1, joints[k]), b = p.at(t, joints[k]);
      if (a.y() < flat[k] + 0.005 && b.y() < flat[k] + 0.005) {
        const double slide = std::hypot(b.x() - a.x(), b.z() - a.z());
        s.worst_slide = std::max(s.worst_slide, slide);
        sum += slide;
        ++s.contact_frames;
      }
    }
  s.mean_slide = s.contact_frames ? sum / s.contact_frames : 0;
  return s;
}

TEST(ChoreoPhysics, EveryActionKeepsFeetPlantedAboveTheFloorWithoutNaN) {
  double worst = 0, mean = 0;
  int clips = 0;
  for (int i = 0; i < ft::kStageActionCount; ++i) {
    for (std::uint64_t seed = 11; seed < 11 + kSeeds; ++seed) {
      const auto a = static_cast<StageAction>(i);
      const Posed p = make(a, seed);
      const std::string what = ft::stage_action_name(a) + " seed " + std::to_string(seed);
      ASSERT_NO_THROW(p.c.clip.validate()) << what;
      ASSERT_TRUE(p.pos.allFinite()) << what;
      EXPECT_GE(p.c.clip.duration(), 1.9) << what;
      EXPECT_LE(p.c.clip.duration(), 12.0) << what;
      const FootStats s = foot_stats(p);
      EXPECT_NEAR(s.start_floor, 0.0, 1e-3) << what;   // feet start flat on the floor (y = 0)
      EXPECT_GE(s.lowest, -1e-3) << what;              // and never go through it
      EXPECT_LT(s.worst_slide, 0.003) << what;         // < 3 mm per frame while touching the floor
      EXPECT_GT(s.contact_frames, p.frames()) << what;
      worst = std::max(worst, s.worst_slide);
      mean += s.mean_slide;
      ++clips;
      // No pops: the trunk, head and shoulders accelerate less than 0.04 m per frame² (16 m/s²); swinging
      // feet and clapping hands legitimately go faster.
      double accel = 0;
      for (int t = 2; t < p.frames(); ++t)
        for (int j : {0, 3, 6, 9, 12, 13, 14, 15, 16, 17}) accel = std::max(accel, (p.at(t, j) - 2 * p.at(t - 1, j) + p.at(t - 2, j)).norm());
      EXPECT_LT(accel, 0.04) << what;
      // Hands are never frozen: finger rotations vary over the clip.
      double finger = 0;
      for (int t = 1; t < p.frames(); ++t) finger = std::max(finger, ft::angle_between(p.c.clip.rotation(0, 26), p.c.clip.rotation(t, 26)));
      EXPECT_GT(finger, 0.02) << what;
    }
  }
  std::printf("[ choreo ] foot slide near the floor over %d clips: worst %.2f mm/frame, mean %.4f mm/frame\n", clips,
              worst * 1e3, mean / clips * 1e3);
}

TEST(ChoreoPhysics, WalkFeaturesShowFootContacts) {
  const Posed p = make(StageAction::walk_forward, 3);
  const ft::Matrix f = ft::encode_features(skel(), p.c.clip);
  ASSERT_TRUE(f.allFinite());
  double contact = 0;
  for (int t = 0; t < f.rows(); ++t) contact += f(t, ft::FeatureLayout::kContacts);
  EXPECT_GT(contact / f.rows(), 0.4);  // the left ankle is planted for a good part of a walk
  EXPECT_LT(contact / f.rows(), 0.999);
}

TEST(ChoreoMirror, MirroredAndUnmirroredPlansBothKeepTheLabel) {
  for (double mirror : {0.0, 1.0}) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      const std::string what = "mirror " + std::to_string(mirror) + " seed " + std::to_string(seed);
      const Posed wave = make(StageAction::wave_left, seed, mirror);
      EXPECT_EQ(wave.c.params["mirrored"], mirror > 0.5) << what;
      double left = -9, right = -9;
      for (int t = 0; t < wave.frames(); ++t) {
        left = std::max(left, wave.at(t, kLeftWrist).y() - wave.at(t, kLeftShoulder).y());
        right = std::max(right, wave.at(t, kRightWrist).y() - wave.at(t, kRightShoulder).y());
      }
      EXPECT_GT(left, 0.1) << what;
      EXPECT_LT(right, 0.0) << what;
      const Posed walk = make(StageAction::walk_right, seed, mirror);
      EXPECT_LT(walk.at(walk.frames() - 1, 0).x() - walk.at(0, 0).x(), -0.3) << what;
      EXPECT_LT(total_turn(make(StageAction::turn_right, seed, mirror)), -1.0) << what;
      // A symmetric action mirrored is a different clip (first foot, sway) with the same label.
      const Posed a = make(StageAction::walk_forward, seed, 0.0), b = make(StageAction::walk_forward, seed, 1.0);
      EXPECT_NE(a.c.params["first_foot"], b.c.params["first_foot"]) << what;
    }
  }
}

TEST(ChoreoDeterminism, SameSeedGivesTheSameClip) {
  for (auto a : {StageAction::walk_circle, StageAction::wave_both, StageAction::look_around}) {
    const Posed x = make(a, 42), y = make(a, 42), z = make(a, 43);
    EXPECT_EQ(x.c.clip.rotations, y.c.clip.rotations);
    EXPECT_EQ(x.c.clip.translation, y.c.clip.translation);
    EXPECT_EQ(x.c.captions, y.c.captions);
    EXPECT_TRUE(x.c.clip.rotations.rows() != z.c.clip.rotations.rows() || x.c.clip.rotations != z.c.clip.rotations);
  }
  EXPECT_EQ(ft::choreo_clip_seed(1, 5), ft::choreo_clip_seed(1, 5));
  EXPECT_NE(ft::choreo_clip_seed(1, 5), ft::choreo_clip_seed(1, 6));
  EXPECT_NE(ft::choreo_clip_seed(1, 5), ft::choreo_clip_seed(2, 5));
}

TEST(ChoreoCaptions, DistinctPhrasingsThatNameTheRightSide) {
  for (int i = 0; i < ft::kStageActionCount; ++i) {
    const auto a = static_cast<StageAction>(i);
    const std::string name = ft::stage_action_name(a);
    for (std::uint64_t seed = 1; seed <= 6; ++seed) {
      const Posed p = make(a, seed);
      ASSERT_EQ(p.c.captions.size(), 3u) << name;
      std::map<std::string, int> seen;
      for (const auto& c : p.c.captions) EXPECT_EQ(seen[c]++, 0) << name << ": " << c;
      const bool left = name.find("left") != std::string::npos, right = name.find("right") != std::string::npos;
      if (!left && !right) continue;
      const std::string side = left ? "left" : "right", other = left ? "right" : "left";
      for (const auto& c : p.c.captions) {
        EXPECT_NE(c.find(side), std::string::npos) << name << ": " << c;
        // Pointing across the body names the other hand; nothing else may name the other side.
        if (name.rfind("point", 0) != 0) EXPECT_EQ(c.find(other), std::string::npos) << name << ": " << c;
      }
    }
  }
}

}  // namespace
