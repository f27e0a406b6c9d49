// BVH writer and the SMPL-X ↔ BVH conversion (DESIGN §11: BVH on the SMPL-X skeleton).
#include <unistd.h>

#include <array>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <unordered_map>

#include "freetalker/base/error.h"
#include "freetalker/io/bvh.h"

namespace ft {
namespace {

constexpr double kRadiansToDegrees = 180.0 / 3.14159265358979323846;

// Shortest fixed-point text that reads back to the same double (no exponents: some BVH readers
// choke on them). 400 characters cover the longest double in fixed notation.
void append_number(std::string& out, double value) {
  char buffer[400];
  if (value == 0.0) value = 0.0;  // "-0" reads back fine but looks like a bug in a file
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed);
  if (ec != std::errc()) throw Error("BVH: cannot format number " + std::to_string(value));
  out.append(buffer, end);
}

void append_vec3(std::string& out, const Vec3& v) {
  for (int axis = 0; axis < 3; ++axis) {
    out += ' ';
    append_number(out, v[axis]);
  }
}

void check_joint_name(const std::string& name) {
  // The reader takes the rest of the line as the name, so these would not survive a round trip.
  const bool bad_edge = name.empty() || std::isspace(static_cast<unsigned char>(name.front())) ||
                        std::isspace(static_cast<unsigned char>(name.back())) || name.back() == '{';
  if (bad_edge || name.find_first_of("\r\n") != std::string::npos)
    throw Error("BVH: joint name '" + name + "' cannot be written (empty, line break, outer blanks or trailing '{')");
}

std::vector<std::vector<int>> children_of(const std::vector<int>& parents) {
  std::vector<std::vector<int>> children(parents.size());
  for (size_t j = 0; j < parents.size(); ++j) {
    if (parents[j] >= 0) children[parents[j]].push_back(static_cast<int>(j));
  }
  return children;
}

// Pre-order from joint 0, children in index order: the order a BVH file lists its joints in.
std::vector<int> depth_first_order(const std::vector<std::vector<int>>& children) {
  std::vector<int> order;
  std::vector<int> stack = {0};
  while (!stack.empty()) {
    const int j = stack.back();
    stack.pop_back();
    order.push_back(j);
    for (auto it = children[j].rbegin(); it != children[j].rend(); ++it) stack.push_back(*it);
  }
  return order;
}

void write_text_atomically(const std::string& path, const std::string& text) {
  // Unique per process and call, in the target's folder so the rename cannot cross file systems.
  static std::atomic<unsigned> counter{0};
  const std::string temp = path + ".tmp-" + std::to_string(getpid()) + "-" + std::to_string(counter++);
  std::FILE* file = std::fopen(temp.c_str(), "wb");
  if (file == nullptr) throw Error(path + ": cannot write (" + std::strerror(errno) + ")");
  bool ok = std::fwrite(text.data(), 1, text.size(), file) == text.size();
  ok = (std::fflush(file) == 0) && ok;
  ok = (std::fclose(file) == 0) && ok;
  std::error_code error;
  if (ok) std::filesystem::rename(temp, path, error);
  if (!ok || error) {
    std::remove(temp.c_str());
    throw Error(path + ": cannot write (" + (error ? error.message() : std::string(std::strerror(errno))) + ")");
  }
}

// R = R_first(a) · R_second(b) · R_third(c) for three distinct axes; returns (a, b, c) in radians
// with b in [−π/2, π/2]. Near gimbal lock (|b| → π/2) a is ill-conditioned, so c is solved from
// what remains of R after a and b, which keeps the product exact even where a and c trade off.
Vec3 tait_bryan_angles(const Mat3& r, int first, int second, int third) {
  const bool cyclic = (second == (first + 1) % 3);
  const double sign = cyclic ? 1.0 : -1.0;
  const double b = std::atan2(sign * r(first, third), std::hypot(r(second, third), r(third, third)));
  const double a = std::atan2(-sign * r(second, third), r(third, third));
  const Mat3 rest = (Eigen::AngleAxisd(a, Vec3::Unit(first)) * Eigen::AngleAxisd(b, Vec3::Unit(second)))
                        .toRotationMatrix()
                        .transpose() *
                    r;
  const int next = (third + 1) % 3;
  const int after = (third + 2) % 3;
  const double c = std::atan2(rest(after, next), rest(next, next));
  return Vec3(a, b, c);
}

// Angles are kept to 1e-6° (1.7e-8 rad) and positions to 1e-8 m so files stay compact, and the file
// holds exactly what the in-memory BvhFile does. (+ 0.0 turns −0 into 0.)
double round_to(double value, double steps_per_unit) { return std::round(value * steps_per_unit) / steps_per_unit + 0.0; }

double snap_fps(double fps) {
  // BVH frame times are printed with few digits (.0083333): 120.0005 fps means 120.
  const double nearest = std::round(fps);
  return nearest > 0.0 && std::abs(fps - nearest) <= 1e-4 * nearest ? nearest : fps;
}

}  // namespace

const char* bvh_channel_name(BvhChannel channel) {
  static const char* const kNames[] = {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};
  const int index = static_cast<int>(channel);
  if (index < 0 || index >= 6) throw Error("BVH: invalid channel " + std::to_string(index));
  return kNames[index];
}

void BvhFile::validate() const {
  if (joints.empty()) throw Error("BVH: no joints");
  if (!(frame_time > 0.0) || !std::isfinite(frame_time)) throw Error("BVH: frame time must be positive");
  long long columns = 0;
  for (size_t j = 0; j < joints.size(); ++j) {
    const BvhJoint& joint = joints[j];
    if (j == 0 ? joint.parent != -1 : (joint.parent < 0 || joint.parent >= static_cast<int>(j)))
      throw Error("BVH: joint '" + joint.name + "' has parent " + std::to_string(joint.parent) +
                  " (the first joint must be the only root and parents must precede children)");
    if (joint.channels.size() > 6) throw Error("BVH: joint '" + joint.name + "' has more than 6 channels");
    for (BvhChannel channel : joint.channels) bvh_channel_name(channel);  // rejects out-of-range enums
    if (joint.channel_offset < 0 || joint.channel_offset + static_cast<long long>(joint.channels.size()) > num_channels())
      throw Error("BVH: joint '" + joint.name + "' has channels beyond the motion's columns");
    if (!joint.offset.allFinite() || !joint.end_site.allFinite())
      throw Error("BVH: joint '" + joint.name + "' has a non-finite offset");
    columns += static_cast<long long>(joint.channels.size());
  }
  if (columns != num_channels())
    throw Error("BVH: joints declare " + std::to_string(columns) + " channels but the motion has " +
                std::to_string(num_channels()) + " columns");
  if (!motion.allFinite()) throw Error("BVH: motion holds non-finite values");
}

namespace {

// The HIERARCHY block, and the joints in the order their channels appear in each frame line.
std::pair<std::string, std::vector<int>> format_hierarchy(const BvhFile& bvh) {
  std::vector<int> parents;
  for (const BvhJoint& joint : bvh.joints) {
    check_joint_name(joint.name);
    parents.push_back(joint.parent);
  }
  const auto children = children_of(parents);

  std::string out = "HIERARCHY\n";
  // Iterative so a deep (user-built) hierarchy cannot overflow the stack: (joint, next child).
  std::vector<std::pair<int, size_t>> stack = {{0, 0}};
  std::vector<int> written;
  auto indent = [&](size_t depth) { out.append(depth, '\t'); };
  while (!stack.empty()) {
    auto& [j, next_child] = stack.back();
    const BvhJoint& joint = bvh.joints[j];
    const size_t depth = stack.size() - 1;
    if (next_child == 0) {
      written.push_back(j);
      indent(depth);
      out += (depth == 0 ? "ROOT " : "JOINT ") + joint.name + "\n";
      indent(depth);
      out += "{\n";
      indent(depth + 1);
      out += "OFFSET";
      append_vec3(out, joint.offset);
      out += "\n";
      indent(depth + 1);
      out += "CHANNELS " + std::to_string(joint.channels.size());
      for (BvhChannel channel : joint.channels) out += std::string(" ") + bvh_channel_name(channel);
      out += "\n";
    }
    if (next_child < children[j].size()) {
      const int child = children[j][next_child++];
      stack.push_back({child, 0});  // invalidates j and next_child
      continue;
    }
    if (joint.has_end_site) {
      indent(depth + 1);
      out += "End Site\n";
      indent(depth + 1);
      out += "{\n";
      indent(depth + 2);
      out += "OFFSET";
      append_vec3(out, joint.end_site);
      out += "\n";
      indent(depth + 1);
      out += "}\n";
    }
    indent(depth);
    out += "}\n";
    stack.pop_back();
  }
  return {out, written};
}

void append_frames(std::string& out, const BvhFile& bvh, const std::vector<int>& written) {
  out.reserve(out.size() + static_cast<size_t>(bvh.num_frames()) * bvh.num_channels() * 11);
  for (int t = 0; t < bvh.num_frames(); ++t) {
    bool first = true;
    for (int j : written) {
      const BvhJoint& joint = bvh.joints[j];
      for (size_t c = 0; c < joint.channels.size(); ++c) {
        if (!first) out += ' ';
        first = false;
        append_number(out, bvh.motion(t, joint.channel_offset + static_cast<int>(c)));
      }
    }
    out += '\n';
  }
}

}  // namespace

std::string format_bvh_header(const BvhFile& bvh, int frames) {
  bvh.validate();
  std::string out = format_hierarchy(bvh).first;
  out += "MOTION\nFrames: " + std::to_string(frames) + "\nFrame Time: ";
  append_number(out, bvh.frame_time);
  out += "\n";
  return out;
}

void append_bvh_frames(std::string& out, const BvhFile& bvh) {
  bvh.validate();
  append_frames(out, bvh, format_hierarchy(bvh).second);
}

std::string format_bvh(const BvhFile& bvh) {
  std::string out = format_bvh_header(bvh, bvh.num_frames());
  append_frames(out, bvh, format_hierarchy(bvh).second);
  return out;
}

void write_bvh(const std::string& path, const BvhFile& bvh) { write_text_atomically(path, format_bvh(bvh)); }

BvhFile smplx_bvh(const Skeleton& skeleton, const MotionClip& clip, BvhRotationOrder order) {
  skeleton.validate();
  clip.validate();
  const int num_joints = skeleton.num_joints();
  if (clip.joints() != num_joints)
    throw Error("BVH export: the clip has " + std::to_string(clip.joints()) + " joints, the skeleton " +
                std::to_string(num_joints));
  const std::array<int, 3> axes = order == BvhRotationOrder::ZXY ? std::array<int, 3>{2, 0, 1}
                                                                 : std::array<int, 3>{0, 1, 2};
  const auto children = children_of(skeleton.parents);
  const std::vector<int> skeleton_joint = depth_first_order(children);  // per BVH joint
  std::vector<int> bvh_joint(num_joints);
  for (int k = 0; k < num_joints; ++k) bvh_joint[skeleton_joint[k]] = k;

  BvhFile bvh;
  bvh.frame_time = 1.0 / clip.fps;
  int column = 0;
  for (int k = 0; k < num_joints; ++k) {
    const int j = skeleton_joint[k];
    BvhJoint joint;
    joint.name = skeleton.names[j];
    joint.parent = j == 0 ? -1 : bvh_joint[skeleton.parents[j]];
    joint.offset = skeleton.offset(j);
    if (j == 0) joint.channels = {BvhChannel::Xposition, BvhChannel::Yposition, BvhChannel::Zposition};
    for (int axis : axes) joint.channels.push_back(static_cast<BvhChannel>(3 + axis));
    joint.channel_offset = column;
    column += static_cast<int>(joint.channels.size());
    // Leaves get a short End Site along their incoming bone so viewers draw them with a length.
    joint.has_end_site = children[j].empty();
    if (joint.has_end_site) {
      const Vec3 bone = joint.offset;
      joint.end_site = bone.norm() > 1e-6 ? Vec3(0.5 * bone) : Vec3(0.0, 0.02, 0.0);
    }
    bvh.joints.push_back(std::move(joint));
  }

  bvh.motion.resize(clip.frames(), column);
  const Vec3 rest_pelvis = skeleton.rest_position(0);
  for (int t = 0; t < clip.frames(); ++t) {
    for (int k = 0; k < num_joints; ++k) {
      const int j = skeleton_joint[k];
      int col = bvh.joints[k].channel_offset;
      if (j == 0) {
        // Positions are the SMPL-X pelvis in the world: rest pelvis + trans.
        const Vec3 pelvis = rest_pelvis + clip.translation.row(t).transpose();
        for (int axis = 0; axis < 3; ++axis) bvh.motion(t, col++) = round_to(pelvis[axis], 1e8);
      }
      const Mat3 rotation = clip.rotation(t, j).normalized().toRotationMatrix();
      const Vec3 angles = tait_bryan_angles(rotation, axes[0], axes[1], axes[2]);
      for (int i = 0; i < 3; ++i) bvh.motion(t, col++) = round_to(angles[i] * kRadiansToDegrees, 1e6);
    }
  }
  return bvh;
}

void write_smplx_bvh(const std::string& path, const Skeleton& skeleton, const MotionClip& clip,
                     BvhRotationOrder order) {
  write_bvh(path, smplx_bvh(skeleton, clip, order));
}

MotionClip smplx_clip_from_bvh(const BvhFile& bvh, const Skeleton& skeleton) {
  bvh.validate();
  skeleton.validate();
  std::unordered_map<std::string, int> by_name;
  for (size_t k = 0; k < bvh.joints.size(); ++k) by_name.emplace(bvh.joints[k].name, static_cast<int>(k));

  const int num_joints = skeleton.num_joints();
  std::vector<int> bvh_joint(num_joints, -1);
  std::string missing;
  for (int j = 0; j < num_joints; ++j) {
    const auto it = by_name.find(skeleton.names[j]);
    if (it != by_name.end()) {
      bvh_joint[j] = it->second;
    } else {
      missing += (missing.empty() ? "" : ", ") + skeleton.names[j];
    }
  }
  if (!missing.empty()) throw Error("BVH: joints of the SMPL-X skeleton missing from the file: " + missing);
  // Local rotations only mean the same thing when every joint hangs off the same parent.
  for (int j = 0; j < num_joints; ++j) {
    const int bvh_parent = bvh.joints[bvh_joint[j]].parent;
    const int expected = j == 0 ? -1 : bvh_joint[skeleton.parents[j]];
    if (bvh_parent != expected)
      throw Error("BVH: joint '" + skeleton.names[j] + "' hangs off '" +
                  (bvh_parent < 0 ? std::string("(none)") : bvh.joints[bvh_parent].name) + "', the SMPL-X skeleton has '" +
                  (j == 0 ? std::string("(none)") : skeleton.names[skeleton.parents[j]]) + "'");
  }

  const double fps = snap_fps(1.0 / bvh.frame_time);
  if (!std::isfinite(fps)) throw Error("BVH: frame time " + std::to_string(bvh.frame_time) + " s gives no usable fps");
  MotionClip clip(bvh.num_frames(), num_joints, fps);
  const Vec3 rest_pelvis = skeleton.rest_position(0);
  for (int t = 0; t < bvh.num_frames(); ++t) {
    for (int j = 0; j < num_joints; ++j) clip.set_rotation(t, j, bvh.local_rotation(t, bvh_joint[j]));
    clip.translation.row(t) = (bvh.local_translation(t, bvh_joint[0]) - rest_pelvis).transpose();
  }
  return clip;
}

}  // namespace ft
