// freetalker info FILE — what a motion, feature, skeleton or BVH file holds.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "commands.h"
#include "freetalker/base/constants.h"
#include "freetalker/base/error.h"
#include "freetalker/conditions/audio_features.h"
#include "freetalker/io/bvh.h"
#include "freetalker/io/npy.h"
#include "freetalker/io/smplx_npz.h"
#include "freetalker/motion/humanml3d.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/motion/world_frame.h"
#include "info_model.h"

namespace ft::cli {
namespace {

void print_array_summary(const std::string& label, const NpyArray& a) {
  std::printf("  %-20s %-12s %s", label.c_str(), describe_shape(a.shape).c_str(), npy_dtype_name(a.dtype).c_str());
  if (a.is_text()) {
    std::printf("  '%s'", a.text.c_str());
  } else if (!a.values.empty()) {
    double lo = a.values[0], hi = a.values[0], sum = 0;
    for (double v : a.values) lo = std::min(lo, v), hi = std::max(hi, v), sum += v;
    std::printf("  min %.4g max %.4g mean %.4g", lo, hi, sum / a.values.size());
  }
  std::printf("\n");
}

void info_npy(const std::string& path) {
  const NpyArray a = read_npy(path);
  std::printf("%s: NumPy array\n", path.c_str());
  print_array_summary("data", a);
  if (a.shape.size() == 2 && a.shape[1] == FeatureLayout::kDim)
    std::printf("  FreeTalker 659-d motion features: %zu rows = %.2f s at 20 fps (%zu source frames)\n", a.shape[0],
                a.shape[0] / double(kModelFps), a.shape[0] + 1);
  else if (a.shape.size() == 2 && a.shape[1] == kHumanML3DDim)
    std::printf("  HumanML3D 263-d motion vectors: %zu rows = %.2f s at 20 fps\n", a.shape[0], a.shape[0] / double(kModelFps));
  else if (a.shape.size() == 2 && a.shape[1] == kAudioFeatureDim)
    std::printf("  FreeTalker 1133-d audio features: %zu rows = %.2f s at 20 fps\n", a.shape[0], a.shape[0] / double(kModelFps));
  else if (a.shape.size() == 3 && a.shape[2] == 3)
    std::printf("  joint positions: %zu frames × %zu joints\n", a.shape[0], a.shape[1]);
}

void info_npz(const std::string& path) {
  const NpzFile z = read_npz(path);
  std::printf("%s: NumPy archive, %zu members\n", path.c_str(), z.size());
  for (const auto& [key, a] : z) print_array_summary(key, a);
  if (z.count("poses")) {
    const SmplxMotion m = smplx_motion_from_npz(z, path);
    const Skeleton skeleton = Skeleton::smplx_neutral();
    std::string up = "unknown";
    try {
      up = up_axis_name(detect_up_axis(skeleton, m.clip));
    } catch (const Error&) {
    }
    std::printf("  SMPL-X motion: %d frames at %.6g fps = %.2f s, %s up (by FK), gender %s, %zu betas\n",
                m.clip.frames(), m.clip.fps, m.clip.duration(), up.c_str(), m.gender.c_str(), m.betas.size());
  }
}

void info_bvh(const std::string& path) {
  const BvhFile b = read_bvh(path);
  std::printf("%s: BVH, %zu joints, %d channels, %d frames at %.6g fps = %.2f s\n", path.c_str(), b.joints.size(),
              b.num_channels(), b.num_frames(), 1.0 / b.frame_time, b.num_frames() * b.frame_time);
  std::string names;
  for (std::size_t j = 0; j < b.joints.size() && j < 12; ++j) names += (j ? ", " : "") + b.joints[j].name;
  if (b.joints.size() > 12) names += ", ...";
  std::printf("  joints: %s\n", names.c_str());
  int matched = 0;
  for (const auto& name : Skeleton::smplx_neutral().names) matched += b.index_of(name) >= 0;
  if (matched == kSmplxJoints) std::printf("  SMPL-X skeleton: all 55 joint names present\n");
}

}  // namespace

void add_info_command(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  CLI::App* sub = app.add_subcommand("info", "Print what a file holds (.npy features, .npz motion, .bvh, .ftm model)");
  sub->add_option("file", *path, "file to describe")->required()->check(CLI::ExistingFile);
  sub->callback([path] {
    const std::string ext = std::filesystem::path(*path).extension().string();
    if (ext == ".npy") return info_npy(*path);
    if (ext == ".npz") return info_npz(*path);
    if (ext == ".bvh") return info_bvh(*path);
#ifdef FT_HAVE_ENGINE
    if (ext == ".ftm") return info_model(*path);
#else
    if (ext == ".ftm") throw Error(*path + ": this freetalker was built without libtorch; it cannot read model files");
#endif
    throw Error(*path + ": unknown file type '" + ext + "' (info knows .npy, .npz, .bvh, .ftm)");
  });
}

}  // namespace ft::cli
