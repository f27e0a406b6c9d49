// freetalker features IN.(npz|bvh) --out feats.npy [--fps 20] [--up auto|y|z] [--float64]
#include <cstdio>
#include <memory>

#include "commands.h"
#include "freetalker/base/constants.h"
#include "freetalker/io/motion_input.h"
#include "freetalker/io/npy.h"
#include "freetalker/motion/motion_features.h"
#include "output_set.h"

namespace ft::cli {

void add_features_command(CLI::App& app) {
  struct Options {
    std::string input, output, up = "auto";
    double fps = kModelFps;
    bool float64 = false;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("features", "Encode a SMPL-X motion into the 659-d feature matrix (T−1 rows)");
  sub->add_option("input", opt->input, "SMPL-X motion: AMASS/BEAT2 .npz or a SMPL-X .bvh")->required()->check(CLI::ExistingFile);
  sub->add_option("--out,-o", opt->output, "output .npy, (T−1) × 659")->required();
  sub->add_option("--fps", opt->fps, "rate to resample to before encoding (the model uses 20)")->capture_default_str();
  sub->add_option("--up", opt->up, "up axis of the input: auto (by FK), y or z")->capture_default_str();
  sub->add_flag("--float64", opt->float64, "write float64 instead of float32");
  sub->callback([opt] {
    OutputSet outputs({opt->input});
    outputs.add(opt->output, {".npy"}, "--out");
    const Skeleton skeleton = Skeleton::smplx_neutral();
    const MotionInput motion = load_motion(opt->input, skeleton, opt->up);
    const MotionClip clip = resample(motion.clip, opt->fps);
    const Matrix features = encode_features(skeleton, clip);
    outputs.write_all([&](const std::string&, const std::string& temporary) {
      write_npy(temporary, NpyArray::from_matrix(features, opt->float64 ? NpyDType::f64 : NpyDType::f32));
    });
    std::printf("%s: %d frames at %.6g fps (%s up) -> %s: %ld × %ld features\n", opt->input.c_str(),
                motion.clip.frames(), motion.clip.fps, motion.up_axis.c_str(), opt->output.c_str(),
                long(features.rows()), long(features.cols()));
  });
}

}  // namespace ft::cli
