// ASF/AMC motions → SMPL-X by the BVH retargeter → training dataset (convert_asf.h).
#include "freetalker/data/convert_asf.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>

#include "freetalker/base/error.h"
#include "freetalker/data/source_labels.h"
#include "freetalker/io/asf_amc.h"
#include "freetalker/motion/motion_features.h"

namespace ft {
namespace fs = std::filesystem;

namespace {

void gather_inputs(const std::vector<std::string>& inputs, std::vector<std::string>& motions, std::vector<std::string>& skeletons) {
  for (const auto& input : inputs) {
    const std::string ext = fs::path(input).extension().string();
    if (fs::is_directory(input)) {
      for (const auto& entry : fs::recursive_directory_iterator(input))
        if (entry.is_regular_file() && entry.path().extension() == ".amc") motions.push_back(entry.path().string());
    } else if (ext == ".asf") {
      skeletons.push_back(input);
    } else if (ext == ".amc") {
      motions.push_back(input);
    } else {
      throw Error("convert asf: '" + input + "' is not a folder, an .amc motion or an .asf skeleton");
    }
  }
  std::sort(motions.begin(), motions.end());
  motions.erase(std::unique(motions.begin(), motions.end()), motions.end());
}

// The ASF of an AMC: among the given skeletons, else those beside it, in ../asf/ and in the parent
// folder, the longest stem that prefixes the AMC's stem up to a '_'; the only candidate otherwise.
std::string pick_skeleton(const fs::path& amc, const std::vector<std::string>& given) {
  std::vector<std::string> candidates = given;
  if (candidates.empty())
    for (const fs::path& folder : {amc.parent_path(), amc.parent_path().parent_path() / "asf", amc.parent_path().parent_path()})
      if (fs::is_directory(folder))
        for (const auto& entry : fs::directory_iterator(folder))
          if (entry.is_regular_file() && entry.path().extension() == ".asf") candidates.push_back(entry.path().string());
  std::sort(candidates.begin(), candidates.end());
  candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
  const std::string stem = amc.stem().string();
  std::string best;
  for (const auto& c : candidates) {
    const std::string s = fs::path(c).stem().string();
    const bool prefix = stem.rfind(s, 0) == 0 && (stem.size() == s.size() || stem[s.size()] == '_');
    if (prefix && s.size() > fs::path(best).stem().string().size()) best = c;
  }
  if (best.empty() && candidates.size() == 1) best = candidates[0];
  if (best.empty())
    throw Error("no .asf skeleton named like this motion (looked at " + std::to_string(candidates.size()) +
                " beside it, in ../asf/ and the parent folder; pass one with --skeleton)");
  return best;
}

// HDM05 names end in the frame rate (HDM_bd_squat1Reps_001_120); other files take `fallback`.
double fps_of(const std::string& stem, double fallback) {
  if (stem.rfind("HDM_", 0) != 0) return fallback;
  const std::string last = stem.substr(stem.rfind('_') + 1);
  const double fps = std::atof(last.c_str());
  return last.find_first_not_of("0123456789") == std::string::npos && fps >= 10 && fps <= 1000 ? fps : fallback;
}

BoneMap fixed_bone_map(const std::string& name, const Skeleton& skeleton) {
  const auto names = BoneMap::builtin_names();
  return std::find(names.begin(), names.end(), name) != names.end() ? BoneMap::builtin(name, skeleton) : BoneMap::load(name, skeleton);
}

}  // namespace

ConvertSummary convert_asf(const std::vector<std::string>& inputs, const AsfConvertOptions& asf_options, const ConvertOptions& options) {
  RetargetConfig retarget = asf_options.retarget;
  if (retarget.units == "auto" && retarget.metres_per_unit <= 0) retarget.metres_per_unit = 1.0;  // the reader gives metres
  retarget.validate();
  if (!(asf_options.fps > 0)) throw Error("convert asf: fps must be positive");
  std::vector<std::string> motions, given_skeletons;
  gather_inputs(inputs, motions, given_skeletons);
  if (motions.empty()) throw Error("convert asf: no .amc motions in the inputs");
  const Skeleton skeleton = Skeleton::smplx_neutral();
  const bool automatic = asf_options.bone_map == "auto";
  const BoneMap fixed_map = automatic ? BoneMap() : fixed_bone_map(asf_options.bone_map, skeleton);
  auto captions = captions_by_stem(asf_options.captions_csv);

  std::vector<std::string> recordings;
  for (const auto& m : motions) recordings.push_back(fs::path(m).stem().string());
  DatasetWriter writer(options, "asf", recordings);
  std::map<std::string, AsfSkeleton> skeletons;
  std::set<std::string> described;
  std::vector<ClipLabel> labels;
  std::map<std::string, Matrix> positions;
  for (const auto& file : motions) {
    writer.begin(file);
    writer.attempt(file, [&] {
      const std::string stem = fs::path(file).stem().string();
      const std::string asf_file = pick_skeleton(file, given_skeletons);
      if (!skeletons.count(asf_file)) skeletons.emplace(asf_file, read_asf(asf_file));
      const AsfSkeleton& asf = skeletons.at(asf_file);
      const double fps = fps_of(stem, asf_options.fps);
      const BvhFile bvh = asf_amc_bvh(asf, read_amc(file, asf), fps);
      const BoneMap map = automatic ? choose_bone_map(bvh, skeleton) : fixed_map;
      const RetargetResult retargeted = retarget_bvh(bvh, skeleton, map, retarget);

      const bool hdm05 = stem.rfind("HDM_", 0) == 0;
      SourceLabel label;
      if (hdm05) label = hdm05_label(stem);
      else label.raw = label.gesture = stem;
      DatasetClip clip;
      clip.id = dataset_clip_id(stem);
      clip.motion = dataset_motion_features(skeleton, retargeted.clip);
      if (captions.count(stem)) clip.captions = captions[stem];
      else if (hdm05) clip.captions = {label.caption};
      const std::string id = clip.id, caption = clip.captions.empty() ? std::string() : clip.captions[0];
      Matrix joints;
      if (asf_options.positions) joints = decode_features(skeleton, clip.motion.cast<double>(), retargeted.clip.fps).positions;
      writer.add(stem, std::move(clip));
      if (asf_options.positions) positions[id] = std::move(joints);
      labels.push_back({id, options.source.empty() ? "asf" : options.source, label.raw, caption, file});

      if (described.insert(asf_file).second) {
        char remark[320];
        std::snprintf(remark, sizeof remark, "%s: map %s, %d SMPL-X joints mapped, %s up, pelvis %.2f m high, root scale %.3f, %.0f fps",
                      fs::path(asf_file).filename().string().c_str(), retargeted.bone_map.c_str(), retargeted.mapped_joints,
                      retargeted.source_up.c_str(), retargeted.source_height_m, retargeted.root_scale, retargeted.source_fps);
        writer.note(remark);
      }
      if (hdm05 && !label.known) writer.note(id + ": no phrasing for HDM05 class '" + label.raw + "'; caption made from its words");
    });
  }
  ConvertSummary summary = writer.finish();

  // Beside the dataset, now that it is in place: the decoded joints and the raw labels.
  write_clip_positions(options.output, positions, summary);
  write_clip_labels(options.output, labels, options.append);
  return summary;
}

}  // namespace ft
