// Bone maps: parsing, the built-in files, name resolution, and the anatomical score that picks one
// automatically (bone_map.h).
#include "freetalker/data/bone_map.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "freetalker/base/assets.h"
#include "freetalker/base/file_checks.h"
#include "freetalker/base/error.h"

namespace ft {
namespace fs = std::filesystem;

namespace {

// One per rig naming in ../shared/data and common tools; order breaks the last ties of choose_bone_map.
constexpr const char* kBuiltinMaps[] = {"beat",      "cmu", "mixamo", "smplx", "smartbody", "asf", "100style",
                                        "animated_drawings", "perception_neuron"};
constexpr int kPenaltyPerProblem = 3;  // BoneMapScore::score()

// "mixamorig:LeftArm" → "leftarm": rigs exported from different tools differ in case and prefixes.
std::string normalised_name(const std::string& name) {
  const auto colon = name.rfind(':');
  std::string base = colon == std::string::npos ? name : name.substr(colon + 1);
  std::transform(base.begin(), base.end(), base.begin(), [](unsigned char c) { return std::tolower(c); });
  return base;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open bone map (" + os_error_text(errno) + ")");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string builtin_list() {
  std::string list;
  for (const char* name : kBuiltinMaps) list += (list.empty() ? "" : ", ") + std::string(name);
  return list;
}

// What a resolved map must satisfy to be a body, on the source's rest pose.
struct AnatomyCheck {
  const BvhFile& bvh;
  const Skeleton& skeleton;
  const std::vector<int>& src;
  std::vector<Vec3> rest;
  std::vector<std::string>& problems;

  std::string label(int j) const { return skeleton.names[j] + " ← " + bvh.joints[src[j]].name; }
  Vec3 at(int j) const { return rest[src[j]]; }
  int find(const char* name) const { return skeleton.index_of(name); }

  // Every mapped joint lies below the source joint of its nearest mapped SMPL-X ancestor: an arm
  // wired to a leg hangs below the hips, not below the collar.
  void chains() const {
    for (int j = 1; j < skeleton.num_joints(); ++j) {
      if (src[j] < 0) continue;
      int k = skeleton.parents[j];
      while (k > 0 && src[k] < 0) k = skeleton.parents[k];
      if (src[k] >= 0 && !is_bvh_ancestor(bvh, src[k], src[j]))
        problems.push_back(label(j) + " does not hang below " + label(k));
    }
  }

  // Left joints lie on the left hips' side of right ones, and the toes point forward (forward = left ×
  // up); with all of left and right swapped only the toes can tell.
  void sides(const Vec3& across, const Vec3& up) const {
    for (const char* part : {"knee", "ankle", "foot", "collar", "shoulder", "elbow", "wrist"}) {
      const int l = find(("left_" + std::string(part)).c_str()), r = find(("right_" + std::string(part)).c_str());
      if (src[l] >= 0 && src[r] >= 0 && (at(l) - at(r)).dot(across) < 0) problems.push_back(label(l) + " lies right of " + label(r));
    }
    const Vec3 forward = across.cross(up);
    for (const char* side : {"left", "right"}) {
      const int ankle = find((std::string(side) + "_ankle").c_str()), foot = find((std::string(side) + "_foot").c_str());
      if (src[ankle] >= 0 && src[foot] >= 0 && (at(foot) - at(ankle)).dot(forward) < 0)
        problems.push_back(label(foot) + " points backwards from " + label(ankle) + " (left and right swapped?)");
    }
  }

  // Legs below the pelvis, wrists above the knees (true of a T-pose, an A-pose and arms at the sides).
  void heights(const Vec3& up) const {
    for (const char* leg : {"left_knee", "right_knee", "left_ankle", "right_ankle", "left_foot", "right_foot"})
      if (src[find(leg)] >= 0 && (at(find(leg)) - at(0)).dot(up) >= 0) problems.push_back(label(find(leg)) + " is not below the pelvis");
    for (const char* side : {"left", "right"}) {
      const int wrist = find((std::string(side) + "_wrist").c_str()), knee = find((std::string(side) + "_knee").c_str());
      if (src[wrist] >= 0 && src[knee] >= 0 && (at(wrist) - at(knee)).dot(up) <= 0)
        problems.push_back(label(wrist) + " is not above " + label(knee));
    }
  }
};

}  // namespace

std::vector<Vec3> bvh_rest_pose(const BvhFile& bvh) {
  std::vector<Vec3> rest(bvh.joints.size());
  for (std::size_t s = 0; s < rest.size(); ++s)
    rest[s] = (bvh.joints[s].parent < 0 ? Vec3::Zero() : rest[bvh.joints[s].parent]) + bvh.joints[s].offset;
  return rest;
}

bool is_bvh_ancestor(const BvhFile& bvh, int ancestor, int joint) {
  for (int j = joint; j >= 0; j = bvh.joints[j].parent)
    if (j == ancestor) return true;
  return false;
}

BoneMap BoneMap::parse(const std::string& text, const std::string& label, const Skeleton& skeleton) {
  BoneMap map;
  map.name = fs::path(label).stem().string();
  std::istringstream lines(text);
  std::string line;
  std::set<std::string> seen;
  for (int number = 1; std::getline(lines, line); ++number) {
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    std::istringstream words(line);
    Entry entry;
    if (!(words >> entry.smplx)) continue;
    for (std::string alias; words >> alias;) entry.aliases.push_back(alias);
    const std::string where = label + ":" + std::to_string(number);
    try {
      skeleton.index_of(entry.smplx);
    } catch (const Error&) {
      throw Error(where + ": '" + entry.smplx + "' is not an SMPL-X joint name");
    }
    if (entry.aliases.empty()) throw Error(where + ": '" + entry.smplx + "' has no source bone name after it");
    if (!seen.insert(entry.smplx).second) throw Error(where + ": '" + entry.smplx + "' is mapped twice");
    map.entries.push_back(std::move(entry));
  }
  if (map.entries.empty()) throw Error(label + ": bone map has no entries");
  return map;
}

BoneMap BoneMap::load(const std::string& path, const Skeleton& skeleton) { return parse(read_text(path), path, skeleton); }

BoneMap BoneMap::builtin(const std::string& name, const Skeleton& skeleton) {
  const auto names = builtin_names();
  if (std::find(names.begin(), names.end(), name) == names.end())
    throw Error("bone map '" + name + "' is not built in (" + builtin_list() + "); pass a map file instead");
  return load(assets_dir() + "/bone_maps/" + name + ".txt", skeleton);
}

std::vector<std::string> BoneMap::builtin_names() { return {std::begin(kBuiltinMaps), std::end(kBuiltinMaps)}; }

std::vector<int> BoneMap::resolve(const BvhFile& bvh, const Skeleton& skeleton) const {
  std::map<std::string, int> by_name;
  for (int j = 0; j < static_cast<int>(bvh.joints.size()); ++j) by_name.emplace(normalised_name(bvh.joints[j].name), j);
  std::vector<int> source(skeleton.num_joints(), -1);
  std::set<int> taken;
  for (const auto& entry : entries) {
    for (const auto& alias : entry.aliases) {
      const auto found = by_name.find(normalised_name(alias));
      if (found == by_name.end() || taken.count(found->second)) continue;
      source[skeleton.index_of(entry.smplx)] = found->second;
      taken.insert(found->second);
      break;
    }
  }
  return source;
}

bool BoneMapScore::usable() const { return pelvis_and_hips; }

int BoneMapScore::score() const { return body_joints - kPenaltyPerProblem * static_cast<int>(problems.size()); }

BoneMapScore score_bone_map(const BvhFile& bvh, const Skeleton& skeleton, const BoneMap& map) {
  const std::vector<int> src = map.resolve(bvh, skeleton);
  BoneMapScore score;
  score.map = map.name;
  score.entries = static_cast<int>(map.entries.size());
  for (const auto& entry : map.entries) score.entries_resolved += src[skeleton.index_of(entry.smplx)] >= 0;
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    score.joints += src[j] >= 0;
    if (j < kSmplxBodyJoints) score.body_joints += src[j] >= 0;
  }
  score.pelvis_and_hips = src[0] >= 0 && src[1] >= 0 && src[2] >= 0;
  if (!score.pelvis_and_hips) return score;
  AnatomyCheck check{bvh, skeleton, src, bvh_rest_pose(bvh), score.problems};
  check.chains();
  // The body's axes from this map's own joints: up = pelvis → the highest mapped spine joint.
  Vec3 up = Vec3::Zero();
  for (const char* name : {"head", "neck", "spine3", "spine2", "spine1"})
    if (up.isZero() && src[skeleton.index_of(name)] >= 0) up = check.at(skeleton.index_of(name)) - check.at(0);
  const Vec3 across = check.at(1) - check.at(2);
  if (up.norm() > 0 && across.norm() > 0) {
    check.sides(across, up.normalized());
    check.heights(up.normalized());
  }
  return score;
}

BoneMap choose_bone_map(const BvhFile& bvh, const Skeleton& skeleton) {
  BoneMap best;
  BoneMapScore best_score;
  bool found = false;
  // Lexicographic: score, then joints in all, then how completely the file resolves the map's entries.
  const auto better = [](const BoneMapScore& a, const BoneMapScore& b) {
    if (a.score() != b.score()) return a.score() > b.score();
    if (a.joints != b.joints) return a.joints > b.joints;
    return static_cast<long>(a.entries_resolved) * b.entries > static_cast<long>(b.entries_resolved) * a.entries;
  };
  for (const auto& name : BoneMap::builtin_names()) {
    BoneMap map = BoneMap::builtin(name, skeleton);
    const BoneMapScore score = score_bone_map(bvh, skeleton, map);
    if (!score.usable()) continue;
    if (!found || better(score, best_score)) best = std::move(map), best_score = score, found = true;
  }
  if (!found)
    throw Error("no built-in bone map (" + builtin_list() + ") finds the pelvis and both hips in this BVH (root '" +
                (bvh.joints.empty() ? std::string("?") : bvh.joints[0].name) + "'); pass --map FILE");
  return best;
}

}  // namespace ft
