// freetalker eval MODEL --data DIR [--out DIR] [--split test] [--clips N] [--steps N] [--method ddpm|ddim]
//   [--baselines untrained,nearest] [--prompts FILE] [--seed S] [--batch B] [--threads N] [--no-plots] [-q]
//   [--compare OTHER.ftm [--compare-steps N] [--compare-method ddpm|ddim]] [--speech DIR [--speech-seconds S] [--speech-seeds 0,1] [--speech-only]]
// DESIGN §15 metrics of a model and two baselines on a dataset's held-out split (evaluation.h): prints a
// table, writes OUT/eval.json and PNG plots. Ctrl-C stops cleanly (nothing written), exit code 130.
#ifdef FT_HAVE_ENGINE

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

#include "commands.h"
#include "eval_plots.h"
#include "freetalker/base/error.h"
#include "freetalker/base/file_checks.h"
#include "freetalker/engine/eval_subjects.h"
#include "freetalker/eval/evaluation.h"
#include "freetalker/eval/evaluation_baselines.h"
#include "freetalker/eval/speech_realism.h"
#include "interrupt.h"

namespace ft::cli {
namespace {

std::string cell(const nlohmann::json& j, const char* format) {
  if (!j.is_number()) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, j.get<double>());
  return buf;
}

// The JSON value at a "/"-separated path, or null.
nlohmann::json at(const nlohmann::json& j, const std::string& pointer) {
  const nlohmann::json::json_pointer p(pointer);
  return j.contains(p) ? j[p] : nlohmann::json();
}

void print_table(const nlohmann::json& report) {
  struct Row {
    const char* label;
    const char* pointer;
    const char* format;
  };
  const Row rows[] = {{"acceleration / GT", "/held_out/acceleration/ratio", "%.2f"},
                      {"jerk / GT", "/held_out/jerk/ratio", "%.2f"},
                      {"FD kinetic (lower better)", "/held_out/frechet_kinetic", "%.1f"},
                      {"diversity", "/held_out/diversity", "%.2f"},
                      {"foot skating", "/held_out/foot_skating", "%.3f"},
                      {"SSIM text clips", "/held_out/ssim/mean", "%.3f"},
                      {"beat consistency", "/held_out/beat_consistency/mean", "%.3f"},
                      {"action accuracy (test captions)", "/held_out/action_accuracy/accuracy", "%.3f"},
                      {"action accuracy (held-out phrasings)", "/phrasings/accuracy", "%.3f"},
                      {"  same kind of action (5 families)", "/phrasings/family_accuracy", "%.3f"},
                      {"seams DoubleTake", "/seams/mean", "%.1f"},
                      {"seams naive", "/seams/naive_mean", "%.1f"}};
  const nlohmann::json& subjects = report["subjects"];
  const nlohmann::json& gt = report["ground_truth"];
  std::printf("\n%-38s %12s", "metric", "ground truth");
  for (const auto& s : subjects.items()) std::printf(" %18s", s.key().c_str());
  std::printf("\n");
  for (const Row& r : rows) {
    std::string reference = "-";
    const std::string p = r.pointer;
    if (p.rfind("/held_out/", 0) == 0) {
      const std::string inner = p.substr(std::string("/held_out").size());
      if (inner == "/acceleration/ratio" || inner == "/jerk/ratio") reference = "1.00";
      else if (inner == "/diversity") reference = cell(at(gt, "/diversity_ground_truth"), r.format);
      else if (inner == "/beat_consistency/mean") reference = cell(at(gt, "/beat_consistency/ground_truth"), r.format);
      else if (inner == "/ssim/mean") reference = "1.000";
      else if (inner == "/frechet_kinetic") reference = "0.0";
      else reference = cell(at(gt, inner), r.format);
    }
    std::printf("%-38s %12s", r.label, reference.c_str());
    for (const auto& s : subjects.items()) std::printf(" %18s", cell(at(s.value(), p), r.format).c_str());
    std::printf("\n");
  }
  for (const auto& s : subjects.items()) {
    const nlohmann::json curve = at(s.value(), "/gamma_sweep/curve");
    if (!curve.is_array()) continue;
    std::printf("\ngamma sweep, %s: ", s.key().c_str());
    for (const auto& c : curve)
      std::printf(" γ %.2f: p(action) %.2f p(speech) %.2f;", c["gamma"].get<double>(), c["p_action"].get<double>(),
                  c["p_speech"].get<double>());
    std::printf("\n");
  }
}

void print_speech_table(const nlohmann::json& realism) {
  const char* keys[] = {"body_speed", "hand_speed", "body_acceleration", "body_jerk", "fast_frames", "beat_consistency",
                        "beat_alignment", "energy_follow"};
  std::printf("\nunseen speech (%s, first %.0f s, %zu seeds), against %s motion on its own speech:\n%-20s %12s",
              realism["speech_dir"].get<std::string>().c_str(), realism["max_seconds"].get<double>(), realism["seeds"].size(),
              realism["reference"]["source"].get<std::string>().c_str(), "metric", "reference");
  for (const auto& s : realism["subjects"].items()) std::printf(" %18s %7s", s.key().c_str(), "ratio");
  std::printf("\n");
  for (const char* key : keys) {
    std::printf("%-20s %12s", key, cell(realism["reference"]["mean"][key], "%.3f").c_str());
    for (const auto& s : realism["subjects"].items())
      std::printf(" %18s %7s", cell(s.value()["mean"][key], "%.3f").c_str(),
                  cell(at(s.value(), std::string("/ratio_to_reference/") + key), "%.2f").c_str());
    std::printf("\n");
  }
  if (realism["reference"].contains("beat_chance"))
    std::printf("%-20s %12s   (%s motion on this speech instead of its own: the metric's chance level here;"
                " its beat_alignment %s)\n",
                "beat_consistency", cell(realism["reference"]["beat_chance"]["mean"], "%.3f").c_str(),
                realism["reference"]["source"].get<std::string>().c_str(),
                cell(at(realism, "/reference/beat_chance/alignment_mean"), "%.3f").c_str());
  for (const auto& s : realism["subjects"].items()) {
    std::printf("targets, %s:", s.key().c_str());
    for (const auto& t : s.value()["targets"].items()) std::printf(" %s %s;", t.key().c_str(), t.value().get<bool>() ? "yes" : "NO");
    std::printf("\n");
  }
}

}  // namespace

void add_eval_command(CLI::App& app) {
  struct Options {
    std::string model, out, baselines = "untrained,nearest";
    EvalConfig config;
    EvalSamplingConfig sampling;
    SpeechRealismConfig speech;
    std::string compare;
    int compare_steps = 0;            // 0: the same as --steps
    std::string compare_method;       // empty: the same as --method
    double compare_eta = -1;          // < 0: the same as --eta
    double compare_smoothing = -1;    // < 0: the same as --smoothing
    std::optional<bool> compare_foot_planting;  // unset: the same as --foot-planting
    bool no_plots = false, quiet = false, speech_only = false;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("eval", "Evaluate a model and two baselines on a dataset's held-out split (docs/EVALUATION.md)");
  sub->add_option("model", opt->model, "model file (.ftm)")->required()->check(CLI::ExistingFile);
  sub->add_option("--data", opt->config.data_dir, "dataset folder (dataset.json, labels.json)")->required()->check(CLI::ExistingDirectory);
  sub->add_option("-o,--out", opt->out, "folder for eval.json and the plots (default: eval-<model name>)");
  sub->add_option("--split", opt->config.split, "held-out split")->capture_default_str();
  sub->add_option("--clips", opt->config.clips_per_source, "held-out clips per source (0 = all)")->capture_default_str();
  sub->add_option("--steps", opt->sampling.steps, "respaced sampling steps")->capture_default_str();
  sub->add_option("--method", opt->sampling.method, "ddpm or ddim")->capture_default_str();
  sub->add_option("--eta", opt->sampling.eta, "DDIM's stochasticity, 0 (deterministic) to 1 (DDPM's variance)")->capture_default_str();
  sub->add_option("--smoothing", opt->sampling.smoothing, "σ in model frames of a Gaussian over the finished motion (0 = off)")
      ->capture_default_str();
  sub->add_option("--speech-smoothing", opt->sampling.speech_smoothing,
                  "σ in model frames of a Gaussian over the frames with speech only (0 = off; docs/CONDITIONS.md)")
      ->capture_default_str();
  sub->add_option("--speech-guidance", opt->sampling.speech_guidance,
                  "strength of what speech adds (1 = off, > 1 stronger gestures; docs/CONDITIONS.md)")
      ->capture_default_str();
  sub->add_option("--text-guidance-from", opt->sampling.text_guidance_from,
                  "a γ above 1 only at network timesteps ≥ this, 1 below (0 = every step; docs/MODEL.md)")
      ->capture_default_str();
  sub->add_option("--foot-planting", opt->sampling.foot_planting, "on: feet on the floor do not slide (docs/MODEL.md)")
      ->capture_default_str();
  sub->add_option("--speech-guidance-from", opt->sampling.speech_guidance_from,
                  "speech guidance only at network timesteps ≥ this (0 = every step)")
      ->capture_default_str();
  sub->add_option("--batch", opt->sampling.max_batch, "clips per batched forward")->capture_default_str();
  sub->add_option("--threads", opt->sampling.threads, "CPU threads (0 = all cores)")->capture_default_str();
  sub->add_option("--seed", opt->config.seed, "seed of the held-out choice and the sampling noise")->capture_default_str();
  sub->add_option("--baselines", opt->baselines, "comma-separated: untrained, nearest (or none)")->capture_default_str();
  sub->add_option("--text-gamma", opt->config.text_gamma, "γ of text-only prompts (a timeline segment's gamma; > 1 guides harder)")
      ->capture_default_str();
  sub->add_option("--prompts", opt->config.prompts_file, "held-out phrasings JSON (default assets/eval/heldout_prompts.json)");
  sub->add_option("--sweep-clips", opt->config.sweep_clips, "speech clips per γ-sweep action")->capture_default_str();
  sub->add_option("--seam-segments", opt->config.seam_segments, "text segments of the seam timeline (0 = off)")->capture_default_str();
  sub->add_option("--compare", opt->compare, "a second model measured in the same run (named by its file stem)")
      ->check(CLI::ExistingFile);
  sub->add_option("--compare-steps", opt->compare_steps,
                  "sampling steps of the --compare model (default: --steps), e.g. a distilled student's 10 against 50");
  sub->add_option("--compare-method", opt->compare_method, "ddpm or ddim for the --compare model (default: --method)");
  sub->add_option("--compare-eta", opt->compare_eta, "DDIM's η for the --compare model (default: --eta)");
  sub->add_option("--compare-smoothing", opt->compare_smoothing, "--smoothing for the --compare model (default: --smoothing)");
  sub->add_option("--compare-foot-planting", opt->compare_foot_planting,
                  "--foot-planting for the --compare model (default: --foot-planting)");
  sub->add_option("--speech", opt->speech.speech_dir,
                  "folder of unseen speech (*.wav): audio-only motion measured against the dataset's beat2 clips")
      ->check(CLI::ExistingDirectory);
  sub->add_option("--speech-seconds", opt->speech.max_seconds, "seconds of each speech file")->capture_default_str();
  sub->add_option("--speech-seeds", opt->speech.seeds, "seeds per speech file")->delimiter(',');
  sub->add_flag("--speech-only", opt->speech_only, "only the unseen-speech stage (needs --speech)");
  sub->add_flag("--no-plots", opt->no_plots, "write eval.json only");
  sub->add_flag("-q,--quiet", opt->quiet, "no progress line");
  sub->callback([opt] {
    const auto started = std::chrono::steady_clock::now();
    opt->sampling.validate();
    opt->config.max_frames = std::min(opt->config.max_frames, model_max_frames(opt->model));
    const TrainingDataset train = TrainingDataset::load(opt->config.data_dir, "train");
    if (opt->speech_only && opt->speech.speech_dir.empty()) throw Error("eval: --speech-only needs --speech DIR");
    std::vector<EvalSubject> subjects;
    subjects.push_back(model_subject("model", opt->model, opt->sampling));
    EvalSamplingConfig compare_sampling = opt->sampling;
    if (opt->compare_steps > 0) compare_sampling.steps = opt->compare_steps;
    if (!opt->compare_method.empty()) compare_sampling.method = opt->compare_method;
    if (opt->compare_eta >= 0) compare_sampling.eta = opt->compare_eta;
    if (opt->compare_smoothing >= 0) compare_sampling.smoothing = opt->compare_smoothing;
    if (opt->compare_foot_planting) compare_sampling.foot_planting = *opt->compare_foot_planting;
    compare_sampling.validate();
    if (!opt->compare.empty())
      subjects.push_back(model_subject(std::filesystem::path(opt->compare).stem().string(), opt->compare, compare_sampling));
    const std::vector<EvalSubject> models = subjects;   // the speech stage measures models, not baselines
    std::stringstream list(opt->baselines);
    for (std::string name; std::getline(list, name, ',');) {
      if (name == "untrained") subjects.push_back(untrained_subject("untrained", opt->model, opt->sampling));
      else if (name == "nearest") subjects.push_back(nearest_neighbour_subject(train));
      else if (name != "none" && !name.empty()) throw Error("eval: unknown baseline '" + name + "' (untrained, nearest or none)");
    }
    const std::string out = opt->out.empty() ? "eval-" + std::filesystem::path(opt->model).stem().string() : opt->out;
    nlohmann::json report;
    try {
      const InterruptScope ctrl_c("stopping at the next stage");
      const auto show = [&](const EvalProgress& p) {
        if (!opt->quiet) std::fprintf(stderr, "\r%-50s %3.0f%%", p.stage.c_str(), 100 * p.fraction), std::fflush(stderr);
      };
      if (!opt->speech_only) report = evaluate(opt->config, train, subjects, show, ctrl_c.flag());
      if (!opt->speech.speech_dir.empty()) report["speech_realism"] = speech_realism(opt->speech, train, models, show, ctrl_c.flag());
    } catch (const Cancelled&) {
      std::fprintf(stderr, "\nfreetalker eval: cancelled, nothing written\n");
      throw CLI::RuntimeError(130);
    }
    if (!opt->quiet) std::fprintf(stderr, "\n");
    report["model"] = opt->model;
    report["sampling"] = {{"steps", opt->sampling.steps}, {"method", opt->sampling.method}, {"eta", opt->sampling.eta},
                          {"smoothing", opt->sampling.smoothing}, {"batch", opt->sampling.max_batch},
                          {"speech_guidance", opt->sampling.speech_guidance},
                          {"speech_smoothing", opt->sampling.speech_smoothing},
                          {"speech_guidance_from", opt->sampling.speech_guidance_from},
                          {"text_guidance_from", opt->sampling.text_guidance_from},
                          {"foot_planting", opt->sampling.foot_planting}};
    if (!opt->compare.empty())
      report["compare_sampling"] = {{"steps", compare_sampling.steps}, {"method", compare_sampling.method},
                                    {"eta", compare_sampling.eta}, {"smoothing", compare_sampling.smoothing},
                                    {"foot_planting", compare_sampling.foot_planting}};
    report["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    std::filesystem::create_directories(out);
    const std::string json_path = (std::filesystem::path(out) / "eval.json").string();
    {
      std::ofstream f(json_path + ".tmp");
      if (!(f << report.dump(2) << "\n").flush()) throw Error(json_path + ": cannot write (" + os_error_text(errno) + ")");
    }
    std::filesystem::rename(json_path + ".tmp", json_path);
    if (!opt->speech_only) {
      std::printf("freetalker eval: %s on %s (%s split, %d held-out clips, %d %s steps) in %.0f s\n", opt->model.c_str(),
                  opt->config.data_dir.c_str(), opt->config.split.c_str(), report["held_out_clips"].get<int>(),
                  opt->sampling.steps, opt->sampling.method.c_str(), report["seconds"].get<double>());
      print_table(report);
    }
    if (report.contains("speech_realism")) print_speech_table(report["speech_realism"]);
    std::printf("\nwrote %s\n", json_path.c_str());
    if (!opt->no_plots && !opt->speech_only)
      for (const std::string& png : write_eval_plots(report, out)) std::printf("wrote %s\n", png.c_str());
  });
}

}  // namespace ft::cli
#endif
