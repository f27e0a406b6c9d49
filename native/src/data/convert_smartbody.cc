// SmartBody .skm motions → SMPL-X by the BVH retargeter → training dataset (convert_smartbody.h).
#include "freetalker/data/convert_smartbody.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <set>

#include "freetalker/base/error.h"
#include "freetalker/data/source_labels.h"
#include "freetalker/io/smartbody.h"
#include "freetalker/motion/kinematics.h"
#include "freetalker/motion/motion_features.h"

namespace ft {
namespace fs = std::filesystem;

namespace {

bool is_skeleton_file(const fs::path& p) { return p.extension() == ".sk" || p.extension() == ".bvh"; }

// Motions (sorted, so runs are reproducible) and the skeletons given among the inputs.
void gather_inputs(const std::vector<std::string>& inputs, std::vector<std::string>& motions, std::vector<std::string>& skeletons) {
  for (const auto& input : inputs) {
    if (fs::is_directory(input)) {
      for (const auto& entry : fs::recursive_directory_iterator(input))
        if (entry.is_regular_file() && entry.path().extension() == ".skm") motions.push_back(entry.path().string());
    } else if (is_skeleton_file(input)) {
      skeletons.push_back(input);
    } else if (fs::path(input).extension() == ".skm") {
      motions.push_back(input);
    } else {
      throw Error("convert smartbody: '" + input + "' is not a folder, a .skm motion or a .sk/.bvh skeleton");
    }
  }
  std::sort(motions.begin(), motions.end());
  motions.erase(std::unique(motions.begin(), motions.end()), motions.end());
}

// The behaviour set a motion belongs to: the folder above SET/motions/, else none.
std::string set_of(const fs::path& motion) {
  const fs::path folder = motion.parent_path();
  return folder.filename() == "motions" ? folder.parent_path().filename().string() : std::string();
}

std::vector<std::string> skeleton_candidates(const fs::path& motion, const std::vector<std::string>& given) {
  if (!given.empty()) return given;
  std::vector<std::string> found;
  for (const fs::path& folder : {motion.parent_path(), motion.parent_path().parent_path() / "skeletons"}) {
    if (!fs::is_directory(folder)) continue;
    for (const auto& entry : fs::directory_iterator(folder))
      if (entry.is_regular_file() && is_skeleton_file(entry.path())) found.push_back(entry.path().string());
  }
  std::sort(found.begin(), found.end());
  return found;
}

class SkeletonCache {
 public:
  const SmartBodySkeleton& get(const std::string& path) {
    auto it = cache_.find(path);
    if (it == cache_.end()) it = cache_.emplace(path, read_smartbody_skeleton(path)).first;
    return it->second;
  }

 private:
  std::map<std::string, SmartBodySkeleton> cache_;
};

// The candidate with the most of the motion's joints; ties go to the stem that starts with the
// motion's character (ChrBrad@… → ChrBrad.sk).
std::string pick_skeleton(const SmartBodyMotion& motion, const std::vector<std::string>& candidates, SkeletonCache& cache) {
  std::set<std::string> joints;
  for (const auto& c : motion.channels) joints.insert(c.joint);
  const std::string character = motion.name.substr(0, motion.name.find('@'));
  std::string best;
  int best_score = 0;
  for (const auto& path : candidates) {
    const SmartBodySkeleton& skeleton = cache.get(path);
    int score = 0;
    for (const auto& j : joints) score += skeleton.index_of(j) >= 0 ? 2 : 0;
    if (fs::path(path).stem().string().rfind(character, 0) == 0) score += 1;
    if (score > best_score) best = path, best_score = score;
  }
  if (best.empty() || best_score < static_cast<int>(joints.size()))
    throw Error("no skeleton with this motion's joints (looked at " + std::to_string(candidates.size()) +
                " .sk/.bvh files beside it and in ../skeletons/; pass one with --skeleton)");
  return best;
}

// "left" or "right" when one wrist clearly does the gesture: it strays more than 10 cm from where it
// starts (relative to the pelvis) and over three times as far as the other; "both" when both stray
// more than 10 cm within a factor of three of each other; "" otherwise (hands that hardly move).
std::string moving_hand(const Skeleton& skeleton, const MotionClip& clip) {
  const Matrix p = forward_kinematics(skeleton, clip);
  const int left = skeleton.index_of("left_wrist"), right = skeleton.index_of("right_wrist");
  double travel[2] = {0, 0};
  for (int t = 0; t < p.rows(); ++t)
    for (int side = 0; side < 2; ++side) {
      const int w = side == 0 ? left : right;
      const Vec3 now = joint_at(p, t, w) - joint_at(p, t, 0), start = joint_at(p, 0, w) - joint_at(p, 0, 0);
      travel[side] = std::max(travel[side], (now - start).norm());
    }
  if (travel[0] > 0.1 && travel[0] > 3 * travel[1]) return "left";
  if (travel[1] > 0.1 && travel[1] > 3 * travel[0]) return "right";
  return travel[0] > 0.1 && travel[1] > 0.1 ? "both" : "";
}

BoneMap fixed_bone_map(const std::string& name, const Skeleton& skeleton) {
  const auto names = BoneMap::builtin_names();
  return std::find(names.begin(), names.end(), name) != names.end() ? BoneMap::builtin(name, skeleton) : BoneMap::load(name, skeleton);
}

}  // namespace

ConvertSummary convert_smartbody(const std::vector<std::string>& inputs, const SmartBodyConvertOptions& sb,
                                 const ConvertOptions& options) {
  sb.retarget.validate();
  std::vector<std::string> motions, given_skeletons;
  gather_inputs(inputs, motions, given_skeletons);
  if (motions.empty()) throw Error("convert smartbody: no .skm motions in the inputs");
  const Skeleton skeleton = Skeleton::smplx_neutral();
  const bool automatic = sb.bone_map == "auto";
  const BoneMap fixed_map = automatic ? BoneMap() : fixed_bone_map(sb.bone_map, skeleton);
  auto captions = captions_by_stem(sb.captions_csv);

  // Recordings are the clip names without their set, so a clip's Gestures/ and Gestures2/ versions share a split.
  std::vector<std::string> recordings;
  for (const auto& m : motions) recordings.push_back(fs::path(m).stem().string());
  DatasetWriter writer(options, "smartbody", recordings);
  SkeletonCache cache;
  std::set<std::string> described;  // skeletons whose retarget settings are in the notes already
  std::vector<ClipLabel> labels;
  std::map<std::string, Matrix> positions;
  for (const auto& file : motions) {
    writer.begin(file);
    writer.attempt(file, [&] {
      const SmartBodyMotion motion = read_smartbody_motion(file);
      const std::string skeleton_file = pick_skeleton(motion, skeleton_candidates(file, given_skeletons), cache);
      std::vector<std::string> ignored;
      const BvhFile bvh = smartbody_bvh(cache.get(skeleton_file), motion, &ignored);
      const BoneMap map = automatic ? choose_bone_map(bvh, skeleton) : fixed_map;
      const RetargetResult retargeted = retarget_bvh(bvh, skeleton, map, sb.retarget);

      const std::string stem = fs::path(file).stem().string(), set = set_of(file);
      const SourceLabel label = smartbody_label(stem, moving_hand(skeleton, retargeted.clip));
      DatasetClip clip;
      clip.id = dataset_clip_id(set.empty() ? stem : set + "_" + stem);
      clip.motion = dataset_motion_features(skeleton, retargeted.clip);
      clip.captions = captions.count(stem) ? captions[stem] : std::vector<std::string>{label.caption};
      const std::string id = clip.id, caption = clip.captions[0];
      Matrix joints;
      if (sb.positions) joints = decode_features(skeleton, clip.motion.cast<double>(), retargeted.clip.fps).positions;
      writer.add(stem, std::move(clip));
      if (sb.positions) positions[id] = std::move(joints);
      labels.push_back({id, options.source.empty() ? "smartbody" : options.source, label.raw, caption, file});

      if (described.insert(skeleton_file).second) {
        char remark[320];
        std::snprintf(remark, sizeof remark, "%s: map %s, %d SMPL-X joints mapped, units %s, %s up, pelvis %.2f m high, %.0f fps",
                      fs::path(skeleton_file).filename().string().c_str(), retargeted.bone_map.c_str(), retargeted.mapped_joints,
                      retargeted.units.c_str(), retargeted.source_up.c_str(), retargeted.source_height_m, retargeted.source_fps);
        writer.note(remark);
      }
      if (label.hand_corrected) writer.note(id + ": the name says the other hand, but the " + label.hand + " hand moves; captioned so");
      if (!label.known) writer.note(id + ": no phrasing for '" + label.gesture + "'; caption made from its words");
      if (!ignored.empty()) writer.note(id + ": " + std::to_string(ignored.size()) + " joints not in " + skeleton_file + " skipped");
    });
  }
  ConvertSummary summary = writer.finish();

  // Beside the dataset, now that it is in place: the decoded joints and the raw labels.
  write_clip_positions(options.output, positions, summary);
  write_clip_labels(options.output, labels, options.append);
  return summary;
}

}  // namespace ft
