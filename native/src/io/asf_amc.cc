// Acclaim ASF/AMC → ft::BvhFile in metres with every bone's axis frame baked in (asf_amc.h).
#include "freetalker/io/asf_amc.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <unordered_map>

#include "freetalker/base/error.h"
#include "io/baked_bvh.h"

namespace ft {

namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<std::string> words_of(const std::string& line) {
  std::istringstream in(line.substr(0, line.find('#')));
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// One ASF/AMC line being read: its words and where it is, for error messages.
struct Line {
  const std::string& file;
  int number;
  std::vector<std::string> words;
  [[noreturn]] void fail(const std::string& why) const { throw Error(file + ":" + std::to_string(number) + ": " + why); }
  double number_at(std::size_t k) const {
    if (k >= words.size()) fail("'" + words[0] + "' needs more numbers");
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(words[k].c_str(), &end);
    if (end != words[k].c_str() + words[k].size() || errno == ERANGE || !std::isfinite(v))
      fail("'" + words[0] + "': expected a number, got '" + words[k] + "'");
    return v;
  }
  Vec3 vec3_at(std::size_t k) const { return Vec3(number_at(k), number_at(k + 1), number_at(k + 2)); }
  // A whole number that fits an int (casting a larger double to int is undefined behaviour).
  int integer_at(std::size_t k) const {
    const double v = number_at(k);
    if (v != std::floor(v) || std::abs(v) > std::numeric_limits<int>::max())
      fail("'" + words[0] + "': expected an integer, got '" + words[k] + "'");
    return static_cast<int>(v);
  }
};

// Rotations about the fixed X, Y, Z axes applied one after the other: axes "XZ" with angles (a, b)
// give Rz(b)·Rx(a). `axes` holds 'x', 'y' or 'z' (either case).
Quat fixed_axis_rotation(const std::string& axes, const std::vector<double>& radians) {
  Quat q = Quat::Identity();
  for (std::size_t k = 0; k < axes.size(); ++k) {
    const int axis = std::tolower(static_cast<unsigned char>(axes[k])) - 'x';
    q = Quat(Eigen::AngleAxisd(radians[k], Vec3::Unit(axis))) * q;
  }
  return q.normalized();
}

bool is_axis_order(const std::string& order) {
  const std::string o = lower(order);
  return o.size() == 3 && std::set<char>(o.begin(), o.end()) == std::set<char>{'x', 'y', 'z'};
}

void parse_root_line(const Line& line, AsfSkeleton& asf) {
  const std::string key = lower(line.words[0]);
  if (key == "order") {
    asf.root_order.clear();
    for (std::size_t k = 1; k < line.words.size(); ++k) {
      std::string c = line.words[k];
      for (char& ch : c) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
      if (c.size() != 2 || (c[0] != 'T' && c[0] != 'R') || c[1] < 'X' || c[1] > 'Z') line.fail("root order: '" + c + "' is not TX..TZ or RX..RZ");
      asf.root_order.push_back(c);
    }
  } else if (key == "axis") {
    if (line.words.size() != 2 || !is_axis_order(line.words[1])) line.fail("root axis must be an order such as XYZ");
    asf.root_axis = line.words[1];
  } else if (key == "position") {
    asf.root_position = line.vec3_at(1);
  } else if (key == "orientation") {
    asf.root_orientation = line.vec3_at(1);
  } else {
    line.fail("':root' has no field '" + line.words[0] + "' (order, axis, position, orientation)");
  }
}

// One `begin … end` block's line. `limits` continuation lines start with '(' and are skipped.
void parse_bone_line(const Line& line, AsfBone& bone) {
  const std::string key = lower(line.words[0]);
  if (key == "id") bone.id = line.integer_at(1);
  else if (key == "name" && line.words.size() == 2) bone.name = line.words[1];
  else if (key == "direction") bone.direction = line.vec3_at(1);
  else if (key == "length") bone.length = line.number_at(1);
  else if (key == "axis") {
    bone.axis = line.vec3_at(1);
    if (line.words.size() != 5 || !is_axis_order(line.words[4])) line.fail("axis: expected 'axis ax ay az ORDER' (ORDER such as XYZ)");
    bone.axis_order = line.words[4];
  } else if (key == "dof") {
    for (std::size_t k = 1; k < line.words.size(); ++k) {
      const std::string d = lower(line.words[k]);
      if (d != "rx" && d != "ry" && d != "rz")
        line.fail("dof '" + line.words[k] + "' of bone '" + bone.name + "' is not supported (rotations rx, ry, rz only)");
      bone.dof.push_back(d);
    }
  } else if (key != "limits" && key != "bodymass" && key != "cofmass" && key[0] != '(') {
    line.fail("bone field '" + line.words[0] + "' is not one this reader knows (id, name, direction, length, axis, dof, limits)");
  }
}

// Bone name → index (the first bone of a name, as AsfSkeleton::index_of): lookups per line stay cheap
// for a file with many bones, where a linear search per name would make reading quadratic.
using BoneIndex = std::unordered_map<std::string, int>;
BoneIndex bone_index(const AsfSkeleton& asf) {
  BoneIndex index;
  for (int b = 0; b < static_cast<int>(asf.bones.size()); ++b) index.emplace(asf.bones[b].name, b);
  return index;
}
int find_bone(const BoneIndex& index, const std::string& name) {
  const auto found = index.find(name);
  return found == index.end() ? -1 : found->second;
}

// `parent child child …` lines; children are listed in the order they will be written.
void parse_hierarchy_line(const Line& line, AsfSkeleton& asf, const BoneIndex& index, std::set<std::string>& placed) {
  const int parent = line.words[0] == "root" ? -1 : find_bone(index, line.words[0]);
  if (parent < 0 && line.words[0] != "root") line.fail("hierarchy: unknown bone '" + line.words[0] + "'");
  for (std::size_t k = 1; k < line.words.size(); ++k) {
    const int child = find_bone(index, line.words[k]);
    if (child < 0) line.fail("hierarchy: unknown bone '" + line.words[k] + "'");
    if (!placed.insert(line.words[k]).second) line.fail("hierarchy: bone '" + line.words[k] + "' has two parents");
    asf.bones[child].parent = parent;
  }
}

// Bones depth first from the root, children in :hierarchy order (parents precede children). `children`
// is indexed by bone + 1 (0 = the root). An explicit stack, since a chain of bones is as deep as the file
// is long and recursion would overflow the call stack.
std::vector<int> depth_first(const std::vector<std::vector<int>>& children) {
  std::vector<int> order;
  std::vector<std::pair<int, std::size_t>> stack = {{-1, 0}};  // (bone, its next child)
  while (!stack.empty()) {
    auto& [bone, next] = stack.back();
    if (next == children[bone + 1].size()) {
      stack.pop_back();
      continue;
    }
    const int child = children[bone + 1][next++];
    order.push_back(child);
    stack.emplace_back(child, 0);
  }
  return order;
}

}  // namespace

int AsfSkeleton::index_of(const std::string& bone) const {
  for (int b = 0; b < static_cast<int>(bones.size()); ++b)
    if (bones[b].name == bone) return b;
  return -1;
}

AsfSkeleton read_asf(const std::string& path) { return parse_asf(read_motion_text(path, "ASF skeleton"), path); }

AsfSkeleton parse_asf(const std::string& text, const std::string& name) {
  AsfSkeleton asf;
  std::istringstream lines(text);
  std::string raw, section;
  bool in_bone = false, in_hierarchy = false;
  std::set<std::string> placed;
  BoneIndex index;  // of the bones read so far, made when a :hierarchy block begins
  for (int number = 1; std::getline(lines, raw); ++number) {
    const Line line{name, number, words_of(raw)};
    if (line.words.empty()) continue;
    const std::string& w = line.words[0];
    if (w[0] == ':') {
      section = lower(w);
      if (section == ":name" && line.words.size() > 1) asf.name = line.words[1];
      else if (section != ":version" && section != ":name" && section != ":units" && section != ":documentation" &&
               section != ":root" && section != ":bonedata" && section != ":hierarchy")
        line.fail("'" + w + "' is not an ASF section (:version, :name, :units, :documentation, :root, :bonedata, :hierarchy)");
      continue;
    }
    if (section == ":units") {
      const std::string key = lower(w);
      if (key == "mass") asf.mass = line.number_at(1);
      else if (key == "length") asf.length = line.number_at(1);
      else if (key == "angle" && line.words.size() == 2 && (lower(line.words[1]) == "deg" || lower(line.words[1]) == "rad"))
        asf.degrees = lower(line.words[1]) == "deg";
      else line.fail("':units' line not understood (mass M, length L, angle deg|rad)");
      if (!(asf.length > 0)) line.fail("':units' length must be positive");
    } else if (section == ":root") {
      parse_root_line(line, asf);
    } else if (section == ":bonedata") {
      if (w == "begin" && !in_bone) in_bone = true, asf.bones.emplace_back();
      else if (w == "end" && in_bone) in_bone = false;
      else if (in_bone) parse_bone_line(line, asf.bones.back());
      else line.fail("':bonedata' line outside a begin … end block");
    } else if (section == ":hierarchy") {
      if (w == "begin") in_hierarchy = true, index = bone_index(asf);
      else if (w == "end") in_hierarchy = false;
      else if (in_hierarchy) parse_hierarchy_line(line, asf, index, placed);
      else line.fail("':hierarchy' line outside begin … end");
    } else if (section.empty()) {
      line.fail("text before the first ':' section (not an ASF file?)");
    }
  }
  if (asf.bones.empty()) throw Error(name + ": no :bonedata bones (not an ASF file?)");
  std::set<std::string> names;
  for (AsfBone& bone : asf.bones) {
    if (bone.name.empty()) throw Error(name + ": a bone (id " + std::to_string(bone.id) + ") has no name");
    if (!names.insert(bone.name).second) throw Error(name + ": bone '" + bone.name + "' is defined twice");
    if (!placed.count(bone.name)) throw Error(name + ": bone '" + bone.name + "' is not in :hierarchy");
    if (bone.direction.norm() < 1e-12 && bone.length > 0) throw Error(name + ": bone '" + bone.name + "' has a zero direction");
    if (bone.direction.norm() >= 1e-12) bone.direction.normalize();
  }
  // A cycle (a → b → a) never reaches the root: every bone must be reachable from it.
  std::vector<std::vector<int>> children(asf.bones.size() + 1);
  for (int b = 0; b < static_cast<int>(asf.bones.size()); ++b) children[asf.bones[b].parent + 1].push_back(b);
  if (depth_first(children).size() != asf.bones.size()) throw Error(name + ": :hierarchy has a cycle (bones not reachable from root)");
  return asf;
}

AmcMotion read_amc(const std::string& path, const AsfSkeleton& skeleton) {
  return parse_amc(read_motion_text(path, "AMC motion"), path, skeleton);
}

AmcMotion parse_amc(const std::string& text, const std::string& name, const AsfSkeleton& skeleton) {
  AmcMotion amc;
  amc.degrees = skeleton.degrees;
  const int B = static_cast<int>(skeleton.bones.size());
  // Values collect frame by frame (−1 = root); `seen` catches a frame that misses a bone.
  std::vector<std::vector<double>> values(B + 1);
  std::vector<int> seen(B + 1, 0);
  const BoneIndex index = bone_index(skeleton);
  const auto width = [&](int b) { return b < 0 ? skeleton.root_order.size() : skeleton.bones[b].dof.size(); };
  const auto close_frame = [&](const Line& at) {
    if (amc.frame_numbers.empty()) return;
    for (int b = -1; b < B; ++b)
      if (width(b) > 0 && seen[b + 1] != static_cast<int>(amc.frame_numbers.size()))
        at.fail("frame " + std::to_string(amc.frame_numbers.back()) + " lacks '" + (b < 0 ? std::string("root") : skeleton.bones[b].name) + "'");
  };
  std::istringstream lines(text);
  std::string raw;
  int number = 1;
  for (; std::getline(lines, raw); ++number) {
    const Line line{name, number, words_of(raw)};
    if (line.words.empty()) continue;
    const std::string& w = line.words[0];
    if (w[0] == ':') {
      if (lower(w) == ":degrees") amc.degrees = true;
      else if (lower(w) == ":radians") amc.degrees = false;
      continue;  // :FULLY-SPECIFIED and other flags change nothing here
    }
    if (line.words.size() == 1 && std::all_of(w.begin(), w.end(), [](unsigned char c) { return std::isdigit(c); })) {
      close_frame(line);
      // Digits only, but maybe more than an int holds (std::stoi would throw std::out_of_range).
      const std::size_t first = w.find_first_not_of('0');
      const std::string digits = first == std::string::npos ? "0" : w.substr(first);
      if (digits.size() > 9) line.fail("frame number '" + w + "' is too large (at most 999999999)");
      amc.frame_numbers.push_back(std::stoi(digits));
      continue;
    }
    const int b = w == "root" ? -1 : find_bone(index, w);
    if (b < 0 && w != "root") line.fail("'" + w + "' is not a bone of the ASF skeleton");
    if (amc.frame_numbers.empty()) line.fail("bone values before the first frame number");
    if (line.words.size() - 1 != width(b))
      line.fail("'" + w + "' has " + std::to_string(line.words.size() - 1) + " values, its dof needs " + std::to_string(width(b)));
    if (seen[b + 1]++ == static_cast<int>(amc.frame_numbers.size())) line.fail("'" + w + "' appears twice in one frame");
    for (std::size_t k = 1; k < line.words.size(); ++k) values[b + 1].push_back(line.number_at(k));
  }
  close_frame(Line{name, number, {}});
  if (amc.frame_numbers.empty()) throw Error(name + ": no frames (not an AMC file?)");
  const int T = static_cast<int>(amc.frame_numbers.size());
  const auto to_matrix = [&](int b) {
    Matrix m(T, static_cast<int>(width(b)));
    for (int t = 0; t < T; ++t)
      for (int k = 0; k < m.cols(); ++k) m(t, k) = values[b + 1][static_cast<std::size_t>(t * m.cols() + k)];
    return m;
  };
  amc.root = to_matrix(-1);
  for (int b = 0; b < B; ++b) amc.bones.push_back(to_matrix(b));
  return amc;
}

BvhFile asf_amc_bvh(const AsfSkeleton& asf, const AmcMotion& amc, double fps) {
  if (!(fps > 0 && fps <= 10000)) throw Error("ASF/AMC: fps must lie in (0, 10000]");
  const int B = static_cast<int>(asf.bones.size()), T = amc.num_frames();
  if (static_cast<int>(amc.bones.size()) != B) throw Error("ASF/AMC: the motion was read for another skeleton");
  const double scale = asf.metres_per_unit();
  const double to_radians = amc.degrees ? kPi / 180.0 : 1.0;
  const double asf_radians = asf.degrees ? kPi / 180.0 : 1.0;
  const auto axis_frame = [&](const Vec3& angles, const std::string& order) {
    std::vector<double> ordered;
    for (char c : order) ordered.push_back(angles[std::tolower(static_cast<unsigned char>(c)) - 'x'] * asf_radians);
    return fixed_axis_rotation(order, ordered);
  };

  // Joints: the root, then bones depth first; a bone starts at its parent's end.
  std::vector<std::vector<int>> children(B + 1);
  for (int b = 0; b < B; ++b) children[asf.bones[b].parent + 1].push_back(b);
  const std::vector<int> order = depth_first(children);
  BakedBvh out;
  out.add_joint("root", -1, asf.root_position * scale, true, true);
  std::vector<int> joint_of(B);
  for (int b : order) {
    const AsfBone& bone = asf.bones[b];
    const int parent = bone.parent;
    const Vec3 offset = parent < 0 ? Vec3::Zero() : Vec3(asf.bones[parent].direction * asf.bones[parent].length * scale);
    joint_of[b] = out.add_joint(bone.name, parent < 0 ? 0 : joint_of[parent], offset, false, !bone.dof.empty());
    if (children[b + 1].empty()) out.set_end_site(joint_of[b], bone.direction * bone.length * scale);
  }

  // Frames: root translation and rotation in root_order, bones C · M · C⁻¹.
  out.allocate(T, 1.0 / fps);
  const Quat root_c = axis_frame(asf.root_orientation, asf.root_axis);
  std::vector<Quat> bone_c(B);
  for (int b = 0; b < B; ++b) bone_c[b] = axis_frame(asf.bones[b].axis, asf.bones[b].axis_order);
  for (int t = 0; t < T; ++t) {
    Vec3 translation = asf.root_position;
    std::string axes;
    std::vector<double> angles;
    for (std::size_t k = 0; k < asf.root_order.size(); ++k) {
      const std::string& c = asf.root_order[k];
      if (c[0] == 'T') translation[c[1] - 'X'] += amc.root(t, static_cast<int>(k));
      else axes += c[1], angles.push_back(amc.root(t, static_cast<int>(k)) * to_radians);
    }
    out.set_position(t, 0, translation * scale);
    out.set_rotation(t, 0, root_c * fixed_axis_rotation(axes, angles) * root_c.conjugate());
    for (int b : order) {
      const AsfBone& bone = asf.bones[b];
      if (bone.dof.empty()) continue;
      std::string dof_axes;
      std::vector<double> dof_angles;
      for (std::size_t k = 0; k < bone.dof.size(); ++k)
        dof_axes += bone.dof[k][1], dof_angles.push_back(amc.bones[b](t, static_cast<int>(k)) * to_radians);
      out.set_rotation(t, joint_of[b], bone_c[b] * fixed_axis_rotation(dof_axes, dof_angles) * bone_c[b].conjugate());
    }
  }
  return out.finish();
}

}  // namespace ft
