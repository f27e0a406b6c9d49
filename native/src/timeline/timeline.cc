// The timeline JSON (DESIGN §9, docs/TIMELINE.md): parsing, validation and the way back to JSON.
//
// Timelines are hand-written or exported from the Blender add-on, and a mistake found after minutes of
// sampling costs those minutes, so everything is checked up front and every message names the file and
// the segment (by its JSON position, which is what the user can find in the file).
#include "freetalker/timeline/timeline.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <system_error>
#include <sstream>

#include "base/json_checks.h"
#include "freetalker/base/constants.h"
#include "freetalker/base/error.h"
#include "freetalker/base/file_checks.h"
#include "freetalker/base/seeds.h"
#include "freetalker/motion/skeleton.h"
#include "freetalker/timeline/segment_label.h"

namespace ft {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::vector<std::string> kTopKeys = {"fps", "seed", "segments", "keys"};
const std::vector<std::string> kPoseKeyKeys = {"time", "frame", "rotations", "translation", "ease"};
constexpr double kMinEase = 0.05, kMaxEase = 5.0;  // one model frame; longer than any gesture
// A quaternion this far from unit length is a typo or the wrong convention, not rounding.
constexpr double kUnitTolerance = 1e-3;
const std::vector<std::string> kSegmentKeys = {"start", "end", "start_frame", "end_frame", "text",
                                               "audio", "audio_offset", "gamma", "seed",
                                               "arrive", "arrive_in", "arrive_facing"};
// Farther than any stage: a target beyond it is a unit mistake (centimetres for metres), not a walk.
constexpr double kMaxArrivalMetres = 1000.0;
constexpr double kMaxFps = 1000.0;
// Below one frame a second a timeline of seconds rounds to (nearly) no output frames.
constexpr double kMinFps = 1.0;

std::string format_number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

[[noreturn]] void fail(const std::string& where, const std::string& why) { throw Error(where + ": " + why); }

// A JSON value as an error message shows it: scalars as written (long strings cut at a character
// boundary), arrays and objects by size only. dump() recurses once per nesting level, so a value nested
// thousands deep (a few KB of '[') would overflow the stack while the message is being made.
std::string shown(const json& value) {
  if (value.is_array()) return "an array of " + std::to_string(value.size()) + (value.size() == 1 ? " item" : " items");
  if (value.is_object()) return "an object with " + std::to_string(value.size()) + (value.size() == 1 ? " key" : " keys");
  constexpr std::size_t kMaxShown = 60;
  std::string text = value.dump();
  if (text.size() <= kMaxShown) return text;
  std::size_t cut = kMaxShown;
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;  // not inside a UTF-8 sequence
  return text.substr(0, cut) + "...";
}

using json_checks::joined;
using json_checks::reject_unknown_keys;

// "4.0", "12.5", "0.333333": seconds as a user would write them, always with a decimal point.
double finite_number(const json& value, const std::string& key, const std::string& where) {
  if (!value.is_number() || !std::isfinite(value.get<double>()))
    fail(where, "'" + key + "' must be a finite number, got " + shown(value));
  return value.get<double>();
}

std::uint64_t seed_value(const json& value, const std::string& where) {
  // Parsed JSON keeps non-negative integers as unsigned, but a json built in code (or from Python) may
  // hold them as signed: accept both, refuse 7.0 and -1.
  if (!value.is_number_integer() || (!value.is_number_unsigned() && value.get<std::int64_t>() < 0) ||
      (value.is_number_unsigned() && value.get<std::uint64_t>() > kMaxSeed))
    fail(where, "'seed' must be an integer in [0, 2^63), got " + shown(value));
  return value.get<std::uint64_t>();
}

// [start, end) in seconds from either "start"/"end" or "start_frame"/"end_frame".
void read_times(const json& entry, double fps, TimelineSegment& segment, const std::string& where) {
  const bool seconds = entry.contains("start") || entry.contains("end");
  const bool frames = entry.contains("start_frame") || entry.contains("end_frame");
  if (seconds && frames)
    fail(where, "give 'start'/'end' (seconds) or 'start_frame'/'end_frame' (scene frames), not both");
  if (frames) {
    for (const char* key : {"start_frame", "end_frame"}) {
      if (!entry.contains(key)) fail(where, std::string("missing key '") + key + "'");
      const json& value = entry[key];
      if (!value.is_number_integer()) fail(where, std::string("'") + key + "' must be an integer, got " + shown(value));
    }
    segment.start = static_cast<double>(entry["start_frame"].get<std::int64_t>()) / fps;
    segment.end = static_cast<double>(entry["end_frame"].get<std::int64_t>()) / fps;
  } else {
    for (const char* key : {"start", "end"})
      if (!entry.contains(key)) fail(where, std::string("missing key '") + key + "'");
    segment.start = finite_number(entry["start"], "start", where);
    segment.end = finite_number(entry["end"], "end", where);
  }
  const std::string span = "[" + seconds_label(segment.start) + ", " + seconds_label(segment.end) + ")";
  if (segment.start < 0) fail(where, "starts before 0 s " + span);
  if (!(segment.end > segment.start)) fail(where, "must end after it starts " + span);
  if (segment.end > kMaxTimelineSeconds)
    fail(where, "ends at " + seconds_label(segment.end) + " s, beyond the " + seconds_label(kMaxTimelineSeconds) +
                    " s a timeline may last");
}

// "arrive": [x, z], "arrive_in": "segment" | "talk", "arrive_facing": degrees.
std::optional<ArrivalTarget> read_arrival(const json& entry, const std::string& where) {
  if (!entry.contains("arrive")) {
    for (const char* key : {"arrive_in", "arrive_facing"})
      if (entry.contains(key)) fail(where, "'" + std::string(key) + "' given without 'arrive'");
    return std::nullopt;
  }
  const json& to = entry["arrive"];
  if (!to.is_array() || to.size() != 2 || !to[0].is_number() || !to[1].is_number())
    fail(where, "'arrive' must be [x, z] in metres, got " + shown(to));
  ArrivalTarget target;
  target.x = finite_number(to[0], "arrive", where);
  target.z = finite_number(to[1], "arrive", where);
  if (std::hypot(target.x, target.z) > kMaxArrivalMetres)
    fail(where, "'arrive' is " + format_number(std::hypot(target.x, target.z)) + " m away; at most " +
                    format_number(kMaxArrivalMetres) + " m (the values are metres)");
  if (entry.contains("arrive_in")) {
    const json& frame = entry["arrive_in"];
    if (!frame.is_string() || (frame.get<std::string>() != "segment" && frame.get<std::string>() != "talk"))
      fail(where, "'arrive_in' must be \"segment\" or \"talk\", got " + shown(frame));
    target.in_talk_frame = frame.get<std::string>() == "talk";
  }
  if (entry.contains("arrive_facing")) {
    const double degrees = finite_number(entry["arrive_facing"], "arrive_facing", where);
    if (std::abs(degrees) > 720) fail(where, "'arrive_facing' must be in [-720, 720] degrees, got " + shown(entry["arrive_facing"]));
    target.facing_degrees = degrees;
  }
  return target;
}

TimelineSegment read_segment(const json& entry, int index, double fps, const std::string& base_dir,
                             const std::string& source) {
  const std::string where = source + ": " + segment_label(index);
  if (!entry.is_object()) fail(where, "expected a JSON object, got " + shown(entry));
  reject_unknown_keys(entry, kSegmentKeys, where);
  TimelineSegment segment;
  segment.index = index;
  read_times(entry, fps, segment, where);
  if (entry.contains("text")) {
    if (!entry["text"].is_string()) fail(where, "'text' must be a string, got " + shown(entry["text"]));
    segment.text = entry["text"].get<std::string>();
  }
  if (entry.contains("audio")) {
    if (!entry["audio"].is_string()) fail(where, "'audio' must be a string (a file path), got " + shown(entry["audio"]));
    const std::string given = entry["audio"].get<std::string>();
    if (!given.empty()) {
      fs::path path(given);
      if (path.is_relative()) path = fs::path(base_dir) / path;
      std::error_code ignored;
      path = fs::absolute(path, ignored).lexically_normal();
      if (fs::is_directory(path, ignored))
        fail(where, "audio file \"" + given + "\" is a folder, not an audio file (" + path.string() + ")");
      if (!fs::is_regular_file(path, ignored))
        throw FileError(where + ": audio file \"" + given + "\" not found (looked for " + path.string() + ")",
                        FileError::Kind::not_found);
      segment.audio = path.string();
    }
  }
  if (entry.contains("audio_offset")) {
    // An offset without audio is most likely an audio path that went missing in an edit.
    if (!segment.has_audio()) fail(where, "'audio_offset' given without 'audio'");
    segment.audio_offset = finite_number(entry["audio_offset"], "audio_offset", where);
    if (segment.audio_offset < 0) fail(where, "'audio_offset' must be >= 0 s, got " + shown(entry["audio_offset"]));
  }
  if (entry.contains("gamma")) {
    const json& gamma = entry["gamma"];
    if (!gamma.is_number() || !std::isfinite(gamma.get<double>()) || gamma.get<double>() < kGammaMin ||
        gamma.get<double>() > kGammaMax)
      fail(where, "'gamma' must be a number in [" + format_number(kGammaMin) + ", " + format_number(kGammaMax) +
                      "], got " + shown(gamma));
    segment.gamma = gamma.get<double>();
  }
  if (entry.contains("seed")) segment.seed = seed_value(entry["seed"], where);
  segment.arrive = read_arrival(entry, where);
  return segment;
}

// The joint names keys are read and written with (the bundled file, read once).
const Skeleton& smplx_skeleton() {
  static const Skeleton skeleton = Skeleton::smplx_neutral();
  return skeleton;
}

std::string key_label(int index) { return "key " + std::to_string(index + 1); }

double key_time(const json& entry, double fps, const std::string& where) {
  if (entry.contains("time") == entry.contains("frame")) fail(where, "give 'time' (seconds) or 'frame' (scene frames), one of them");
  if (entry.contains("time")) {
    const double t = finite_number(entry["time"], "time", where);
    if (t < 0) fail(where, "'time' must be >= 0 s, got " + shown(entry["time"]));
    return t;
  }
  const json& frame = entry["frame"];
  if (!frame.is_number_integer() || frame.get<long long>() < 0) fail(where, "'frame' must be an integer >= 0, got " + shown(frame));
  return double(frame.get<long long>()) / fps;
}

Quat unit_quaternion(const json& value, const std::string& joint, const std::string& where) {
  if (!value.is_array() || value.size() != 4 || !std::all_of(value.begin(), value.end(), [](const json& v) { return v.is_number(); }))
    fail(where, "rotation of '" + joint + "' must be [w, x, y, z], got " + shown(value));
  const Quat q(value[0].get<double>(), value[1].get<double>(), value[2].get<double>(), value[3].get<double>());
  if (!std::isfinite(q.norm()) || std::abs(q.norm() - 1) > kUnitTolerance)
    fail(where, "rotation of '" + joint + "' must be a unit quaternion [w, x, y, z], its length is " + format_number(q.norm()));
  return q.normalized();
}

PoseKey read_key(const json& entry, int index, double fps, const std::string& source) {
  const std::string where = source + ": " + key_label(index);
  if (!entry.is_object()) fail(where, "expected a JSON object, got " + shown(entry));
  reject_unknown_keys(entry, kPoseKeyKeys, where);
  PoseKey key;
  key.index = index;
  key.seconds = key_time(entry, fps, where);
  const Skeleton& skeleton = smplx_skeleton();
  if (entry.contains("rotations")) {
    const json& rotations = entry["rotations"];
    if (!rotations.is_object()) fail(where, "'rotations' must be an object {\"joint\": [w, x, y, z]}, got " + shown(rotations));
    std::vector<std::pair<int, Quat>> keyed;
    for (const auto& [name, value] : rotations.items()) {
      const auto it = std::find(skeleton.names.begin(), skeleton.names.end(), name);
      if (it == skeleton.names.end()) fail(where, "unknown SMPL-X joint '" + name + "' (known: pelvis, left_hip, … right_wrist, …)");
      keyed.emplace_back(int(it - skeleton.names.begin()), unit_quaternion(value, name, where));
    }
    std::sort(keyed.begin(), keyed.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (const auto& [joint, q] : keyed) key.joints.push_back(joint), key.rotations.push_back(q);
  }
  if (entry.contains("translation")) {
    const json& t = entry["translation"];
    if (!t.is_array() || t.size() != 3 || !std::all_of(t.begin(), t.end(), [](const json& v) { return v.is_number(); }))
      fail(where, "'translation' must be [x, y, z] in metres, got " + shown(t));
    key.translation = Vec3(t[0].get<double>(), t[1].get<double>(), t[2].get<double>());
    if (!key.translation->allFinite() || key.translation->norm() > kMaxArrivalMetres)
      fail(where, "'translation' must be finite and within " + format_number(kMaxArrivalMetres) + " m");
  }
  if (entry.contains("ease")) {
    key.ease = finite_number(entry["ease"], "ease", where);
    if (key.ease < kMinEase || key.ease > kMaxEase)
      fail(where, "'ease' must be in [" + format_number(kMinEase) + ", " + format_number(kMaxEase) + "] s, got " + shown(entry["ease"]));
  }
  if (key.joints.empty() && !key.translation) fail(where, "keys nothing: give 'rotations', 'translation' or both");
  if (!key.joints.empty() && key.joints.front() == 0 && !key.translation)
    fail(where, "a keyed 'pelvis' rotation needs the 'translation' too (key the pelvis's location with its rotation)");
  return key;
}

std::vector<PoseKey> read_keys(const json& keys, const Timeline& timeline) {
  if (!keys.is_array()) fail(timeline.source, "'keys' must be an array, got " + shown(keys));
  std::vector<PoseKey> out;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    out.push_back(read_key(keys[i], int(i), timeline.fps, timeline.source));
    if (out.back().seconds >= timeline.duration())
      fail(timeline.source + ": " + key_label(int(i)), "at " + seconds_label(out.back().seconds) + " s, at or after the talk's end (" +
                                                          seconds_label(timeline.duration()) + " s)");
  }
  std::stable_sort(out.begin(), out.end(), [](const PoseKey& a, const PoseKey& b) { return a.seconds < b.seconds; });
  for (std::size_t i = 1; i < out.size(); ++i)
    if (out[i].seconds - out[i - 1].seconds < 1.0 / 20 - 1e-9)  // keys one model frame apart are fine
      fail(timeline.source + ": " + key_label(out[i].index), "at " + seconds_label(out[i].seconds) + " s is within one model frame (0.05 s) of " +
                                                                key_label(out[i - 1].index) + ": merge them");
  return out;
}

}  // namespace

double Timeline::duration() const {
  double end = 0;
  for (const auto& segment : segments) end = std::max(end, segment.end);
  return end;
}

int Timeline::output_frames() const { return static_cast<int>(std::llround(duration() * fps)); }

int Timeline::segment_at(double seconds) const {
  for (std::size_t i = 0; i < segments.size(); ++i)
    if (seconds >= segments[i].start && seconds < segments[i].end) return static_cast<int>(i);
  return -1;
}

Timeline parse_timeline(const json& j, const std::string& base_dir, const std::string& source) {
  if (!j.is_object()) fail(source, "a timeline must be a JSON object {\"fps\": ..., \"segments\": [...]}");
  reject_unknown_keys(j, kTopKeys, source);
  Timeline timeline;
  timeline.source = source;
  if (j.contains("fps")) {
    const json& fps = j["fps"];
    if (!fps.is_number() || !std::isfinite(fps.get<double>()) || fps.get<double>() < kMinFps ||
        fps.get<double>() > kMaxFps)
      fail(source, "'fps' must be a number in [1, 1000], got " + shown(fps));
    timeline.fps = fps.get<double>();
  }
  if (j.contains("seed")) timeline.seed = seed_value(j["seed"], source);
  if (!j.contains("segments")) fail(source, "missing key 'segments'");
  const json& segments = j["segments"];
  if (!segments.is_array()) fail(source, "'segments' must be an array, got " + shown(segments));
  if (segments.empty()) fail(source, "'segments' is empty (a timeline needs at least one segment)");
  for (std::size_t i = 0; i < segments.size(); ++i)
    timeline.segments.push_back(read_segment(segments[i], static_cast<int>(i), timeline.fps, base_dir, source));

  std::stable_sort(timeline.segments.begin(), timeline.segments.end(),
                   [](const TimelineSegment& a, const TimelineSegment& b) { return a.start < b.start; });
  for (std::size_t i = 1; i < timeline.segments.size(); ++i) {
    const TimelineSegment& before = timeline.segments[i - 1];
    const TimelineSegment& after = timeline.segments[i];
    if (after.start < before.end)
      fail(source + ": " + segment_label(after.index),
           "[" + seconds_label(after.start) + ", " + seconds_label(after.end) + ") overlaps " +
               segment_label(before.index) + " [" + seconds_label(before.start) + ", " + seconds_label(before.end) +
               ")");
  }
  if (j.contains("keys")) timeline.keys = read_keys(j["keys"], timeline);
  return timeline;
}

Timeline parse_timeline_text(const std::string& text, const std::string& base_dir, const std::string& source) {
  std::istringstream in(text);
  return parse_timeline(json_checks::parse_without_duplicate_keys(in, source), base_dir, source);
}

Timeline load_timeline(const std::string& path) {
  require_readable_file(path, "timeline file");
  std::ifstream in(path);
  if (!in) fail(path, "cannot open the timeline file (" + os_error_text(errno) + ")");
  std::ostringstream text;
  text << in.rdbuf();  // an empty file leaves "", which the JSON parser refuses with the path
  std::string base_dir = fs::path(path).parent_path().string();
  if (base_dir.empty()) base_dir = ".";
  return parse_timeline_text(text.str(), base_dir, path);
}

json timeline_to_json(const Timeline& t) {
  std::vector<const TimelineSegment*> ordered;
  for (const auto& segment : t.segments) ordered.push_back(&segment);
  std::stable_sort(ordered.begin(), ordered.end(),
                   [](const TimelineSegment* a, const TimelineSegment* b) { return a->index < b->index; });
  json segments = json::array();
  for (const TimelineSegment* segment : ordered) {
    json entry = {{"start", segment->start}, {"end", segment->end}};
    if (segment->has_text()) entry["text"] = segment->text;
    if (segment->has_audio()) {
      entry["audio"] = segment->audio;
      entry["audio_offset"] = segment->audio_offset;
    }
    entry["gamma"] = segment->gamma;
    if (segment->seed) entry["seed"] = *segment->seed;
    if (segment->arrive) {
      entry["arrive"] = {segment->arrive->x, segment->arrive->z};
      entry["arrive_in"] = segment->arrive->in_talk_frame ? "talk" : "segment";
      if (segment->arrive->facing_degrees) entry["arrive_facing"] = *segment->arrive->facing_degrees;
    }
    segments.push_back(std::move(entry));
  }
  json out = {{"fps", t.fps}, {"seed", t.seed}, {"segments", std::move(segments)}};
  if (t.keys.empty()) return out;
  std::vector<const PoseKey*> keys;
  for (const auto& key : t.keys) keys.push_back(&key);
  std::stable_sort(keys.begin(), keys.end(), [](const PoseKey* a, const PoseKey* b) { return a->index < b->index; });
  const Skeleton& skeleton = smplx_skeleton();
  out["keys"] = json::array();
  for (const PoseKey* key : keys) {
    json entry = {{"time", key->seconds}, {"ease", key->ease}};
    if (!key->joints.empty()) {
      json rotations = json::object();
      for (std::size_t i = 0; i < key->joints.size(); ++i) {
        const Quat& q = key->rotations[i];
        rotations[skeleton.names[size_t(key->joints[i])]] = {q.w(), q.x(), q.y(), q.z()};
      }
      entry["rotations"] = std::move(rotations);
    }
    if (key->translation) entry["translation"] = {key->translation->x(), key->translation->y(), key->translation->z()};
    out["keys"].push_back(std::move(entry));
  }
  return out;
}

}  // namespace ft
