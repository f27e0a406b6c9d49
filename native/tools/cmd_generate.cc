// freetalker generate TIMELINE.json --out OUT.(npz|bvh|json) [--out …] [--model M] [--steps N] [--seed S]
//   [--method ddpm|ddim] [--eta E] [--smoothing S] [--speech-guidance S] [--foot-planting on|off] [--batch B] [--threads N] [--device cpu|cuda|auto] [--first-take-only] [-q]
//   [--base EARLIER.npz --regenerate 1[,2…]]
// A timeline of text/speech segments → one motion (DESIGN §9). Progress on stderr; Ctrl-C stops cleanly
// (nothing is written) with exit code 130. With --base, only the listed segments are sampled again
// (engine/regenerate.h) and the npz keeps the base's rows verbatim everywhere else.
#ifdef FT_HAVE_ENGINE

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <system_error>

#include "commands.h"
#include "freetalker/base/error.h"
#include "freetalker/engine/generate.h"
#include "freetalker/engine/regenerate.h"
#include "freetalker/timeline/segment_label.h"
#include "freetalker/io/bvh.h"
#include "freetalker/io/npy.h"
#include "freetalker/io/smplx_npz.h"
#include "freetalker/motion/skeleton.h"
#include "freetalker/timeline/timeline.h"
#include "freetalker/base/assets.h"
#include "freetalker/base/seeds.h"
#include "interrupt.h"
#include "motion_spool.h"
#include "output_set.h"

namespace ft::cli {
namespace {

// An earlier generate's npz as a regeneration's base: the archive itself (its rows are copied back
// verbatim) and the motion it holds.
struct BaseFile {
  NpzFile file;
  GeneratedMotion motion;
};

BaseFile read_base(const std::string& path) {
  BaseFile b;
  b.file = read_npz(path);
  if (!b.file.count("features"))
    throw Error(path + ": no 'features' member (the model-rate rows a regeneration starts from); write the base with "
                       "this version's generate");
  b.motion.clip = smplx_motion_from_npz(b.file, path).clip;
  b.motion.fps = b.motion.clip.fps;
  const NpyArray& joints = npz_member(b.file, "joints", path);
  if (joints.values.size() != size_t(b.motion.clip.frames()) * 165)
    throw Error(path + ": 'joints' is " + describe_shape(joints.shape) + ", expected frames × 55 × 3");
  b.motion.positions = Eigen::Map<const Matrix>(joints.values.data(), b.motion.clip.frames(), 165);
  const NpyArray& features = b.file.at("features");
  if (features.shape.size() != 2 || features.shape[1] != 659)
    throw Error(path + ": 'features' is " + describe_shape(features.shape) + ", expected rows × 659");
  b.motion.features = features.matrix().cast<float>();
  const NpyArray& segment = npz_member(b.file, "segment", path);
  b.motion.frame_segment.assign(segment.values.begin(), segment.values.end());
  return b;
}

// --regenerate's segment numbers (from 1, as messages give them) → positions in the timeline's list.
std::vector<int> positions_of(const std::vector<int>& numbers) {
  std::vector<int> positions;
  for (int n : numbers) positions.push_back(n - 1);
  return positions;
}

// "segment 2" or "segments 1, 3" for report positions.
std::string labels_of(const nlohmann::json& positions) {
  std::string out;
  for (const auto& p : positions) out += (out.empty() ? "" : ", ") + std::to_string(p.get<int>() + 1);
  return (positions.size() == 1 ? "segment " : "segments ") + out;
}

// The base archive's values of `key` for every frame outside the regenerated spans, so those rows of the
// new npz are the base's bytes and not a round trip through rotations.
void keep_base_rows(NpyArray& member, const NpyArray& base, const nlohmann::json& spans) {
  const size_t frames = member.shape.at(0), stride = frames ? member.values.size() / frames : 0;
  std::vector<bool> changed(frames, false);
  for (const auto& s : spans)
    for (size_t f = s["frames"][0].get<size_t>(); f < s["frames"][1].get<size_t>() && f < frames; ++f) changed[f] = true;
  for (size_t f = 0; f < frames; ++f)
    if (!changed[f]) std::copy_n(base.values.begin() + long(f * stride), stride, member.values.begin() + long(f * stride));
}

// One output: AMASS-layout npz (+ joints, per-frame segment, model-rate features), SMPL-X BVH, or the JSON
// report.
void write_output(const std::string& target, const std::string& temporary, const GeneratedMotion& m, const BaseFile* base) {
  const std::string ext = lower_extension(target);
  if (ext == ".npz") {
    SmplxMotion motion;
    motion.clip = m.clip;
    NpzFile file = smplx_npz_members(motion, target);
    const auto frames = size_t(m.clip.frames());
    file["joints"] = NpyArray::from_values({frames, 55, 3}, std::vector<double>(m.positions.data(), m.positions.data() + m.positions.size()),
                                           NpyDType::f32);
    file["segment"] = NpyArray::from_values({frames}, std::vector<double>(m.frame_segment.begin(), m.frame_segment.end()),
                                            NpyDType::i32);
    file["features"] = NpyArray::from_matrix(m.features.cast<double>(), NpyDType::f32);
    if (base)
      for (const char* key : {"poses", "trans", "joints"})
        keep_base_rows(file[key], base->file.at(key), m.report["regenerated"]["spans"]);
    write_npz(temporary, file, /*compress=*/true);
  } else if (ext == ".bvh") {
    write_smplx_bvh(temporary, Skeleton::smplx_neutral(), m.clip);
  } else {
    std::ofstream f(temporary);
    if (!(f << m.report.dump(2) << "\n").flush())
      throw Error(target + ": cannot write (" + std::error_code(errno, std::generic_category()).message() + ")");
  }
}

// The outputs of `options` include one ending in `extension`.
template <typename Options>
bool any_output(const Options& options, const std::string& extension) {
  for (const std::string& out : options.outputs)
    if (lower_extension(out) == extension) return true;
  return false;
}

// Every file generate() reads: the timeline, the model and each segment's audio.
std::vector<std::string> generate_inputs(const std::string& timeline_path, const Timeline& timeline, const GenerateConfig& config) {
  std::vector<std::string> inputs = {timeline_path, config.model.empty() ? default_model_path() : config.model};
  for (const auto& segment : timeline.segments)
    if (!segment.audio.empty()) inputs.push_back(segment.audio);
  return inputs;
}

}  // namespace

void add_generate_command(CLI::App& app) {
  struct Options {
    std::string timeline;
    std::vector<std::string> outputs;
    GenerateConfig config;
    std::optional<std::uint64_t> seed;
    bool first_take_only = false, quiet = false;
    std::string base;
    std::vector<int> regenerate;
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
  sub->add_option("--eta", opt->config.eta, "DDIM's stochasticity, 0 (deterministic) to 1 (DDPM's variance)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  sub->add_option("--smoothing", opt->config.smoothing, "σ in model frames (20 fps) of a Gaussian over the finished motion (0 = off)")
      ->capture_default_str();
  sub->add_option("--speech-smoothing", opt->config.speech_smoothing,
                  "σ in model frames of a Gaussian over the frames with speech only (0 = off; docs/CONDITIONS.md)")
      ->capture_default_str();
  sub->add_option("--speech-guidance", opt->config.speech_guidance,
                  "strength of what speech adds to the motion (1 = off, > 1 larger gestures; docs/CONDITIONS.md)")
      ->capture_default_str();
  sub->add_option("--speech-guidance-from", opt->config.speech_guidance_from,
                  "speech guidance only at network timesteps ≥ this (0 = every step)")
      ->capture_default_str();
  sub->add_option("--text-guidance-from", opt->config.text_guidance_from,
                  "a segment's γ above 1 only at network timesteps ≥ this, 1 below (0 = every step; docs/MODEL.md)")
      ->capture_default_str();
  sub->add_option("--foot-planting", opt->config.foot_planting,
                  "on: a foot on the floor does not slide, the body moves over it (off: the model's root path as sampled)")
      ->capture_default_str();
  sub->add_option("--seed", opt->seed, "overrides the timeline's seed, in [0, 2^63)")
      ->check(CLI::Range(std::uint64_t(0), kMaxSeed));
  sub->add_option("--batch", opt->config.max_batch, "clips per batched forward (memory)")->capture_default_str();
  sub->add_option("--threads", opt->config.threads, "CPU threads (0 = all cores)")->capture_default_str();
  sub->add_option("--device", opt->config.device, "cpu, cuda or auto")->capture_default_str();
  sub->add_flag("--first-take-only", opt->first_take_only, "skip DoubleTake's second take (faster, rougher seams)");
  sub->add_flag("--quiet,-q", opt->quiet, "no progress on stderr");
  sub->add_option("--base", opt->base, "an earlier generate's .npz: keep it, sampling only the --regenerate segments again")
      ->check(CLI::ExistingFile);
  sub->add_option("--regenerate", opt->regenerate,
                  "the segments to sample again, numbered as messages number them (1 = the timeline's first)")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  sub->callback([opt] {
    if (opt->seed) opt->config.seed = *opt->seed;
    opt->config.second_take = !opt->first_take_only;
    if (opt->base.empty() != opt->regenerate.empty()) throw CLI::ValidationError("--base and --regenerate go together");
    const Timeline timeline = load_timeline(opt->timeline);
    for (int n : opt->regenerate)
      if (n > int(timeline.segments.size()))
        throw CLI::ValidationError("--regenerate " + std::to_string(n) + ": " + opt->timeline + " has " +
                                   std::to_string(timeline.segments.size()) + " segments (1–" +
                                   std::to_string(timeline.segments.size()) + ")");
    // Checked before any work: a typo in a folder must not cost the whole run.
    std::vector<std::string> inputs = generate_inputs(opt->timeline, timeline, opt->config);
    if (!opt->base.empty()) inputs.push_back(opt->base);
    OutputSet outputs(inputs);
    for (const std::string& out : opt->outputs) outputs.add(out, {".npz", ".bvh", ".json"}, "--out");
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
    std::optional<BaseFile> base;
    if (!opt->base.empty()) base = read_base(opt->base);
    // A new take streams its npz and BVH through spool files (memory flat however long the talk); a
    // regenerated one keeps the base's rows verbatim, in memory.
    std::optional<MotionSpool> spool;
    if (!base && !outputs.empty()) spool.emplace(outputs.paths().front(), any_output(*opt, ".npz"), any_output(*opt, ".bvh"));
    const std::optional<MotionSink> sink = spool ? std::optional<MotionSink>(spool->sink()) : std::nullopt;
    GeneratedMotion motion;
    try {
      const InterruptScope ctrl_c("stopping after this step");
      if (base) motion = regenerate(timeline, opt->config, base->motion, positions_of(opt->regenerate), progress, ctrl_c.flag());
      else motion = generate(timeline, opt->config, progress, ctrl_c.flag(), sink ? &*sink : nullptr);
    } catch (const Cancelled&) {
      std::fprintf(stderr, "freetalker: generation cancelled; nothing written\n");
      throw CLI::RuntimeError(130);
    }
    outputs.write_all([&](const std::string& target, const std::string& temporary) {
      const std::string ext = lower_extension(target);
      if (spool && ext == ".npz") spool->write_npz(temporary, motion);
      else if (spool && ext == ".bvh") spool->write_bvh(temporary);
      else write_output(target, temporary, motion, base ? &*base : nullptr);
    });
    const int frames = timeline.output_frames();
    std::printf("%s: %d frames at %g fps (%.2f s) from %zu segments, %zu clips, %d steps in %.1f s -> %s\n",
                opt->timeline.c_str(), frames, motion.fps, frames / motion.fps,
                timeline.segments.size(), motion.report["clips"].size(), int(motion.report["steps"]),
                double(motion.report["seconds"]["total"]), [&] {
                  std::string all;
                  for (const auto& o : opt->outputs) all += (all.empty() ? "" : ", ") + o;
                  return all;
                }().c_str());
    if (base)
      for (const auto& span : motion.report["regenerated"]["spans"])
        std::printf("  regenerated %s: frames %d-%d changed, the rest is %s's\n",
                    labels_of(motion.report["regenerated"]["segments"]).c_str(), int(span["frames"][0]),
                    int(span["frames"][1]), opt->base.c_str());
    for (const auto& note : motion.report["notes"]) std::printf("  note: %s\n", note.get<std::string>().c_str());
    for (const auto& seg : motion.report["segments"])
      if (seg.contains("unknown_words") && !seg["unknown_words"].empty())
        std::printf("  %s: unknown words: %s\n", segment_label(seg["index"].get<int>()).c_str(), seg["unknown_words"].dump().c_str());
    for (const auto& seg : motion.report["segments"])
      if (seg.contains("audio_warning"))
        std::fprintf(stderr, "freetalker: warning: %s: %s\n", segment_label(seg["index"].get<int>()).c_str(),
                     seg["audio_warning"].get<std::string>().c_str());
  });
}

}  // namespace ft::cli

#endif  // FT_HAVE_ENGINE
