// Captions for choreographer clips: several phrasings per clip from templates and synonym lists, in the
// plain style of HumanML3D / KIT annotations ("a person walks forward slowly", "someone waves with the
// left hand"). The words agree with the clip's drawn variation (hand, direction, speed, count, depth).
#include <algorithm>
#include <functional>
#include <optional>
#include <set>

#include "choreo/choreo_performance.h"

namespace ft::choreo {
namespace {

using nlohmann::json;

struct Subject {
  const char* noun;
  const char* their;  // possessive that agrees with the noun
};
const Subject kSubjects[] = {{"a person", "their"}, {"a person", "their"}, {"the person", "their"}, {"someone", "their"},
                             {"a man", "his"},      {"a woman", "her"},    {"the speaker", "their"}, {"a speaker", "their"},
                             {"the presenter", "their"}, {"a figure", "its"}};

struct Say {
  Rng& rng;
  Subject subject;
  const json& params;
  template <size_t N>
  std::string pick(const char* const (&options)[N]) { return options[rng.below(static_cast<int>(N))]; }
  std::string s() { return subject.noun; }
  std::string their() { return subject.their; }
  std::string the() { return rng.chance(0.5) ? "the" : their(); }
  std::string str(const char* key, const std::string& fallback = "") const {
    return params.contains(key) && params[key].is_string() ? params[key].get<std::string>() : fallback;
  }
  double num(const char* key, double fallback) const {
    return params.contains(key) && params[key].is_number() ? params[key].get<double>() : fallback;
  }
  // " slowly" / " quickly" / "" for a speed in m/s (walks) or a speed factor (gestures).
  std::string pace(double slow, double fast) {
    const double v = num("speed", 0.5 * (slow + fast));
    if (v < slow) return rng.chance(0.7) ? " " + pick({"slowly", "at a slow pace", "calmly", "leisurely"}) : "";
    if (v > fast) return rng.chance(0.7) ? " " + pick({"quickly", "briskly", "at a fast pace", "energetically"}) : "";
    return "";
  }
  std::string hand(const std::string& side) {
    const int k = rng.below(4);
    if (k == 0) return "with the " + side + " hand";
    if (k == 1) return "with " + their() + " " + side + " hand";
    if (k == 2) return "using the " + side + " hand";
    return "with the " + side + " arm";
  }
  std::string count_word(int n) {
    static const char* words[] = {"zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten"};
    if (n == 2 && rng.chance(0.5)) return "twice";
    return (n >= 0 && n <= 10 ? words[n] : std::to_string(n)) + std::string(" times");
  }
};

std::string side_of(const std::string& label) { return label.find("left") != std::string::npos ? std::string("left") : std::string("right"); }

// Each family of labels below returns nothing for a label it does not know, before drawing anything, so
// the draws of a caption are those of its own label alone.

// Walking: forward, backward, left / right (sidestepping or turning to walk), in a circle. `then` is
// the drawn closing phrase ("and then stops").
std::optional<std::string> walk_caption(const std::string& label, Say& say, const std::string& then) {
  Rng& rng = say.rng;
  const std::string s = say.s();
  if (label == "walk_forward")
    switch (rng.below(5)) {
      case 0: return s + " walks forward" + say.pace(0.6, 0.95) + then;
      case 1: return s + " takes " + std::to_string(static_cast<int>(say.num("steps", 4))) + " steps forward";
      case 2: return s + " walks straight ahead" + say.pace(0.6, 0.95);
      case 3: return s + " walks toward the audience" + then;
      default: return s + " moves forward a few steps" + say.pace(0.6, 0.95);
    }
  if (label == "walk_backward")
    switch (rng.below(4)) {
      case 0: return s + " walks backwards" + say.pace(0.35, 0.5);
      case 1: return s + " takes a few steps back" + then;
      case 2: return s + " backs away" + say.pace(0.35, 0.5);
      default: return s + " walks backward while facing forward";
    }
  if (label == "walk_left" || label == "walk_right") {
    const std::string d = side_of(label);
    if (say.str("style") == "sidestep")
      switch (rng.below(4)) {
        case 0: return s + " sidesteps to the " + d;
        case 1: return s + " shuffles sideways to " + say.their() + " " + d;
        case 2: return s + " steps sideways to the " + d + " while facing forward";
        default: return s + " moves to the " + d + " with side steps";
      }
    const std::string back = say.str("style") == "turn_walk_face_front" ? say.pick({" and turns back to the front", " and then faces forward again"}) : "";
    switch (rng.below(4)) {
      case 0: return s + " turns " + d + " and walks" + back;
      case 1: return s + " walks to the " + d + say.pace(0.6, 0.95) + back;
      case 2: return s + " turns to the " + d + " and walks a few steps" + back;
      default: return s + " walks over to " + say.their() + " " + d + back;
    }
  }
  if (label == "walk_circle") {
    const std::string d = say.str("turning", "left");
    switch (rng.below(4)) {
      case 0: return s + " walks in a circle" + say.pace(0.6, 0.95);
      case 1: return s + " walks around in a circle, turning " + d;
      case 2: return s + " paces in a circle";
      default: return s + " walks in a " + (say.num("angle_degrees", 360) > 300 ? "full circle" : "circle") + " to the " + d;
    }
  }
  return std::nullopt;
}

// Turning on the spot and stepping aside, and standing idle: the feet move little or not at all.
std::optional<std::string> turn_or_stand_caption(const std::string& label, Say& say) {
  Rng& rng = say.rng;
  const std::string s = say.s();
  if (label == "turn_left" || label == "turn_right") {
    const std::string d = side_of(label);
    switch (rng.below(4)) {
      case 0: return s + " turns to the " + d;
      case 1: return s + " turns " + d;
      case 2: return s + " turns to face " + say.their() + " " + d;
      default: return s + " turns about ninety degrees to the " + d;
    }
  }
  if (label == "turn_around") {
    switch (rng.below(4)) {
      case 0: return s + " turns around";
      case 1: return s + " turns all the way around";
      case 2: return s + " turns around to face the other way";
      default: return s + " makes a half turn to the " + say.str("turning", "left");
    }
  }
  if (label == "step_aside_left" || label == "step_aside_right") {
    const std::string d = side_of(label);
    switch (rng.below(4)) {
      case 0: return s + " steps to the " + d;
      case 1: return s + " steps aside to the " + d;
      case 2: return s + " takes a step to the " + d + " side";
      default: return s + " moves sideways to the " + d;
    }
  }
  if (label == "idle") {
    switch (rng.below(5)) {
      case 0: return s + " stands still";
      case 1: return s + " stands and shifts " + say.their() + " weight from one foot to the other";
      case 2: return s + " stands in place, breathing calmly";
      case 3: return s + " waits, standing" + (say.num("glances", 0) > 0 ? " and glancing around" : "");
      default: return s + " is standing idle";
    }
  }
  return std::nullopt;
}

// Greeting the audience: waving and bowing (how deep, a hand on the heart).
std::optional<std::string> greeting_caption(const std::string& label, Say& say) {
  Rng& rng = say.rng;
  const std::string s = say.s();
  if (label == "wave_left" || label == "wave_right" || label == "wave_both") {
    const bool both = label == "wave_both";
    const std::string h = both ? say.pick({"with both hands", "with both arms", "using both hands"}) : say.hand(side_of(label));
    switch (rng.below(5)) {
      case 0: return s + " waves " + h;
      case 1: return s + " waves hello " + h;
      case 2: return s + (both ? " raises both hands and waves" : " raises the " + side_of(label) + " hand and waves");
      case 3: return "the speaker greets the audience by waving " + h;
      default: return s + " waves goodbye " + h;
    }
  }
  if (label == "bow") {
    const double depth = say.num("depth_degrees", 35);
    const std::string how = depth > 40 ? say.pick({" deeply", " low"}) : depth < 30 ? say.pick({" slightly", " a little"}) : "";
    const std::string extra = say.str("hands") == "hand_on_heart" ? say.pick({" with a hand on the chest", " holding a hand over the heart"}) : "";
    switch (rng.below(4)) {
      case 0: return s + " bows" + how + extra;
      case 1: return s + " bows to the audience" + extra;
      case 2: return s + " bends forward at the waist and stands back up";
      default: return s + " takes a" + (depth < 30 ? " small" : "") + " bow" + extra;
    }
  }
  return std::nullopt;
}

// Pointing: to a side (naming the hand that points), forward, at the audience (maybe sweeping across it).
std::optional<std::string> pointing_caption(const std::string& label, Say& say) {
  Rng& rng = say.rng;
  const std::string s = say.s();
  if (label == "point_left" || label == "point_right") {
    const std::string d = side_of(label), h = say.hand(say.str("hand", d));
    switch (rng.below(4)) {
      case 0: return s + " points to the " + d;
      case 1: return s + " points to the " + d + " " + h;
      case 2: return s + " points to " + say.their() + " " + d + " side";
      default: return s + " stretches out an arm and points " + d;
    }
  }
  if (label == "point_forward") {
    switch (rng.below(3)) {
      case 0: return s + " points forward";
      case 1: return s + " points straight ahead " + say.hand(say.str("hand", "right"));
      default: return s + " extends an arm and points to the front";
    }
  }
  if (label == "point_audience") {
    const bool sweep = say.params.value("sweep", false);
    switch (rng.below(3)) {
      case 0: return s + " points at the audience";
      case 1: return s + (sweep ? " points across the crowd" : " points toward someone in the crowd");
      default: return s + " points at the people in front " + say.hand(say.str("hand", "right"));
    }
  }
  return std::nullopt;
}

// Repeated gestures, where the count can be said: clapping, nodding, shaking the head, shrugging.
std::optional<std::string> repeated_caption(const std::string& label, Say& say) {
  Rng& rng = say.rng;
  const std::string s = say.s();
  if (label == "clap") {
    const int n = static_cast<int>(say.num("claps", 4));
    switch (rng.below(5)) {
      case 0: return s + " claps";
      case 1: return s + " claps " + say.count_word(n);
      case 2: return s + " claps " + say.their() + " hands";
      case 3: return s + " applauds";
      default: return s + " claps the hands in front of the chest" + say.pace(0.9, 1.15);
    }
  }
  if (label == "nod") {
    const int n = static_cast<int>(say.num("count", 2));
    switch (rng.below(4)) {
      case 0: return s + " nods";
      case 1: return s + " nods " + say.their() + " head " + say.count_word(n);
      case 2: return s + " nods yes";
      default: return s + " nods in agreement";
    }
  }
  if (label == "shake_head") {
    switch (rng.below(4)) {
      case 0: return s + " shakes " + say.their() + " head";
      case 1: return s + " shakes the head no";
      case 2: return s + " shakes " + say.their() + " head in disagreement";
      default: return s + " shakes the head from side to side";
    }
  }
  if (label == "shrug") {
    switch (rng.below(4)) {
      case 0: return s + " shrugs";
      case 1: return s + " shrugs " + say.their() + " shoulders";
      case 2: return s + " shrugs with the palms up";
      default: return s + " raises the shoulders in a shrug" + (say.num("shrugs", 1) > 1 ? " twice" : "");
    }
  }
  return std::nullopt;
}

// Held poses of the arms and the head: raised hands, hands on hips, crossed arms, looking around.
std::optional<std::string> held_pose_caption(const std::string& label, Say& say) {
  Rng& rng = say.rng;
  const std::string s = say.s();
  if (label == "raise_left_hand" || label == "raise_right_hand") {
    const std::string d = side_of(label);
    switch (rng.below(4)) {
      case 0: return s + " raises the " + d + " hand";
      case 1: return s + " raises " + say.their() + " " + d + " arm";
      case 2: return s + " puts up the " + d + " hand";
      default: return s + " lifts the " + d + " hand above the head";
    }
  }
  if (label == "raise_both_hands") {
    switch (rng.below(3)) {
      case 0: return s + " raises both hands";
      case 1: return s + " lifts both arms up";
      default: return s + " puts both hands in the air";
    }
  }
  if (label == "hands_on_hips") {
    switch (rng.below(3)) {
      case 0: return s + " puts " + say.their() + " hands on " + say.their() + " hips";
      case 1: return s + " stands with the hands on the hips";
      default: return s + " places both hands on the hips";
    }
  }
  if (label == "cross_arms") {
    switch (rng.below(3)) {
      case 0: return s + " crosses " + say.their() + " arms";
      case 1: return s + " folds the arms across the chest";
      default: return s + " stands with arms crossed";
    }
  }
  if (label == "look_around") {
    switch (rng.below(4)) {
      case 0: return s + " looks around";
      case 1: return s + " looks to the left and to the right";
      case 2: return s + " turns the head to look around";
      default: return s + " glances " + (say.str("first", "left") == "left" ? "left and right" : "right and left");
    }
  }
  return std::nullopt;
}

std::string one_caption(const std::string& label, const json& params, Rng& rng) {
  Say say{rng, kSubjects[rng.below(10)], params};
  // The closing phrase is drawn for every label, used or not: the draws after it stay where they were.
  const std::string then = say.pick({"", " and then stops", " and stops", " then stands still"});
  if (auto caption = walk_caption(label, say, then)) return *caption;
  if (auto caption = turn_or_stand_caption(label, say)) return *caption;
  if (auto caption = greeting_caption(label, say)) return *caption;
  if (auto caption = pointing_caption(label, say)) return *caption;
  if (auto caption = repeated_caption(label, say)) return *caption;
  if (auto caption = held_pose_caption(label, say)) return *caption;
  return say.s() + " moves";
}

}  // namespace

std::vector<std::string> caption_action(const std::string& label, const json& params, Rng& rng, int count) {
  // Distinct phrasings: two captions that differ only in the subject ("a person" / "someone") count as
  // one, unless no other phrasing turns up.
  const auto without_subject = [](const std::string& caption) {
    for (const auto& subject : kSubjects) {
      const std::string noun = subject.noun;
      if (caption.compare(0, noun.size(), noun) == 0) return caption.substr(noun.size());
    }
    return caption;
  };
  std::vector<std::string> out;
  std::set<std::string> seen, phrasings;
  for (int attempt = 0; attempt < 30 * count && static_cast<int>(out.size()) < count; ++attempt) {
    std::string caption = one_caption(label, params, rng);
    if (seen.count(caption) || (attempt < 20 * count && phrasings.count(without_subject(caption)))) continue;
    seen.insert(caption);
    phrasings.insert(without_subject(caption));
    out.push_back(std::move(caption));
  }
  return out;
}

}  // namespace ft::choreo
