// Captions from SmartBody and HDM05 clip names, and the labels.json sidecar (source_labels.h).
#include "freetalker/data/source_labels.h"

#include <cctype>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <utility>

#include "freetalker/base/error.h"
#include "freetalker/base/file_checks.h"
#include "freetalker/data/convert_bvh.h"
#include "freetalker/io/npy.h"
#include "io/npy_internal.h"

namespace ft {
namespace fs = std::filesystem;

namespace {

// Phrasings, third person after "a person". {with} becomes " with the left hand" / " with the right
// hand" / " with both hands" (nothing when the name does not say); {hand} "the left hand" / "both
// hands" / "a hand"; {hands} likewise but "their hands" when unknown.
using Phrase = std::pair<const char*, const char*>;

// USC ICT sets (ChrBrad, ChrGarza): the gesture part of the name, hand and take removed.
constexpr Phrase kIctPhrases[] = {
    {"", "stands idle"},
    {"ArmStretch", "stretches their arms"},
    {"BeatFistMid", "beats a fist at chest height{with}"},
    {"BeatFlip", "makes a flipping beat gesture{with}"},
    {"BeatForward", "makes a beat gesture forward{with}"},
    {"BeatHigh", "makes a high beat gesture{with}"},
    {"BeatLow", "makes a low beat gesture{with}"},
    {"BeatMid", "makes a beat gesture at chest height{with}"},
    {"BeatPointMid", "points and beats at chest height{with}"},
    {"Besides", "waves {hand} aside as if saying besides"},
    {"Chop", "makes a chopping gesture{with}"},
    {"Contemplate", "pauses and contemplates"},
    {"DeicticLeft", "points to the left{with}"},
    {"DeicticRight", "points to the right{with}"},
    {"EmptyLarge", "spreads empty open hands wide"},
    {"EmptyMedium", "holds out empty open hands"},
    {"Example", "holds out {hand} as if giving an example"},
    {"Frame", "frames something between the hands"},
    {"Guitar", "plays air guitar"},
    {"Here", "points down in front{with} to say here"},
    {"However", "turns {hand} aside as if saying however"},
    {"InclusivityNeg", "sweeps {hands} outward in a dismissive, all-inclusive gesture"},
    {"InclusivityPos", "sweeps {hands} outward in a welcoming, all-inclusive gesture"},
    {"IndicateLeft", "points to the left{with}"},
    {"IndicateRight", "points to the right{with}"},
    {"Me", "points to themself{with}"},
    {"NegateForwardLow", "waves {hand} low in front in a negating gesture"},
    {"NegateForwardMid", "waves {hand} in front at chest height in a negating gesture"},
    {"NegateLeftLow", "waves {hand} low to the left in a negating gesture"},
    {"NegateLeftMid", "waves {hand} to the left at chest height in a negating gesture"},
    {"NegateRightLow", "waves {hand} low to the right in a negating gesture"},
    {"NegateRightMid", "waves {hand} to the right at chest height in a negating gesture"},
    {"Negative", "makes a negative gesture{with}"},
    {"NoForward", "gestures no toward the front{with}"},
    {"NoLeft", "gestures no to the left{with}"},
    {"NoRight", "gestures no to the right{with}"},
    {"Offer", "holds out {hands} in an offering gesture"},
    {"Plea", "makes a pleading gesture{with}"},
    {"Point", "points forward{with}"},
    {"Receive", "draws {hand} in as if receiving something"},
    {"Safe", "sweeps {hand} out flat as if calling safe"},
    {"ScratchChest", "scratches their chest"},
    {"ScratchHead", "scratches their head{with}"},
    {"ScratchTemple", "scratches their temple{with}"},
    {"ScrewYou", "makes a rude, dismissive gesture{with}"},
    {"ShoulderStretch", "stretches their shoulders"},
    {"Shrug", "shrugs"},
    {"SqueezeHand", "squeezes one hand with the other"},
    {"Stop", "raises {hands} to say stop"},
    {"StopForward", "raises {hands} toward the front to say stop"},
    {"StopLeft", "raises {hands} to the left to say stop"},
    {"StopRight", "raises {hands} to the right to say stop"},
    {"Surround", "circles {hands} around an imaginary object"},
    {"Think", "pauses and thinks"},
    {"ToIdle", "returns to a relaxed standing pose"},
    {"ToIdleFight", "moves into a fighting stance"},
    {"ToLocIdle", "shifts into a ready stance before walking"},
    {"ToWalk01_Turn180Rt", "turns around to the right and starts walking"},
    {"ToWalk01_Turn360Rt", "turns a full circle to the right and starts walking"},
    {"ToWalk01_Turn90Rt", "turns to the right and starts walking"},
    {"TouchHands", "touches their hands together"},
    {"We", "gestures to themself and the listeners{with}, as if saying we"},
    {"WeightShift", "shifts their weight from one foot to the other"},
    {"When", "opens {hands} in a questioning gesture, as if asking when"},
    {"You", "points at the listener{with}"},
    {"YouForward", "points at the listener in front{with}"},
    {"YouLeft", "points at someone on the left{with}"},
    {"YouPoint", "points straight at the listener{with}"},
    {"YouRight", "points at someone on the right{with}"},
};

// PNGestures (Perception Neuron): lower-case names; the hand comes from the motion.
constexpr Phrase kPerceptionNeuronPhrases[] = {
    {"bigger", "spreads {hands} apart to show something bigger"},
    {"idle", "stands idle"},
    {"inclusivity", "sweeps {hands} outward in an all-inclusive gesture"},
    {"me", "points to themself{with}"},
    {"negation", "makes a negating gesture{with}"},
    {"pointcenter", "points straight ahead{with}"},
    {"pointhere", "points down in front{with}, as if saying here"},
    {"pointleft", "points to the left{with}"},
    {"pointright", "points to the right{with}"},
    {"question", "makes a questioning gesture{with}"},
    {"stop", "raises {hands} to say stop"},
    {"us", "gestures to themself and the listeners{with}, as if saying us"},
    {"we", "gestures to themself and the listeners{with}, as if saying we"},
    {"you", "points at the listener{with}"},
};

const std::map<std::string, std::string>& smartbody_phrases() {
  static const std::map<std::string, std::string> phrases = [] {
    std::map<std::string, std::string> all(std::begin(kIctPhrases), std::end(kIctPhrases));
    all.insert(std::begin(kPerceptionNeuronPhrases), std::end(kPerceptionNeuronPhrases));
    return all;
  }();
  return phrases;
}

// HDM05 motion classes (Müller et al. 2007, "cut" clips), as in the file names.
const std::map<std::string, std::string>& hdm05_phrases() {
  static const std::map<std::string, std::string> phrases = {
      {"depositFloorR", "bends down and puts something on the floor with the right hand"},
      {"elbowToKnee1RepsLelbowStart", "touches an elbow to the opposite knee once, starting with the left elbow"},
      {"grabHighR", "reaches up and grabs something high with the right hand"},
      {"hopBothLegs1hops", "hops once on both legs"},
      {"jogLeftCircle4StepsRstart", "jogs four steps in a circle to the left, starting with the right foot"},
      {"jumpingJack", "does jumping jacks"},
      {"jumpingJack1Reps", "does one jumping jack"},
      {"kickLFront1Reps", "kicks forward once with the left leg"},
      {"lieDownFloor", "lies down on the floor"},
      {"rotateArmsBothBackward1Reps", "circles both arms backwards once"},
      {"sneak2StepsLStart", "sneaks two steps forward, starting with the left foot"},
      {"squat1Reps", "does one squat"},
      {"throwBasketball", "throws a basketball"},
  };
  return phrases;
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

std::string strip_take(std::string s) {
  while (!s.empty() && std::isdigit(static_cast<unsigned char>(s.back()))) s.pop_back();
  return s;
}

// "NegateLeftMid" → "negate left mid": the fallback phrasing of names the tables lack.
std::string words_of(const std::string& name) {
  std::string out;
  for (std::size_t i = 0; i < name.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(name[i]);
    const bool boundary = i > 0 && (std::isupper(c) || (std::isdigit(c) && !std::isdigit(static_cast<unsigned char>(name[i - 1]))));
    if (c == '_') out += ' ';
    else out += std::string(boundary ? " " : "") + static_cast<char>(std::tolower(c));
  }
  return out;
}

std::string fill(std::string phrase, const std::string& hand) {
  const std::string the = hand == "both" ? "both hands" : "the " + hand + " hand";
  const std::map<std::string, std::string> slots = {{"{with}", hand.empty() ? "" : " with " + the},
                                                    {"{hand}", hand.empty() ? "a hand" : the},
                                                    {"{hands}", hand.empty() ? "their hands" : the}};
  for (const auto& [slot, text] : slots)
    for (auto at = phrase.find(slot); at != std::string::npos; at = phrase.find(slot)) phrase.replace(at, slot.size(), text);
  return phrase;
}

}  // namespace

SourceLabel smartbody_label(const std::string& motion_name, const std::string& moving_hand) {
  SourceLabel label;
  label.raw = motion_name;
  std::string gesture;
  bool intense = false;
  const auto at = motion_name.find('@');
  if (at != std::string::npos) {
    // CHARACTER@BASE[_GESTURE]: the base pose (Idle01, IdleStand01) is the clip's start, not its meaning.
    const auto underscore = motion_name.find('_', at);
    gesture = underscore == std::string::npos ? "" : strip_take(motion_name.substr(underscore + 1));
  } else {
    // PNGestures: GESTURE[_intense][TAKE].
    gesture = strip_take(motion_name);
    intense = ends_with(gesture, "_intense");
    if (intense) gesture.erase(gesture.size() - 8);
  }
  const auto& phrases = smartbody_phrases();
  if (!phrases.count(gesture)) {
    for (const auto& [suffix, hand] : {std::pair<const char*, const char*>{"Both", "both"}, {"Bt", "both"}, {"Lf", "left"}, {"Rt", "right"}}) {
      if (!ends_with(gesture, suffix)) continue;
      label.hand = hand;
      gesture.erase(gesture.size() - std::string(suffix).size());
      break;
    }
  }
  label.gesture = gesture;
  const bool one_hand = label.hand == "left" || label.hand == "right";
  if (one_hand && (moving_hand == "left" || moving_hand == "right") && moving_hand != label.hand)
    label.hand = moving_hand, label.hand_corrected = true;
  if (label.hand.empty() && !moving_hand.empty()) label.hand = moving_hand, label.hand_from_motion = true;
  const auto found = phrases.find(gesture);
  label.known = found != phrases.end();
  const std::string phrase = label.known ? found->second : "makes a " + words_of(gesture) + " gesture{with}";
  label.caption = std::string("a person ") + (intense ? "emphatically " : "") + fill(phrase, label.hand);
  return label;
}

SourceLabel hdm05_label(const std::string& name) {
  SourceLabel label;
  label.raw = name;
  // HDM_<actor>_<class>_<take>_<fps>: the class sits between the actor and the last two fields.
  std::vector<std::string> parts;
  std::stringstream in(name);
  for (std::string part; std::getline(in, part, '_');) parts.push_back(part);
  if (parts.size() >= 5 && parts[0] == "HDM") {
    std::string cls;
    for (std::size_t k = 2; k + 2 < parts.size(); ++k) cls += (cls.empty() ? "" : "_") + parts[k];
    label.raw = cls;
  }
  label.gesture = label.raw;
  const auto found = hdm05_phrases().find(label.raw);
  label.known = found != hdm05_phrases().end();
  label.caption = "a person " + (label.known ? found->second : "does the motion '" + words_of(label.raw) + "'");
  return label;
}

std::map<std::string, std::vector<std::string>> captions_by_stem(const std::string& csv_path) {
  std::map<std::string, std::vector<std::string>> captions;
  if (csv_path.empty()) return captions;
  for (const auto& row : read_csv(csv_path)) {
    const auto file = row.find("file");
    auto text = row.find("description");
    if (text == row.end()) text = row.find("caption");
    if (file == row.end() || text == row.end()) throw Error(csv_path + ": needs a 'file' column and a 'description' or 'caption' column");
    if (!text->second.empty()) captions[fs::path(file->second).stem().string()].push_back(text->second);
  }
  return captions;
}

void write_clip_positions(const std::string& dataset_dir, const std::map<std::string, Matrix>& positions,
                          const ConvertSummary& summary) {
  for (const PlausibilityReport& written : summary.plausibility) {
    const auto found = positions.find(written.clip);
    if (found == positions.end()) continue;
    fs::create_directories(fs::path(dataset_dir) / "positions");
    write_npy((fs::path(dataset_dir) / "positions" / (found->first + ".npy")).string(),
              NpyArray::from_matrix(found->second, NpyDType::f32));
  }
}

void write_clip_labels(const std::string& dataset_dir, const std::vector<ClipLabel>& labels, bool merge) {
  using nlohmann::json;
  const fs::path path = fs::path(dataset_dir) / "labels.json";
  json clips = json::array();
  std::set<std::string> ids;
  for (const auto& l : labels) ids.insert(l.id);
  if (merge && fs::exists(path)) {
    // Keep what an earlier run wrote for other clips (the file may also be another tool's sidecar).
    std::ifstream in(path);
    const json old = json::parse(in, nullptr, /*allow_exceptions=*/false);
    if (old.is_object() && old.contains("clips") && old["clips"].is_array())
      for (const auto& clip : old["clips"])
        if (!clip.contains("id") || !clip["id"].is_string() || !ids.count(clip["id"].get<std::string>())) clips.push_back(clip);
  }
  for (const auto& l : labels)
    clips.push_back({{"id", l.id}, {"source", l.source}, {"action", l.label}, {"caption", l.caption}, {"file", l.file}});
  const json doc = {{"format", "freetalker-clip-labels"}, {"version", 1}, {"clips", std::move(clips)}};
  const std::string text = doc.dump(1) + "\n";
  write_file_atomically(path.string(), [&](const std::string& temporary) {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out || !(out << text).flush()) throw Error(temporary + ": cannot write (" + os_error_text(errno) + ")");
  });
}

}  // namespace ft
