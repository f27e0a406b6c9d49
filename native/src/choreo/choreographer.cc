// The choreographer's public entry points (choreographer.h): the action vocabulary, options, per-clip
// seeds, and choreograph(), which draws the variation, builds the plan, mirrors it and realises it.
#include "freetalker/choreo/choreographer.h"

#include <algorithm>
#include <cmath>

#include "choreo/choreo_performance.h"
#include "freetalker/base/error.h"
#include "freetalker/base/seeds.h"

namespace ft {

const std::vector<std::string>& stage_action_names() {
  static const std::vector<std::string> names = {
      "walk_forward", "walk_backward", "walk_left", "walk_right", "walk_circle",
      "turn_left", "turn_right", "turn_around", "step_aside_left", "step_aside_right",
      "idle", "wave_left", "wave_right", "wave_both", "bow",
      "point_left", "point_right", "point_forward", "point_audience", "clap",
      "nod", "shake_head", "shrug", "raise_left_hand", "raise_right_hand",
      "raise_both_hands", "hands_on_hips", "cross_arms", "look_around"};
  return names;
}

std::string stage_action_name(StageAction action) {
  const int index = static_cast<int>(action);
  if (index < 0 || index >= kStageActionCount) throw Error("stage action " + std::to_string(index) + " is out of range");
  return stage_action_names()[static_cast<size_t>(index)];
}

StageAction stage_action_from_name(const std::string& name) {
  const auto& names = stage_action_names();
  const auto found = std::find(names.begin(), names.end(), name);
  if (found == names.end()) {
    std::string all;
    for (const auto& n : names) all += (all.empty() ? "" : ", ") + n;
    throw Error("unknown stage action '" + name + "' (known: " + all + ")");
  }
  return static_cast<StageAction>(found - names.begin());
}

StageAction mirrored_action(StageAction a) {
  using A = StageAction;
  switch (a) {
    case A::walk_left: return A::walk_right;
    case A::walk_right: return A::walk_left;
    case A::turn_left: return A::turn_right;
    case A::turn_right: return A::turn_left;
    case A::step_aside_left: return A::step_aside_right;
    case A::step_aside_right: return A::step_aside_left;
    case A::wave_left: return A::wave_right;
    case A::wave_right: return A::wave_left;
    case A::point_left: return A::point_right;
    case A::point_right: return A::point_left;
    case A::raise_left_hand: return A::raise_right_hand;
    case A::raise_right_hand: return A::raise_left_hand;
    default: return a;
  }
}

void ChoreoOptions::validate() const {
  if (!(fps >= 5 && fps <= 240)) throw Error("choreographer option 'fps' must lie in [5, 240], got " + std::to_string(fps));
  if (!(min_seconds >= 1.0)) throw Error("choreographer option 'min_seconds' must be at least 1, got " + std::to_string(min_seconds));
  if (!(max_seconds >= min_seconds && max_seconds <= 60))
    throw Error("choreographer option 'max_seconds' must lie in [min_seconds, 60], got " + std::to_string(max_seconds));
  if (!(mirror_probability >= 0 && mirror_probability <= 1))
    throw Error("choreographer option 'mirror_probability' must lie in [0, 1]");
  if (captions_per_clip < 0 || captions_per_clip > 10)
    throw Error("choreographer option 'captions_per_clip' must lie in [0, 10]");
}

std::uint64_t choreo_clip_seed(std::uint64_t master_seed, std::uint64_t clip_index) {
  return mix_seed(master_seed, clip_index);  // neighbouring indices give unrelated streams
}

ChoreoClip choreograph(StageAction action, std::uint64_t seed, const Skeleton& skeleton, const ChoreoOptions& options) {
  options.validate();
  const choreo::Body body(skeleton);
  choreo::Rng rng(seed);
  // Mirroring: build the mirror-image action and reflect the whole plan, so asymmetric details (first
  // foot, head tilt, which hand rests on the heart) appear on both sides with the label still right.
  const bool mirrored = rng.chance(options.mirror_probability);
  const StageAction authored = mirrored ? mirrored_action(action) : action;
  choreo::Performance p = choreo::is_locomotion(authored) ? choreo::build_locomotion(authored, body, rng, options)
                                                          : choreo::build_upper_body(authored, body, rng, options);
  const double liveliness = p.params.value("liveliness", 1.0);
  choreo::add_breathing_and_hands(p, rng, liveliness);
  choreo::add_follow_through(p);
  if (mirrored) choreo::mirror(p);

  ChoreoClip out;
  out.action = stage_action_name(action);
  out.actions = {out.action};
  out.params = p.params;
  out.params["mirrored"] = mirrored;
  out.params["seconds"] = p.seconds();
  out.clip = choreo::realise(p, body);
  out.captions = choreo::caption_action(out.action, out.params, rng, options.captions_per_clip);
  return out;
}

}  // namespace ft
