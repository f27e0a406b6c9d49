// BVH reader, joint accessors and forward kinematics. The writer lives in bvh_writer.cc.
//
// The parser is iterative (an explicit stack of open joints) so hostile nesting cannot overflow the
// call stack, and it bounds the frame count by the bytes that remain before allocating the motion.
#include "freetalker/io/bvh.h"

#include <algorithm>
#include <charconv>
#include <climits>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string_view>

#include "freetalker/base/error.h"
#include "freetalker/base/file_checks.h"

namespace ft {
namespace {

constexpr int kMaxNestingDepth = 1000;
constexpr double kDegreesToRadians = 3.14159265358979323846 / 180.0;

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }
bool is_line_end(char c) { return c == '\n' || c == '\r'; }

// Keywords are matched case-insensitively, as Blender's importer does.
bool same_word(std::string_view word, std::string_view keyword) {
  const auto lower = [](char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c; };
  return word.size() == keyword.size() &&
         std::equal(word.begin(), word.end(), keyword.begin(), [&](char a, char b) { return lower(a) == lower(b); });
}

// Hostile inputs can hold megabyte-long "words"; messages quote only their start.
std::string quoted(std::string_view word) {
  if (word.empty()) return "end of file";
  constexpr size_t kMaxQuoted = 40;
  std::string out = "'" + std::string(word.substr(0, kMaxQuoted));
  if (word.size() > kMaxQuoted) out += "...";
  return out + "'";
}

class BvhLexer {
 public:
  BvhLexer(const std::string& text, const std::string& label) : text_(text), label_(label) {
    if (text_.compare(0, 3, "\xEF\xBB\xBF") == 0) pos_ = 3;  // UTF-8 byte-order mark
  }

  [[noreturn]] void fail(const std::string& message) const {
    throw Error(label_ + ":" + std::to_string(word_line_) + ": " + message);
  }

  // The next whitespace-separated word; empty at the end of the text.
  std::string_view next_word() {
    skip_space();
    word_line_ = line_;
    const size_t start = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    return std::string_view(text_).substr(start, pos_ - start);
  }

  // The rest of the current line without surrounding blanks (joint names may contain spaces).
  std::string_view rest_of_line() {
    while (pos_ < text_.size() && !is_line_end(text_[pos_]) && is_space(text_[pos_])) ++pos_;
    const size_t start = pos_;
    while (pos_ < text_.size() && !is_line_end(text_[pos_])) ++pos_;
    size_t end = pos_;
    while (end > start && is_space(text_[end - 1])) --end;
    return std::string_view(text_).substr(start, end - start);
  }

  // Moves past the next line end; false at the end of the text. Sets `line` to the line's content.
  bool next_line(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    word_line_ = line_;
    const size_t start = pos_;
    while (pos_ < text_.size() && !is_line_end(text_[pos_])) ++pos_;
    line = std::string_view(text_).substr(start, pos_ - start);
    consume_line_end();
    return true;
  }

  double number(const char* what) {
    const std::string_view word = next_word();
    double value = 0.0;
    const std::string problem = parse_number(word, value);
    if (!problem.empty()) fail(problem + " for " + what);
    return value;
  }

  long long integer(const char* what) {
    const std::string_view word = next_word();
    long long value = 0;
    const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), value);
    if (word.empty() || ec != std::errc() || end != word.data() + word.size())
      fail("expected a whole number for " + std::string(what) + ", found " + quoted(word));
    return value;
  }

  // Empty when `word` is a finite number, else what is wrong with it.
  static std::string parse_number(std::string_view word, double& value) {
    std::string_view digits = word;
    if (digits.size() > 1 && digits[0] == '+' && digits[1] != '-') digits.remove_prefix(1);
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (digits.empty() || end != digits.data() + digits.size() ||
        (ec != std::errc() && ec != std::errc::result_out_of_range))
      return "bad number " + quoted(word);
    if (ec == std::errc::result_out_of_range) return "number out of range " + quoted(word);
    if (!std::isfinite(value)) return "non-finite number " + quoted(word);
    return {};
  }

  size_t remaining() const { return text_.size() - pos_; }
  bool at_end_after_space() {
    skip_space();
    word_line_ = line_;
    return pos_ >= text_.size();
  }

 private:
  void consume_line_end() {
    if (pos_ >= text_.size()) return;
    if (text_[pos_] == '\r' && pos_ + 1 < text_.size() && text_[pos_ + 1] == '\n') ++pos_;
    ++pos_;
    ++line_;
  }

  void skip_space() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (is_line_end(text_[pos_])) consume_line_end();
      else ++pos_;
    }
  }

  const std::string& text_;
  const std::string& label_;
  size_t pos_ = 0;
  long long line_ = 1;  // files over 2 GB must not overflow it
  long long word_line_ = 1;
};

bool parse_channel(std::string_view word, BvhChannel& channel) {
  for (int c = 0; c < 6; ++c) {
    if (same_word(word, bvh_channel_name(static_cast<BvhChannel>(c)))) {
      channel = static_cast<BvhChannel>(c);
      return true;
    }
  }
  return false;
}

// What a joint block has declared so far; checked when its '}' arrives.
struct OpenJoint {
  int index;
  bool has_offset = false;
  bool has_channels = false;
};

Vec3 read_offset(BvhLexer& lex) {
  Vec3 v;
  for (int axis = 0; axis < 3; ++axis) v[axis] = lex.number("OFFSET");
  return v;
}

void read_channels(BvhLexer& lex, BvhJoint& joint) {
  const long long count = lex.integer("CHANNELS");
  if (count < 0 || count > 6) lex.fail("CHANNELS count must be 0 to 6, got " + std::to_string(count));
  for (long long c = 0; c < count; ++c) {
    const std::string_view word = lex.next_word();
    BvhChannel channel;
    if (!parse_channel(word, channel)) lex.fail("unknown channel " + quoted(word) + " in joint '" + joint.name + "'");
    joint.channels.push_back(channel);
  }
}

// After ROOT/JOINT: the name fills the rest of the line; a trailing '{' there opens the block too.
void open_joint(BvhLexer& lex, BvhFile& bvh, std::vector<OpenJoint>& open, int parent) {
  std::string_view name = lex.rest_of_line();
  bool brace_on_name_line = false;
  if (!name.empty() && name.back() == '{') {
    brace_on_name_line = true;
    name.remove_suffix(1);
    while (!name.empty() && is_space(name.back())) name.remove_suffix(1);
  }
  if (name.empty()) lex.fail("joint without a name");
  if (name.back() == '{') lex.fail("joint name " + quoted(name) + " ends in '{'");
  if (!brace_on_name_line) {
    const std::string_view brace = lex.next_word();
    if (brace != "{") lex.fail("expected '{' after joint '" + std::string(name) + "', found " + quoted(brace));
  }
  if (static_cast<int>(open.size()) >= kMaxNestingDepth)
    lex.fail("joints nested deeper than " + std::to_string(kMaxNestingDepth));
  BvhJoint joint;
  joint.name = std::string(name);
  joint.parent = parent;
  bvh.joints.push_back(std::move(joint));
  open.push_back({static_cast<int>(bvh.joints.size()) - 1});
}

void read_end_site(BvhLexer& lex, BvhJoint& joint) {
  const std::string_view site = lex.rest_of_line();  // "Site", sometimes followed by a name
  if (site.size() < 4 || !same_word(site.substr(0, 4), "Site") || (site.size() > 4 && !is_space(site[4])))
    lex.fail("expected 'End Site'");
  if (joint.has_end_site) lex.fail("joint '" + joint.name + "' has a second End Site");
  std::string_view word = lex.next_word();
  if (word != "{") lex.fail("expected '{' after End Site, found " + quoted(word));
  word = lex.next_word();
  if (!same_word(word, "OFFSET")) lex.fail("expected OFFSET in End Site, found " + quoted(word));
  joint.end_site = read_offset(lex);
  joint.has_end_site = true;
  word = lex.next_word();
  if (word != "}") lex.fail("unbalanced braces: expected '}' closing End Site, found " + quoted(word));
}

void parse_hierarchy(BvhLexer& lex, BvhFile& bvh) {
  std::string_view word = lex.next_word();
  if (word.empty()) lex.fail("empty file: expected HIERARCHY");
  if (!same_word(word, "HIERARCHY")) lex.fail("expected HIERARCHY, found " + quoted(word));
  word = lex.next_word();
  if (!same_word(word, "ROOT")) lex.fail("expected ROOT, found " + quoted(word));

  std::vector<OpenJoint> open;
  open_joint(lex, bvh, open, -1);
  while (!open.empty()) {
    OpenJoint& top = open.back();
    BvhJoint& joint = bvh.joints[top.index];
    word = lex.next_word();
    if (same_word(word, "OFFSET")) {
      if (top.has_offset) lex.fail("joint '" + joint.name + "' has a second OFFSET");
      joint.offset = read_offset(lex);
      top.has_offset = true;
    } else if (same_word(word, "CHANNELS")) {
      if (top.has_channels) lex.fail("joint '" + joint.name + "' has a second CHANNELS");
      read_channels(lex, joint);
      top.has_channels = true;
    } else if (same_word(word, "JOINT")) {
      open_joint(lex, bvh, open, top.index);  // invalidates `top` and `joint`
    } else if (same_word(word, "End")) {
      read_end_site(lex, joint);
    } else if (word == "}") {
      if (!top.has_offset) lex.fail("joint '" + joint.name + "' has no OFFSET");
      if (!top.has_channels) lex.fail("joint '" + joint.name + "' has no CHANNELS");
      open.pop_back();
    } else if (word.empty() || same_word(word, "MOTION")) {
      lex.fail("unbalanced braces: " + quoted(word) + " inside joint '" + joint.name + "' (" +
               std::to_string(open.size()) + " '{' still open)");
    } else {
      lex.fail("unexpected " + quoted(word) + " in joint '" + joint.name + "'");
    }
  }

  int column = 0;
  for (BvhJoint& joint : bvh.joints) {
    joint.channel_offset = column;
    column += static_cast<int>(joint.channels.size());
  }
  if (column == 0) lex.fail("the hierarchy declares no channels");
}

void parse_motion(BvhLexer& lex, BvhFile& bvh) {
  std::string_view word = lex.next_word();
  if (word == "}") lex.fail("unbalanced braces: '}' without a matching '{'");
  if (same_word(word, "ROOT")) lex.fail("more than one ROOT is not supported");
  if (!same_word(word, "MOTION")) lex.fail("missing MOTION section, found " + quoted(word));
  word = lex.next_word();
  if (!same_word(word, "Frames:")) lex.fail("expected 'Frames:', found " + quoted(word));
  const long long frames = lex.integer("Frames:");
  if (frames < 0) lex.fail("negative frame count " + std::to_string(frames));
  word = lex.next_word();
  const std::string_view time_word = lex.next_word();
  if (!same_word(word, "Frame") || !same_word(time_word, "Time:")) lex.fail("expected 'Frame Time:'");
  bvh.frame_time = lex.number("Frame Time:");
  if (!(bvh.frame_time > 0.0)) lex.fail("Frame Time must be positive");
  if (!lex.rest_of_line().empty()) lex.fail("unexpected text after Frame Time");

  // Every value needs at least one character and one separator: refuse before allocating.
  const unsigned long long channels = bvh.joints.back().channel_offset + bvh.joints.back().channels.size();
  const unsigned long long max_frames = (lex.remaining() + 1) / (2 * channels);
  if (static_cast<unsigned long long>(frames) > max_frames || frames > INT_MAX)
    lex.fail("Frames: " + std::to_string(frames) + " is more than the " + std::to_string(lex.remaining()) +
             " remaining bytes can hold (truncated file?)");
  bvh.motion.resize(frames, static_cast<Eigen::Index>(channels));

  std::string_view line;
  for (long long frame = 0; frame < frames;) {
    if (!lex.next_line(line))
      lex.fail("truncated: Frames: says " + std::to_string(frames) + " but only " + std::to_string(frame) +
               " frame lines follow");
    double* row = bvh.motion.row(frame).data();
    size_t count = 0;
    size_t pos = 0;
    while (true) {
      while (pos < line.size() && is_space(line[pos])) ++pos;
      if (pos >= line.size()) break;
      const size_t start = pos;
      while (pos < line.size() && !is_space(line[pos])) ++pos;
      if (count == channels)
        lex.fail("frame " + std::to_string(frame + 1) + " has more than " + std::to_string(channels) + " values");
      const std::string problem = BvhLexer::parse_number(line.substr(start, pos - start), row[count]);
      if (!problem.empty()) lex.fail(problem + " in frame " + std::to_string(frame + 1));
      ++count;
    }
    if (count == 0) continue;  // blank lines between frames are harmless
    if (count != channels)
      lex.fail("frame " + std::to_string(frame + 1) + " has " + std::to_string(count) + " values, expected " +
               std::to_string(channels));
    ++frame;
  }
  if (!lex.at_end_after_space())
    lex.fail("more frame lines than 'Frames: " + std::to_string(frames) + "' says");
}

void check_joint_frame(const BvhFile& bvh, int frame, int joint) {
  if (joint < 0 || joint >= static_cast<int>(bvh.joints.size()))
    throw Error("BVH: joint " + std::to_string(joint) + " out of range [0, " + std::to_string(bvh.joints.size()) + ")");
  if (frame < 0 || frame >= bvh.num_frames())
    throw Error("BVH: frame " + std::to_string(frame) + " out of range [0, " + std::to_string(bvh.num_frames()) + ")");
  const BvhJoint& j = bvh.joints[joint];
  if (j.channel_offset < 0 || j.channel_offset + static_cast<int>(j.channels.size()) > bvh.num_channels())
    throw Error("BVH: joint '" + j.name + "' has channels beyond the motion's columns");
}

}  // namespace

int BvhFile::index_of(const std::string& name) const {
  for (size_t j = 0; j < joints.size(); ++j) {
    if (joints[j].name == name) return static_cast<int>(j);
  }
  return -1;
}

Quat BvhFile::local_rotation(int frame, int joint) const {
  check_joint_frame(*this, frame, joint);
  const BvhJoint& j = joints[joint];
  // Channels c1 c2 c3 compose as R = R_c1 · R_c2 · R_c3 (intrinsic, in file order).
  Quat rotation = Quat::Identity();
  for (size_t c = 0; c < j.channels.size(); ++c) {
    if (!is_rotation_channel(j.channels[c])) continue;
    const double degrees = motion(frame, j.channel_offset + static_cast<int>(c));
    const Vec3 axis = Vec3::Unit(bvh_channel_axis(j.channels[c]));
    rotation = rotation * Quat(Eigen::AngleAxisd(degrees * kDegreesToRadians, axis));
  }
  return rotation;
}

Vec3 BvhFile::local_translation(int frame, int joint) const {
  check_joint_frame(*this, frame, joint);
  const BvhJoint& j = joints[joint];
  // A position channel replaces the matching offset component, as Blender and most tools read it.
  Vec3 translation = j.offset;
  for (size_t c = 0; c < j.channels.size(); ++c) {
    if (is_rotation_channel(j.channels[c])) continue;
    translation[bvh_channel_axis(j.channels[c])] = motion(frame, j.channel_offset + static_cast<int>(c));
  }
  return translation;
}

BvhFile parse_bvh(const std::string& text, const std::string& name) {
  BvhLexer lex(text, name);
  BvhFile bvh;
  parse_hierarchy(lex, bvh);
  parse_motion(lex, bvh);
  return bvh;
}

BvhFile read_bvh(const std::string& path) {
  require_readable_file(path, "BVH file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open BVH file (" + os_error_text(errno) + ")");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw Error(path + ": read error");
  return parse_bvh(buffer.str(), path);
}

Matrix bvh_world_positions(const BvhFile& bvh) {
  bvh.validate();
  const int num_joints = static_cast<int>(bvh.joints.size());
  Matrix positions(bvh.num_frames(), 3 * num_joints);
  std::vector<Quat> world_rotation(num_joints);
  std::vector<Vec3> world_position(num_joints);
  for (int t = 0; t < bvh.num_frames(); ++t) {
    for (int j = 0; j < num_joints; ++j) {
      const int parent = bvh.joints[j].parent;
      const Quat local = bvh.local_rotation(t, j);
      const Vec3 translation = bvh.local_translation(t, j);
      if (parent < 0) {
        world_rotation[j] = local;
        world_position[j] = translation;
      } else {
        world_rotation[j] = world_rotation[parent] * local;
        world_position[j] = world_position[parent] + world_rotation[parent] * translation;
      }
      positions.block<1, 3>(t, 3 * j) = world_position[j].transpose();
    }
  }
  return positions;
}

}  // namespace ft
