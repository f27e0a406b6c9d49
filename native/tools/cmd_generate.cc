// freetalker generate TIMELINE.json --out OUT.(npz|bvh|json) [--out …] [--model M] [--steps N] [--seed S]
//   [--method ddpm|ddim] [--batch B] [--threads N] [--device cpu|cuda|auto] [--first-take-only] [-q]
// A timeline of text/speech segments → one motion (DESIGN §9). Progress on stderr; Ctrl-C stops cleanly
// (nothing is written) with exit code 130.
#ifdef FT_HAVE_ENGINE

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "commands.h"
#include "freetalker/base/error.h"
#include "freetalker/engine/generate.h"
#include "freetalker/io/bvh.h"
#include "freetalker/io/npy.h"
#include "freetalker/io/smplx_npz.h"
#include "freetalker/motion/skeleton.h"
#include "freetalker/timeline/timeline.h"
#include "interrupt.h"

namespace ft::cli {
namespace {

std::string extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

void write_outputs(const std::vector<std::string>& outputs, const GeneratedMotion& m) {
  for (const std::string& out : outputs) {
    const std::string ext = extension(out);
    if (ext == ".npz") {
      SmplxMotion motion;
      motion.clip = m.clip;
      NpzFile file = smplx_npz_members(motion, out);
      const auto frames = size_t(m.clip.frames());
      file["joints"] = NpyArray::from_values({frames, 55, 3}, std::vector<double>(m.positions.data(), m.positions.data() + m.positions.size()),
                                             NpyDType::f32);
      file["segment"] = NpyArray::from_values({frames}, std::vector<double>(m.frame_segment.begin(), m.frame_segment.end()),
                                              NpyDType::i32);
      write_npz(out, file, /*compress=*/true);
    } else if (ext == ".bvh") {
      write_smplx_bvh(out, Skeleton::smplx_neutral(), m.clip);
    } else {
      const std::string temporary = out + ".tmp";
      {
        std::ofstream f(temporary);
        if (!(f << m.report.dump(2) << "\n").flush()) throw Error(out + ": cannot write");
      }
      std::filesystem::rename(temporary, out);
    }
  }
}

}  // namespace

void add_generate_command(CLI::App& app) {
  struct Options {
    std::string timeline;
    std::vector<std::string> outputs;
    GenerateConfig config;
    std::int64_t seed = -1;
    bool first_take_only = false, quiet = false;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("generate", "Generate one motion for a timeline of text/speech segments (docs/TIMELINE.md)");
  sub->add_option("timeline", opt->timeline, "timeline JSON")->required()->check(CLI::ExistingFile);
  sub->add_option("--out,-o", opt->outputs,
                  "output file(s): .npz (AMASS layout + joints + per-frame segment), .bvh (SMPL-X), .json (report)")
      ->required();
  sub->add_option("--model,-m", opt->config.model, "model file (.ftm); default: the bundled model");
  sub->add_option("--steps", opt->config.steps, "denoising steps (50 = draft, 1000 = the full chain)")->capture_default_str();
  sub->add_option("--method", opt->config.method, "ddpm or ddim")->check(CLI::IsMember({"ddpm", "ddim"}))->capture_default_str();
  sub->add_option("--seed", opt->seed, "overrides the timeline's seed");
  sub->add_option("--batch", opt->config.max_batch, "clips per batched forward (memory)")->capture_default_str();
  sub->add_option("--threads", opt->config.threads, "CPU threads (0 = all cores)")->capture_default_str();
  sub->add_option("--device", opt->config.device, "cpu, cuda or auto")->capture_default_str();
  sub->add_flag("--first-take-only", opt->first_take_only, "skip DoubleTake's second take (faster, rougher seams)");
  sub->add_flag("--quiet,-q", opt->quiet, "no progress on stderr");
  sub->callback([opt] {
    for (const std::string& out : opt->outputs) {
      const std::string ext = extension(out);
      if (ext != ".npz" && ext != ".bvh" && ext != ".json") throw Error(out + ": output must end in .npz, .bvh or .json");
    }
    if (opt->seed >= 0) opt->config.seed = std::uint64_t(opt->seed);
    opt->config.second_take = !opt->first_take_only;
    const Timeline timeline = load_timeline(opt->timeline);
    int last_percent = -1;
    const auto progress = [&](const GenerateProgress& p) {
      if (opt->quiet) return;
      const int percent = int(p.fraction * 100);
      if (percent == last_percent && p.stage != "done") return;
      last_percent = percent;
      if (p.steps > 0)
        std::fprintf(stderr, "\r%-12s batch %d/%d step %3d/%-4d %3d%%", p.stage.c_str(), p.batch, p.batches, p.step, p.steps, percent);
      else
        std::fprintf(stderr, "\r%-12s %38d%%", p.stage.c_str(), percent);
      if (p.stage == "done") std::fprintf(stderr, "\n");
    };
    GeneratedMotion motion;
    try {
      const InterruptScope ctrl_c("stopping after this step");
      motion = generate(timeline, opt->config, progress, ctrl_c.flag());
    } catch (const Cancelled&) {
      std::fprintf(stderr, "freetalker: generation cancelled; nothing written\n");
      throw CLI::RuntimeError(130);
    }
    write_outputs(opt->outputs, motion);
    std::printf("%s: %d frames at %g fps (%.2f s) from %zu segments, %zu clips, %d steps in %.1f s -> %s\n",
                opt->timeline.c_str(), motion.clip.frames(), motion.fps, motion.clip.frames() / motion.fps,
                timeline.segments.size(), motion.report["clips"].size(), int(motion.report["steps"]),
                double(motion.report["seconds"]["total"]), [&] {
                  std::string all;
                  for (const auto& o : opt->outputs) all += (all.empty() ? "" : ", ") + o;
                  return all;
                }().c_str());
    for (const auto& note : motion.report["notes"]) std::printf("  note: %s\n", note.get<std::string>().c_str());
    for (const auto& seg : motion.report["segments"])
      if (seg.contains("unknown_words") && !seg["unknown_words"].empty())
        std::printf("  segment %d: unknown words: %s\n", int(seg["index"]), seg["unknown_words"].dump().c_str());
  });
}

}  // namespace ft::cli

#endif  // FT_HAVE_ENGINE
