// freetalker synth --out DIR --clips N --seed S [--speech-fraction F] [--actions a,b] [--threads K]
//                  [--sentences FILE] [--voices v1,v2] [--min-seconds 2 --max-seconds 9] [--positions]
// The procedural choreographer's text-labelled (and speech) corpus in the training-dataset format.
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "commands.h"
#include "freetalker/base/assets.h"
#include "freetalker/base/error.h"
#include "freetalker/choreo/speech_pairing.h"
#include "freetalker/choreo/synthetic_dataset.h"
#include "freetalker/motion/skeleton.h"

namespace ft::cli {
namespace {

// BEAT's transcripts when the shared data folder is around (FREETALKER_SHARED or beside the checkout).
std::string default_sentences() {
  namespace fs = std::filesystem;
  std::vector<fs::path> roots;
  if (const char* env = std::getenv("FREETALKER_SHARED")) roots.emplace_back(env);
  try {
    roots.push_back(fs::path(assets_dir()) / ".." / ".." / "shared");
  } catch (const Error&) {
  }
  for (const auto& root : roots) {
    const fs::path file = root / "data" / "beat" / "beat_transcripts_words.txt";
    if (fs::is_regular_file(file)) return file.string();
  }
  return "";
}

}  // namespace

void add_synth_command(CLI::App& app) {
  auto cfg = std::make_shared<SynthConfig>();
  auto quiet = std::make_shared<bool>(false);
  CLI::App* sub = app.add_subcommand("synth", "Write a synthetic text-labelled (and speech) corpus from the procedural choreographer");
  sub->add_option("--out,-o", cfg->out, "dataset folder to write")->required();
  sub->add_option("--clips,-n", cfg->clips, "number of clips")->capture_default_str();
  sub->add_option("--seed,-s", cfg->seed, "master seed (clip i depends only on seed and i)")->capture_default_str();
  sub->add_option("--speech-fraction", cfg->speech_fraction, "share of speech clips (espeak-ng + beat gestures), 0..1")
      ->capture_default_str();
  sub->add_option("--actions", cfg->actions, "text-clip actions (default: all 29)")->delimiter(',');
  sub->add_flag("--recording-chains", cfg->recording_chains,
                "hear each speech clip through a random recording chain (gain, noise floor, band limits)");
  sub->add_option("--threads,-j", cfg->threads, "worker threads (0 = all cores)")->capture_default_str();
  sub->add_option("--sentences", cfg->sentences_file, "speech text file (default: BEAT transcripts if found, else built in)");
  sub->add_option("--voices", cfg->voices, "espeak-ng voices (default: an English mix)")->delimiter(',');
  sub->add_option("--min-seconds", cfg->choreo.min_seconds, "shortest clip")->capture_default_str();
  sub->add_option("--max-seconds", cfg->choreo.max_seconds, "longest clip (the model window is 9 s)")->capture_default_str();
  sub->add_option("--mirror-probability", cfg->choreo.mirror_probability, "chance a clip is built mirrored")->capture_default_str();
  sub->add_flag("--positions", cfg->write_positions, "also write positions/<id>.npy (T × 165 world joints) for contact sheets");
  sub->add_flag("--quiet,-q", *quiet, "no progress line");
  sub->callback([cfg, quiet] {
    if (cfg->sentences_file.empty() && cfg->speech_fraction > 0) cfg->sentences_file = default_sentences();
    int last = -1;
    const SynthReport r = synthesize_dataset(*cfg, [&](int done, int total) {
      const int percent = done * 100 / total;
      if (*quiet || percent == last) return;
      last = percent;
      std::fprintf(stderr, "\rsynth %3d%% (%d/%d clips)%s", percent, done, total, done == total ? "\n" : "");
    });
    std::printf("%s: %d text + %d speech clips, %.1f min of motion in %.1f s (%.1f clips/s)\n", cfg->out.c_str(),
                r.text_clips, r.speech_clips, r.motion_seconds / 60, r.wall_seconds,
                (r.text_clips + r.speech_clips) / std::max(1e-9, r.wall_seconds));
  });
}

void add_pair_speech_command(CLI::App& app) {
  auto cfg = std::make_shared<SpeechPairingConfig>();
  auto no_chains = std::make_shared<bool>(false);
  CLI::App* sub = app.add_subcommand(
      "pair-speech", "Give every clip of one source synthetic speech whose stressed syllable lands on the gesture's stroke");
  sub->add_option("dataset", cfg->dataset, "dataset folder (changed in place)")->required()->check(CLI::ExistingDirectory);
  sub->add_option("--source", cfg->source, "clips to pair")->capture_default_str();
  sub->add_option("--as", cfg->target_source, "source tag of the new clips (default: SOURCE_speech)");
  sub->add_option("--takes", cfg->takes, "speech takes per clip")->capture_default_str();
  sub->add_option("--seed,-s", cfg->seed, "seed (a take depends only on it, the clip id and the take number)")->capture_default_str();
  sub->add_option("--stroke-lead", cfg->stroke_lead, "seconds from the stroke to the stressed syllable")->capture_default_str();
  sub->add_flag("--no-recording-chains", *no_chains, "clean espeak-ng speech (default: a random recording chain per take)");
  sub->add_option("--sentences", cfg->sentences_file, "speech text file (default: BEAT transcripts if found, else built in)");
  sub->add_option("--voices", cfg->voices, "espeak-ng voices (default: synth's English mix)")->delimiter(',');
  sub->callback([cfg, no_chains] {
    if (cfg->sentences_file.empty()) cfg->sentences_file = default_sentences();
    cfg->recording_chains = !*no_chains;
    int last = -1;
    const SpeechPairingReport r = pair_speech(*cfg, [&](int done, int total) {
      const int percent = done * 100 / total;
      if (percent == last) return;
      last = percent;
      std::fprintf(stderr, "\rpair-speech %3d%% (%d/%d clips)%s", percent, done, total, done == total ? "\n" : "");
    });
    std::printf("%s: %d '%s' clips paired with speech: %d new clips, %.1f min\n", cfg->dataset.c_str(), r.source_clips,
                cfg->source.c_str(), r.pairs, r.minutes);
  });
}

}  // namespace ft::cli
