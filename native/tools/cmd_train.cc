// freetalker train DATASET --model OUT.ftm [--steps N] [--batch B] [--lr X] [--loss huber|mse]
//   [--latent D --layers L --heads H --ff F --frames N] [--checkpoint-every K] [--seed S]
//   [--device auto|cpu|cuda] [--threads N] [--text-drop P]
//   [--text-encoder auto|builtin|minilm|clip|precomputed|none] [--text-embed D --text-hidden H --text-buckets B]
//   [--clip-tower T.pt --clip-bpe V.txt.gz] [--distill-from TEACHER.ftm --distill-steps N --distill-substeps R [--distill-guidance G]]
// Only in builds with the libtorch engine (FT_HAVE_ENGINE). Ctrl-C saves a checkpoint; running the
// same command again resumes from it.
#ifdef FT_HAVE_ENGINE

#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include "commands.h"
#include "freetalker/base/constants.h"
#include "freetalker/train/trainer.h"
#include "interrupt.h"

namespace ft::cli {
namespace {

std::string duration_text(double seconds) {
  const long total = static_cast<long>(seconds + 0.5);
  char text[48];
  if (total >= 3600) std::snprintf(text, sizeof text, "%ldh%02ldm", total / 3600, total / 60 % 60);
  else if (total >= 60) std::snprintf(text, sizeof text, "%ldm%02lds", total / 60, total % 60);
  else std::snprintf(text, sizeof text, "%lds", total);
  return text;
}

void print_progress(const TrainingProgress& p, const std::string& model_path) {
  if (p.starting) {
    std::fprintf(stderr, "training on %s: %d clips, %.1f min of motion, text encoder %s; step %d -> %d, checkpoints in %s\n",
                 p.device.c_str(), p.clips, p.dataset_minutes, p.text_encoder.c_str(), p.step, p.total,
                 model_path.c_str());
    if (!p.text_note.empty()) std::fprintf(stderr, "  %s\n", p.text_note.c_str());
    return;
  }
  std::fprintf(stderr, "step %d/%d  loss %.4f  %.1f steps/s  ETA %s%s\n", p.step, p.total, p.loss,
               p.steps_per_second, duration_text(p.eta_seconds).c_str(), p.checkpoint ? "  (checkpoint saved)" : "");
}

}  // namespace

void add_train_command(CLI::App& app) {
  struct Options {
    TrainerConfig config;
    std::string loss = "huber";
    int window = 0;  // 0 = the model's frame count
    bool text_frames = false;
  };
  auto opt = std::make_shared<Options>();
  TrainerConfig& c = opt->config;
  DenoiserConfig& d = c.denoiser;
  CLI::App* sub = app.add_subcommand("train", "Train (or resume training) a denoiser on a converted dataset");
  sub->add_option("dataset", c.dataset, "dataset folder with dataset.json (docs/TRAINING.md)")
      ->required()
      ->check(CLI::ExistingDirectory);
  sub->add_option("--model,-m", c.model, "model file to create, or to resume when it exists; checkpoints go here")
      ->required();
  sub->add_option("--steps", c.steps, "total optimisation steps (a resumed run continues to this count)")
      ->capture_default_str();
  sub->add_option("--batch", c.batch, "windows per step")->capture_default_str();
  sub->add_option("--lr", c.learning_rate, "AdamW learning rate")->capture_default_str();
  sub->add_option("--weight-decay", c.weight_decay, "AdamW weight decay")->capture_default_str();
  sub->add_option("--loss", opt->loss, "huber (δ = 1, the paper) or mse (the official code)")
      ->check(CLI::IsMember({"huber", "mse"}))
      ->capture_default_str();
  sub->add_option("--latent", d.latent_dim, "new model: transformer width")->capture_default_str();
  sub->add_option("--layers", d.layers, "new model: encoder layers")->capture_default_str();
  sub->add_option("--heads", d.heads, "new model: attention heads")->capture_default_str();
  sub->add_option("--ff", d.ff_dim, "new model: feed-forward width")->capture_default_str();
  sub->add_option("--frames", d.max_frames, "new model: most frames per clip (20 fps)")->capture_default_str();
  sub->add_flag("--text-frames", opt->text_frames,
                "new model: the text embedding also goes to every frame token, not only token 0 (docs/MODEL.md)");
  sub->add_option("--window", opt->window, "frames per training window (0 = the model's frame count)")
      ->capture_default_str();
  sub->add_option("--checkpoint-every", c.checkpoint_every, "steps between checkpoints (0 = only at the end)")
      ->capture_default_str();
  sub->add_option("--log-every", c.log_every, "steps between progress lines")->capture_default_str();
  sub->add_option("--seed", c.seed, "seed for weights, windows and noise")->capture_default_str();
  sub->add_option("--device", c.device, "auto (CUDA when available), cpu or cuda")
      ->check(CLI::IsMember({"auto", "cpu", "cuda"}))
      ->capture_default_str();
  sub->add_option("--threads", c.threads, "CPU threads (0 = all cores)")->capture_default_str();
  sub->add_option("--text-encoder", c.text_encoder,
                  "builtin (trained from the captions), minilm (pretrained all-MiniLM-L6-v2, frozen), clip (a CLIP "
                  "tower, --clip-tower/--clip-bpe, frozen), precomputed (the dataset's text rows), none, or auto")
      ->check(CLI::IsMember({"auto", "builtin", "minilm", "clip", "precomputed", "none"}))
      ->capture_default_str();
  sub->add_option("--text-embed", c.builtin_text.embed_dim, "new builtin text encoder: embedding width")
      ->capture_default_str();
  sub->add_option("--text-hidden", c.builtin_text.hidden_dim, "new builtin text encoder: MLP width")->capture_default_str();
  sub->add_option("--text-buckets", c.builtin_text.hash_buckets, "new builtin text encoder: hash ids for unseen words")
      ->capture_default_str();
  sub->add_option("--clip-tower", c.clip_tower, "clip, or precomputed CLIP features: the TorchScript text tower")
      ->check(CLI::ExistingFile);
  sub->add_option("--clip-bpe", c.clip_bpe, "clip, or precomputed CLIP features: CLIP's BPE vocabulary file")->check(CLI::ExistingFile);
  sub->add_option("--stats", c.stats,
                  "a new model's normalisation: windows (each row weighted as often as training windows see it) or rows "
                  "(the dataset's stats/)")
      ->check(CLI::IsMember({"windows", "rows"}))
      ->capture_default_str();
  sub->add_option("--speech-normalization", c.speech_normalization,
                  "a new model's view of speech: span (each window's or segment's spectral and prosody features "
                  "standardised, so the voice and recording chain do not matter) or none")
      ->check(CLI::IsMember({"span", "none"}))
      ->capture_default_str();
  sub->add_option("--noise-shift", c.noise_shift,
                  "divide the noise schedule's SNR by this squared at every step (1 = plain cosine); a resumed model is "
                  "retuned to it (0 = a new model's 1, a resumed model's own; docs/MODEL.md)")
      ->capture_default_str();
  sub->add_option("--text-gain", c.text_gain,
                  "token 0 reads the text embedding times this (√384 ≈ 19.6 puts MiniLM's at the other inputs' pace); "
                  "a resumed model is regrown to it as the same function (0 = a new model's 1, a resumed model's own; "
                  "docs/MODEL.md)")
      ->capture_default_str();
  sub->add_option("--output-skip", c.output_skip,
                  "x̂0 = head + this gain × ᾱ_t × a learnt linear map of x_t; a resumed model is regrown to it as the "
                  "same function (0 = a new model's none, a resumed model's own; docs/TRAINING.md)")
      ->capture_default_str();
  sub->add_option("--text-drop", c.text_drop, "probability of training a window with the null text ∅")
      ->capture_default_str();
  sub->add_option("--distill-from", c.distill_from,
                  "few-step distillation: the teacher .ftm; --model is the student (a copy of the teacher when new)")
      ->check(CLI::ExistingFile);
  sub->add_option("--distill-steps", c.distill_steps, "distillation: the DDIM steps the student is made for")
      ->capture_default_str();
  sub->add_option("--distill-substeps", c.distill_substeps, "distillation: teacher DDIM steps per student step")
      ->capture_default_str();
  sub->add_option("--distill-guidance", c.distill_guidance,
                  "guidance-aware distillation: the student learns the guided walk for γ in [0, G] with γ as its input "
                  "(0 = per branch)")
      ->check(CLI::Range(0.0, ft::kGammaMax));
  sub->callback([opt] {
    TrainerConfig config = opt->config;
    config.loss = opt->loss == "mse" ? TrainingLoss::mse : TrainingLoss::huber;
    const bool resuming = std::filesystem::exists(config.model);
    config.window = opt->window;  // 0: the model's frame count (a resumed model keeps the one it was built with)
    config.denoiser.text_frames = opt->text_frames ? 1 : 0;
    if (!resuming && !config.distill_from.empty())
      std::fprintf(stderr, "distilling %s into a new student %s for %d DDIM steps (%d teacher steps each)\n",
                   config.distill_from.c_str(), config.model.c_str(), config.distill_steps, config.distill_substeps);
    else if (resuming)
      std::fprintf(stderr, "resuming %s (its stored network shape is used; --latent/--layers/--heads/--ff/--frames/"
                           "--text-frames are ignored)\n", config.model.c_str());

    TrainingReport report;
    {
      const InterruptScope ctrl_c("saving a checkpoint after this step");
      report = train(config, [&](const TrainingProgress& p) { print_progress(p, config.model); }, ctrl_c.flag());
    }
    if (report.cancelled) {
      std::fprintf(stderr, "stopped at step %d of %d: checkpoint saved to %s; run the same command again to resume\n",
                   report.steps_done, config.steps, config.model.c_str());
      throw CLI::RuntimeError(130);  // the shell's code for "ended by Ctrl-C"
    }
    if (report.steps_done == report.start_step)
      std::fprintf(stderr, "%s is already trained to step %d (asked for %d); nothing to do\n", config.model.c_str(),
                   report.steps_done, config.steps);
    else
      std::fprintf(stderr, "done: step %d on %s, final loss %.4f; model saved to %s\n", report.steps_done,
                   report.device.c_str(), report.losses.back(), config.model.c_str());
  });
}

}  // namespace ft::cli

#endif  // FT_HAVE_ENGINE
