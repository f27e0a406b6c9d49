// freetalker convert beat2 DIR | bvh FILES... | amass DIR --index index.csv [--texts texts/] | joints FILES...
//                   | smartbody FILES|DIR... | asf FILES|DIR...
//   common: --out DATASET [--append|--overwrite] [--seed 10] [--no-audio] [--caption TEXT] [--source TAG]
// Progress lines go to stderr; the summary (clips, minutes per split, skipped files with reasons) to stdout.
#include <cstdio>
#include <memory>

#include "commands.h"
#include "freetalker/data/convert_amass.h"
#include "freetalker/data/convert_asf.h"
#include "freetalker/data/convert_beat2.h"
#include "freetalker/data/convert_bvh.h"
#include "freetalker/data/convert_joints.h"
#include "freetalker/data/convert_smartbody.h"
#include "freetalker/data/joints_fit.h"

namespace ft::cli {
namespace {

struct CommonOptions {
  std::string output, source;
  std::uint64_t seed = 10;
  bool no_audio = false, append = false, overwrite = false;
  std::vector<std::string> captions;
  int min_frames = 2;
  bool strict = false;
};

void add_common(CLI::App* sub, CommonOptions& o) {
  sub->add_option("--out,-o", o.output, "dataset folder to write (dataset.json, motion/, audio/, stats/)")->required();
  sub->add_option("--source", o.source, "source tag of the clips (default: the converter's name)");
  sub->add_option("--seed", o.seed, "split seed (8:1:1 by recording)")->capture_default_str();
  sub->add_option("--caption", o.captions, "caption for clips that have none (repeatable; default: none = null text)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  sub->add_option("--min-frames", o.min_frames, "skip clips with fewer 20 fps rows")->capture_default_str();
  sub->add_flag("--no-audio", o.no_audio, "do not compute audio features even where a wav exists");
  sub->add_flag("--append", o.append, "add to an existing dataset (clips with the same id are replaced)");
  sub->add_flag("--overwrite", o.overwrite, "replace an existing dataset");
  sub->add_flag("--strict", o.strict, "refuse clips that fail the plausibility gate (default: keep them and warn)");
}

ConvertOptions to_options(const CommonOptions& o) {
  ConvertOptions options;
  options.output = o.output;
  options.source = o.source;
  options.split_seed = o.seed;
  options.audio = !o.no_audio;
  options.append = o.append;
  options.overwrite = o.overwrite;
  options.default_captions = o.captions;
  options.min_frames = o.min_frames;
  options.strict = o.strict;
  options.progress = [](const ConvertProgress& p) {
    if (!p.item.empty()) std::fprintf(stderr, "[%d/%d] %s\n", p.done + 1, p.total, p.item.c_str());
  };
  return options;
}

void report(const ConvertSummary& summary) { std::fputs(summary.text().c_str(), stdout); }

// The retargeting options `convert bvh` has, for the converters that go through the BVH retargeter.
void add_retarget_options(CLI::App* sub, std::string& map, RetargetConfig& retarget, const std::string& maps) {
  sub->add_option("--map", map, "bone map: " + maps + " or a map file (docs/DATASETS.md)")->capture_default_str();
  sub->add_option("--units", retarget.units, "file units: auto, m, cm, mm, inch, cmu")->capture_default_str();
  sub->add_option("--scale", retarget.metres_per_unit, "metres per file unit (overrides --units)");
  sub->add_option("--root-scale", retarget.root_scale,
                  "legs: scale the root path to SMPL-X's legs (feet stay planted); metres: keep the source's")
      ->capture_default_str();
}

// convert smartbody FILES|DIR...: .skm motions on .sk (or .bvh) skeletons, e.g. ../shared/data/smartbody.
void add_smartbody_command(CLI::App* convert) {
  struct Options : CommonOptions {
    std::vector<std::string> inputs;
    SmartBodyConvertOptions smartbody;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = convert->add_subcommand("smartbody", "SmartBody .skm motions (+ .sk/.bvh skeletons), retargeted to SMPL-X, captioned from their names");
  sub->add_option("inputs", opt->inputs, ".skm files or folders (searched recursively); .sk/.bvh files given here are the skeletons")
      ->required()
      ->check(CLI::ExistingPath);
  add_retarget_options(sub, opt->smartbody.bone_map, opt->smartbody.retarget, "auto (smartbody for .sk, best built-in for .bvh), a built-in name");
  sub->add_option("--skeleton", opt->smartbody.skeletons, "skeletons to choose from instead of those beside each motion and in ../skeletons/ (repeatable)")
      ->check(CLI::ExistingFile);
  sub->add_option("--captions", opt->smartbody.captions_csv, "CSV with 'file' and 'description' (or 'caption') columns, overriding the name-based captions")
      ->check(CLI::ExistingFile);
  sub->add_flag("--positions", opt->smartbody.positions, "also write positions/<id>.npy (T × 165 decoded joints) for contact sheets");
  add_common(sub, *opt);
  sub->callback([opt] { report(convert_smartbody(opt->inputs, opt->smartbody, to_options(*opt))); });
}

// convert asf FILES|DIR...: Acclaim ASF/AMC (HDM05, CMU), e.g. ../shared/data/hdm05.
void add_asf_command(CLI::App* convert) {
  struct Options : CommonOptions {
    std::vector<std::string> inputs;
    AsfConvertOptions asf;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = convert->add_subcommand("asf", "ASF/AMC motions (HDM05, CMU), retargeted to SMPL-X; HDM05 classes become captions");
  sub->add_option("inputs", opt->inputs, ".amc files or folders (searched recursively); .asf files given here are the skeletons")
      ->required()
      ->check(CLI::ExistingPath);
  add_retarget_options(sub, opt->asf.bone_map, opt->asf.retarget, "auto (asf for CMU/HDM05 names), a built-in name");
  sub->add_option("--skeleton", opt->asf.skeletons, ".asf skeleton to choose from (repeatable; default: beside the AMC, ../asf/, the parent folder)")
      ->check(CLI::ExistingFile);
  sub->add_option("--fps", opt->asf.fps, "frame rate of AMC files whose name does not give one")->capture_default_str();
  sub->add_option("--captions", opt->asf.captions_csv, "CSV with 'file' and 'description' (or 'caption') columns, overriding HDM05's class captions")
      ->check(CLI::ExistingFile);
  sub->add_flag("--positions", opt->asf.positions, "also write positions/<id>.npy (T × 165 decoded joints) for contact sheets");
  add_common(sub, *opt);
  sub->callback([opt] { report(convert_asf(opt->inputs, opt->asf, to_options(*opt))); });
}

}  // namespace

void add_convert_command(CLI::App& app) {
  CLI::App* convert = app.add_subcommand("convert", "Convert a motion dataset into the training-dataset format");
  convert->require_subcommand(1);

  {
    struct Options : CommonOptions {
      std::string dir;
    };
    auto opt = std::make_shared<Options>();
    CLI::App* sub = convert->add_subcommand("beat2", "BEAT2: smplxflame_30/*.npz + wave16k/*.wav [+ textgrid/] (or all in one folder)");
    sub->add_option("dir", opt->dir, "BEAT2 folder")->required()->check(CLI::ExistingDirectory);
    add_common(sub, *opt);
    sub->callback([opt] { report(convert_beat2(opt->dir, to_options(*opt))); });
  }
  {
    struct Options : CommonOptions {
      std::vector<std::string> files;
      BvhConvertOptions bvh;
    };
    auto opt = std::make_shared<Options>();
    CLI::App* sub = convert->add_subcommand("bvh", "BVH files of any humanoid rig, retargeted to SMPL-X");
    sub->add_option("files", opt->files, "BVH files")->required()->check(CLI::ExistingFile);
    sub->add_option("--map", opt->bvh.bone_map, "bone map: auto, a built-in name (assets/bone_maps/) or a map file (docs/DATASETS.md)")
        ->capture_default_str();
    sub->add_option("--units", opt->bvh.retarget.units, "file units: auto, m, cm, mm, inch, cmu")->capture_default_str();
    sub->add_option("--scale", opt->bvh.retarget.metres_per_unit, "metres per file unit (overrides --units)");
    sub->add_option("--root-scale", opt->bvh.retarget.root_scale,
                    "legs: scale the root path to SMPL-X's legs (feet stay planted); metres: keep the source's")
        ->capture_default_str();
    sub->add_option("--captions", opt->bvh.captions_csv, "CSV with 'file' and 'description' (or 'caption') columns")
        ->check(CLI::ExistingFile);
    sub->add_option("--audio-dir", opt->bvh.audio_dir, "folder with <stem>.wav files (besides each BVH's own folder)");
    sub->add_option("--trim", opt->bvh.trim, "auto: cut held T-pose/rest-pose frames at both ends; none")
        ->check(CLI::IsMember({"auto", "none"}))
        ->capture_default_str();
    sub->add_flag("--positions", opt->bvh.positions, "also write positions/<id>.npy (T × 165 decoded joints) for contact sheets");
    add_common(sub, *opt);
    sub->callback([opt] { report(convert_bvh(opt->files, opt->bvh, to_options(*opt))); });
  }
  {
    struct Options : CommonOptions {
      std::string dir;
      AmassConvertOptions amass;
    };
    auto opt = std::make_shared<Options>();
    CLI::App* sub = convert->add_subcommand("amass", "AMASS SMPL-X npz (Z-up, any fps), optionally cut and captioned by HumanML3D's index.csv + texts/");
    sub->add_option("dir", opt->dir, "AMASS SMPL-X folder (DATASET/SUBJECT/*_stageii.npz)")->required()->check(CLI::ExistingDirectory);
    sub->add_option("--index", opt->amass.index_csv, "HumanML3D index.csv (without it: one clip per npz, no captions)")
        ->check(CLI::ExistingFile);
    sub->add_option("--texts", opt->amass.texts_dir, "HumanML3D texts/ folder (<new_name>.txt captions)")->check(CLI::ExistingDirectory);
    sub->add_flag("!--no-trims", opt->amass.humanml3d_trims, "do not apply HumanML3D's per-dataset head trims");
    add_common(sub, *opt);
    sub->callback([opt] { report(convert_amass(opt->dir, opt->amass, to_options(*opt))); });
  }
  {
    struct Options : CommonOptions {
      std::vector<std::string> files;
      JointsConvertOptions joints;
    };
    auto opt = std::make_shared<Options>();
    CLI::App* sub = convert->add_subcommand("joints", "3D joint positions (HumanML3D new_joints .npy, T×22×3, Y up, 20 fps) fitted to SMPL-X");
    sub->add_option("files", opt->files, ".npy joint files")->required()->check(CLI::ExistingFile);
    sub->add_option("--fps", opt->joints.fps, "frame rate of the files")->capture_default_str();
    sub->add_option("--iterations", opt->joints.fit.iterations, "Gauss–Newton iterations per frame")->capture_default_str();
    add_common(sub, *opt);
    sub->callback([opt] { report(convert_joints(opt->files, opt->joints, to_options(*opt))); });
  }
  add_smartbody_command(convert);
  add_asf_command(convert);
}

}  // namespace ft::cli
