// SmartBody .sk skeletons and .skm motions → ft::BvhFile with the prerots baked in (smartbody.h).
#include "freetalker/io/smartbody.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

#include "freetalker/base/error.h"
#include "freetalker/motion/rotations.h"
#include "io/baked_bvh.h"

namespace ft {
namespace fs = std::filesystem;

namespace {

constexpr double kDegrees = 3.14159265358979323846 / 180.0;
// Real skeletons nest a few dozen joints deep; the reader recurses once per level, so a limit keeps a
// hostile file from overflowing the call stack (the BVH reader uses the same one).
constexpr int kMaxNestingDepth = 1000;

bool parse_channel(const std::string& word, SkChannel& channel) {
  for (SkChannel c : {SkChannel::XPos, SkChannel::YPos, SkChannel::ZPos, SkChannel::Quat})
    if (word == sk_channel_name(c)) return channel = c, true;
  return false;
}

bool parse_number(const std::string& word, double& value) {
  if (word.empty()) return false;
  char* end = nullptr;
  errno = 0;
  value = std::strtod(word.c_str(), &end);
  return end == word.c_str() + word.size() && errno != ERANGE && std::isfinite(value);
}

// The .sk text as words with their line numbers; '#' starts a comment, braces are words of their own.
struct Word {
  std::string text;
  int line;
};

std::vector<Word> sk_words(const std::string& text) {
  std::vector<Word> words;
  std::istringstream lines(text);
  std::string line;
  for (int number = 1; std::getline(lines, line); ++number) {
    line = line.substr(0, line.find('#'));
    std::string spaced;
    for (char c : line) spaced += (c == '{' || c == '}') ? std::string(" ") + c + " " : std::string(1, c);
    std::istringstream in(spaced);
    for (std::string w; in >> w;) words.push_back({w, number});
  }
  return words;
}

class SkParser {
 public:
  SkParser(std::vector<Word> words, const std::string& name) : words_(std::move(words)), name_(name) {}

  SmartBodySkeleton parse() {
    SmartBodySkeleton skeleton;
    skeleton.name = fs::path(name_).stem().string();
    while (pos_ < words_.size()) {
      const Word& w = words_[pos_++];
      if (w.text == "set_name") skeleton.name = word_after(w, "a name");
      else if (w.text == "skeleton" || w.text == "end") continue;
      else if (w.text == "root" && skeleton.joints.empty()) joint_block(skeleton, -1, 1);
      else fail(w, "'" + w.text + "' is not a .sk keyword this reader knows (set_name, skeleton, root, end)");
    }
    if (skeleton.joints.empty()) throw Error(name_ + ": no 'root' joint (not a SmartBody .sk skeleton?)");
    return skeleton;
  }

 private:
  [[noreturn]] void fail(const Word& at, const std::string& why) const {
    throw Error(name_ + ":" + std::to_string(at.line) + ": " + why);
  }
  const std::string& word_after(const Word& keyword, const std::string& what) {
    if (pos_ >= words_.size()) fail(keyword, "'" + keyword.text + "' needs " + what);
    return words_[pos_++].text;
  }
  double number_after(const Word& keyword) {
    const std::string& word = word_after(keyword, "a number");
    double value = 0;
    if (!parse_number(word, value)) fail(words_[pos_ - 1], "'" + keyword.text + "': expected a number, got '" + word + "'");
    return value;
  }
  Vec3 vec3_after(const Word& keyword) {
    Vec3 v;
    for (int k = 0; k < 3; ++k) v[k] = number_after(keyword);
    return v;
  }

  // `root|joint NAME { offset ... prerot ... channel ... joint ... }`; the keyword is already read.
  // `depth` counts the open blocks, this one included.
  void joint_block(SmartBodySkeleton& skeleton, int parent, int depth) {
    const Word& keyword = words_[pos_ - 1];
    if (depth > kMaxNestingDepth) fail(keyword, "joints nested deeper than " + std::to_string(kMaxNestingDepth));
    SmartBodyJoint joint;
    joint.name = word_after(keyword, "a joint name");
    joint.parent = parent;
    if (!names_.insert(joint.name).second) fail(keyword, "joint '" + joint.name + "' is defined twice");
    if (word_after(keyword, "'{'") != "{") fail(words_[pos_ - 1], "expected '{' after joint '" + joint.name + "'");
    const int index = static_cast<int>(skeleton.joints.size());
    skeleton.joints.push_back(joint);
    for (;;) {
      if (pos_ >= words_.size()) fail(keyword, "joint '" + joint.name + "' is never closed with '}'");
      const Word& w = words_[pos_++];
      SmartBodyJoint& self = skeleton.joints[index];
      if (w.text == "}") return;
      if (w.text == "offset") self.offset = vec3_after(w);
      else if (w.text == "prerot") self.prerot = prerot(w);
      else if (w.text == "channel") channel(w, self);
      else if (w.text == "joint") joint_block(skeleton, index, depth + 1);
      else fail(w, "'" + w.text + "' in joint '" + self.name + "' is not a keyword this reader knows (offset, prerot, channel, joint)");
    }
  }

  // `prerot axis x y z ang DEGREES`: a zero axis means no rotation.
  Quat prerot(const Word& keyword) {
    if (word_after(keyword, "'axis'") != "axis") fail(keyword, "prerot: expected 'axis x y z ang degrees'");
    const Vec3 axis = vec3_after(keyword);
    if (word_after(keyword, "'ang'") != "ang") fail(keyword, "prerot: expected 'ang' after the axis");
    const double degrees = number_after(keyword);
    if (axis.norm() < 1e-12) return Quat::Identity();
    return Quat(Eigen::AngleAxisd(degrees * kDegrees, axis.normalized()));
  }

  // `channel TYPE [value] [free | lim lo hi]`: the rest of the line after the type is its value and
  // limits; only the value is kept (limits do not change recorded motion).
  void channel(const Word& keyword, SmartBodyJoint& joint) {
    const std::string& type = word_after(keyword, "a channel type");
    SkChannel c;
    if (!parse_channel(type, c)) fail(keyword, "channel type '" + type + "' is not supported (XPos, YPos, ZPos, Quat)");
    double initial = 0;
    if (pos_ < words_.size() && words_[pos_].line == keyword.line && parse_number(words_[pos_].text, initial)) ++pos_;
    while (pos_ < words_.size() && words_[pos_].line == keyword.line && words_[pos_].text != "}") ++pos_;
    joint.channels.push_back(c);
    joint.initial.push_back(c == SkChannel::Quat ? 0.0 : initial);
  }

  std::vector<Word> words_;
  const std::string& name_;
  std::size_t pos_ = 0;
  std::unordered_set<std::string> names_;  // joints so far (a linear search each would be quadratic)
};

std::vector<std::string> line_words(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

}  // namespace

const char* sk_channel_name(SkChannel channel) {
  static const char* const names[] = {"XPos", "YPos", "ZPos", "Quat"};
  return names[static_cast<int>(channel)];
}

int SmartBodySkeleton::index_of(const std::string& joint) const {
  for (int j = 0; j < static_cast<int>(joints.size()); ++j)
    if (joints[j].name == joint) return j;
  return -1;
}

SmartBodySkeleton parse_smartbody_skeleton(const std::string& text, const std::string& name) {
  return SkParser(sk_words(text), name).parse();
}

SmartBodySkeleton smartbody_skeleton_from_bvh(const BvhFile& bvh, const std::string& name) {
  bvh.validate();
  SmartBodySkeleton skeleton;
  skeleton.name = name;
  for (const BvhJoint& b : bvh.joints) {
    SmartBodyJoint joint;
    joint.name = b.name;
    joint.parent = b.parent;
    joint.offset = b.offset;
    joint.has_end_site = b.has_end_site;
    joint.end_site = b.end_site;
    bool position = false, rotation = false;
    for (BvhChannel c : b.channels) (is_rotation_channel(c) ? rotation : position) = true;
    if (position) joint.channels = {SkChannel::XPos, SkChannel::YPos, SkChannel::ZPos};
    if (rotation) joint.channels.push_back(SkChannel::Quat);
    joint.initial.assign(joint.channels.size(), 0.0);
    skeleton.joints.push_back(std::move(joint));
  }
  return skeleton;
}

SmartBodySkeleton read_smartbody_skeleton(const std::string& path) {
  if (fs::path(path).extension() == ".bvh") return smartbody_skeleton_from_bvh(read_bvh(path), fs::path(path).stem().string());
  return parse_smartbody_skeleton(read_motion_text(path, "SmartBody skeleton"), path);
}

SmartBodyMotion read_smartbody_motion(const std::string& path) {
  return parse_smartbody_motion(read_motion_text(path, "SmartBody motion"), path);
}

namespace {

// The .skm text line by line, blank lines and '#' comments skipped; `where()` labels errors.
class SkmLines {
 public:
  SkmLines(const std::string& text, const std::string& name) : in_(text), name_(name) {}
  bool next(std::vector<std::string>& words) {
    while (std::getline(in_, line_)) {
      ++number_;
      words = line_words(line_);
      if (!words.empty() && words[0][0] != '#') return true;
    }
    words.clear();
    return false;
  }
  const std::string& line() const { return line_; }
  std::string where() const { return name_ + ":" + std::to_string(number_) + ": "; }
  const std::string& name() const { return name_; }

 private:
  std::istringstream in_;
  const std::string& name_;
  std::string line_;
  int number_ = 0;
};

bool parse_count(const std::string& word, double limit, int& count) {
  double value = 0;
  if (!parse_number(word, value) || value < 0 || value != std::floor(value) || value > limit) return false;
  count = static_cast<int>(value);
  return true;
}

// `SkMotion`, `name "..."`, `channels N` and the N `JOINT TYPE` lines; returns the value columns.
int skm_header(SkmLines& in, SmartBodyMotion& motion) {
  std::vector<std::string> w;
  if (!in.next(w) || w[0] != "SkMotion")
    throw Error(in.where() + "not a SmartBody motion (expected 'SkMotion' first" + (w.empty() ? ")" : ", got '" + w[0] + "')"));
  while (in.next(w)) {
    if (w[0] == "name") {
      std::string text = in.line().substr(in.line().find("name") + 4);
      text.erase(0, text.find_first_not_of(" \t\""));
      text.erase(text.find_last_not_of(" \t\r\"") + 1);
      motion.name = text;
      continue;
    }
    int count = 0;
    if (w[0] != "channels")
      throw Error(in.where() + "'" + w[0] + "' before the channel list is not a keyword this reader knows (name, channels)");
    if (w.size() != 2 || !parse_count(w[1], 1e6, count) || count == 0) throw Error(in.where() + "'channels' needs a positive channel count");
    int columns = 0;
    for (int k = 0; k < count; ++k) {
      if (!in.next(w)) throw Error(in.name() + ": ends inside the channel list (" + std::to_string(k) + " of " + std::to_string(count) + ")");
      SmartBodyMotion::Channel channel;
      if (w.size() != 2 || !parse_channel(w[1], channel.type))
        throw Error(in.where() + "expected 'JOINT TYPE' with TYPE XPos, YPos, ZPos or Quat, got '" + in.line() + "'");
      channel.joint = w[0];
      channel.column = columns;
      columns += channel.type == SkChannel::Quat ? 3 : 1;
      motion.channels.push_back(channel);
    }
    return columns;
  }
  throw Error(in.name() + ": no 'channels' list (not a SmartBody motion?)");
}

// `frames N`, then N frames `kt TIME fr v1 v2 ...` (a frame's values may run over several lines).
// Returns the words of the first line after the frames (empty at the end of the file).
std::vector<std::string> skm_frames(SkmLines& in, int columns, SmartBodyMotion& motion) {
  std::vector<std::string> w;
  int T = 0;
  if (!in.next(w) || w.size() != 2 || w[0] != "frames" || !parse_count(w[1], 1e7, T))
    throw Error(in.where() + "expected 'frames N' after the channel list");
  // Collected as read and shaped at the end: allocating T × columns up front would let a two-line
  // header ("channels 1000000", "frames 10000000") ask for terabytes.
  std::vector<double> values;
  in.next(w);
  for (int t = 0; t < T; ++t) {
    const std::string frame = "frame " + std::to_string(t) + " of " + std::to_string(T);
    double time = 0;
    if (w.size() < 3 || w[0] != "kt" || w[2] != "fr") throw Error(in.where() + "expected " + frame + " as 'kt TIME fr VALUES'");
    if (!parse_number(w[1], time) || (t > 0 && time <= motion.times.back()))
      throw Error(in.where() + frame + ": kt '" + w[1] + "' is not a time after the previous frame's");
    motion.times.push_back(time);
    std::size_t next = 3;
    for (int c = 0; c < columns; ++c, ++next) {
      if (next >= w.size() && in.next(w)) next = 0;
      double value = 0;
      if (next >= w.size() || w[next] == "kt" || !parse_number(w[next], value))
        throw Error(in.where() + frame + " has " + std::to_string(c) + " numbers, the channel list needs " + std::to_string(columns) +
                    " (3 per Quat as an axis·angle vector, 1 per position)");
      values.push_back(value);
    }
    if (next < w.size()) throw Error(in.where() + frame + " has more numbers than the " + std::to_string(columns) + " its channels need");
    in.next(w);
  }
  if (!w.empty() && w[0] == "kt") throw Error(in.where() + "more frames than 'frames " + std::to_string(T) + "' says");
  motion.values = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(values.data(), T, columns);
  return w;
}

}  // namespace

SmartBodyMotion parse_smartbody_motion(const std::string& text, const std::string& name) {
  SmartBodyMotion motion;
  SkmLines in(text, name);
  const int columns = skm_header(in, motion);
  if (motion.name.empty()) motion.name = fs::path(name).stem().string();
  std::vector<std::string> w = skm_frames(in, columns, motion);
  // Whatever follows: "ready time: 0.43", "noise_joints: \"l_shoulder\"", ... kept as key → value.
  for (; !w.empty(); in.next(w)) {
    if (w[0] == "kt") throw Error(in.where() + "more frames than the 'frames' line says");
    const std::string& line = in.line();
    const auto colon = line.find(':');
    const auto cut = colon == std::string::npos ? line.find(w[0]) + w[0].size() : colon;
    std::string key = line.substr(0, cut), value = line.substr(colon == std::string::npos ? cut : cut + 1);
    for (std::string* s : {&key, &value}) s->erase(0, s->find_first_not_of(" \t")), s->erase(s->find_last_not_of(" \t\r") + 1);
    motion.metadata.emplace_back(key, value);
  }
  return motion;
}

double SmartBodyMotion::fps() const {
  if (times.size() < 2) return 30.0;
  const double fps = static_cast<double>(times.size() - 1) / (times.back() - times.front());
  return std::abs(fps - std::round(fps)) < 1e-3 * fps ? std::round(fps) : fps;
}

BvhFile smartbody_bvh(const SmartBodySkeleton& skeleton, const SmartBodyMotion& motion, std::vector<std::string>* ignored) {
  const int J = static_cast<int>(skeleton.joints.size()), T = static_cast<int>(motion.times.size());
  if (J == 0) throw Error("SmartBody skeleton '" + skeleton.name + "' has no joints");
  // Each joint's channel columns in the motion (−1: not animated), unknown joints set aside.
  std::vector<int> quat(J, -1);
  std::vector<std::array<int, 3>> pos(J, {-1, -1, -1});
  std::unordered_map<std::string, int> index;  // first joint of each name, as index_of
  for (int j = 0; j < J; ++j) index.emplace(skeleton.joints[j].name, j);
  std::unordered_set<std::string> listed;  // what *ignored holds, including names from before this call
  if (ignored) listed.insert(ignored->begin(), ignored->end());
  for (const auto& c : motion.channels) {
    const auto found = index.find(c.joint);
    const int j = found == index.end() ? -1 : found->second;
    if (j < 0) {
      if (ignored && listed.insert(c.joint).second) ignored->push_back(c.joint);
      continue;
    }
    if (c.type == SkChannel::Quat) quat[j] = c.column;
    else pos[j][static_cast<int>(c.type)] = c.column;
  }

  // Rest frames C_j = C_parent · prerot_j; BVH offsets and end sites turned into the parent's rest frame.
  BakedBvh out;
  std::vector<Quat> rest(J);
  for (int j = 0; j < J; ++j) {
    const SmartBodyJoint& joint = skeleton.joints[j];
    const Quat parent_rest = joint.parent < 0 ? Quat::Identity() : rest[joint.parent];
    rest[j] = (parent_rest * joint.prerot).normalized();
    bool has_position = joint.parent < 0 || pos[j][0] >= 0 || pos[j][1] >= 0 || pos[j][2] >= 0;
    bool has_rotation = quat[j] >= 0;
    for (SkChannel c : joint.channels) (c == SkChannel::Quat ? has_rotation : has_position) = true;
    out.add_joint(joint.name, joint.parent, parent_rest * joint.offset, has_position, has_rotation);
    if (joint.has_end_site) out.set_end_site(j, rest[j] * joint.end_site);
  }

  // Per frame: translation C_parent · (offset + pos), rotation C_j · q · C_j⁻¹.
  out.allocate(T, 1.0 / motion.fps());
  for (int j = 0; j < J; ++j) {
    const SmartBodyJoint& joint = skeleton.joints[j];
    const Quat parent_rest = joint.parent < 0 ? Quat::Identity() : rest[joint.parent];
    Vec3 initial = Vec3::Zero();
    for (std::size_t k = 0; k < joint.channels.size(); ++k)
      if (joint.channels[k] != SkChannel::Quat) initial[static_cast<int>(joint.channels[k])] = joint.initial[k];
    for (int t = 0; t < T; ++t) {
      if (out.has_position(j)) {
        Vec3 p = initial;
        for (int axis = 0; axis < 3; ++axis)
          if (pos[j][axis] >= 0) p[axis] = motion.values(t, pos[j][axis]);
        out.set_position(t, j, parent_rest * (joint.offset + p));
      }
      if (out.has_rotation(j)) {
        const Quat q = quat[j] < 0 ? Quat::Identity() : quat_from_axis_angle(motion.values.block<1, 3>(t, quat[j]).transpose());
        out.set_rotation(t, j, rest[j] * q * rest[j].conjugate());
      }
    }
  }
  return out.finish();
}

}  // namespace ft
