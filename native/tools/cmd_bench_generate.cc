// freetalker bench generate [--layout demo|speech] [--minutes M] [--steps N] --audio WAV [--model M]
// Wall time and peak memory of one generate() (DESIGN §9 benchmark): the paper's demo layout (7 segments,
// 630 frames at 20 fps) or an audio-only talk of M minutes (the audio file repeated from offset 0).
// Without --model a paper-size model with random weights is written to a temporary file first.
// freetalker bench seams (--audio WAV | --timeline T.json) [--model M]: DoubleTake vs naive concatenation
// at the transitions, on the demo layout or any timeline.
#ifdef FT_HAVE_ENGINE

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "commands.h"
#include "freetalker/base/constants.h"
#include "freetalker/base/error.h"
#include "freetalker/conditions/audio_decode.h"
#include "freetalker/engine/generate.h"
#include "freetalker/engine/model_file.h"
#include "freetalker/engine/model_pool.h"
#include "freetalker/engine/text_encoder.h"
#include "freetalker/engine/threads.h"
#include "freetalker/eval/seam_metrics.h"
#include "freetalker/timeline/timeline.h"

namespace ft::cli {
namespace {

double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;
}

nlohmann::json demo_layout(const std::string& audio) {
  // DESIGN notes §6: clip lengths [120, 90, 130, 130, 130, 80, 70] at 20 fps chained by 20-frame
  // handshakes = 630 frames, so segment i lasts len_i − 20 frames after the first; 0, 1, 5, 6 text only,
  // 2 and 4 text + audio, 3 audio only.
  const int lengths[] = {120, 90, 130, 130, 130, 80, 70};
  const char* texts[] = {"a person walks forward and waves", "the speaker turns to the audience",
                         "talks and gestures with both hands", "", "points to the side while talking", "bows",
                         "walks off to the right"};
  nlohmann::json segments = nlohmann::json::array();
  double t = 0, offset = 0;
  for (int i = 0; i < 7; ++i) {
    const double seconds = (lengths[i] - (i > 0 ? 20 : 0)) / double(kModelFps);
    nlohmann::json s = {{"start", t}, {"end", t + seconds}};
    if (texts[i][0]) s["text"] = texts[i];
    if (i >= 2 && i <= 4) {
      s["audio"] = audio;
      s["audio_offset"] = offset;
      offset += seconds;
      if (i == 3) s["gamma"] = 0.0;
    }
    segments.push_back(s);
    t += seconds;
  }
  return {{"fps", 30}, {"seed", 1234567}, {"segments", segments}};
}

nlohmann::json speech_layout(const std::string& audio, double minutes) {
  const double file_seconds = decode_audio(audio).seconds();
  nlohmann::json segments = nlohmann::json::array();
  for (double t = 0; t < minutes * 60 - 1e-9; t += file_seconds) {
    const double end = std::min(minutes * 60, t + file_seconds);
    segments.push_back({{"start", t}, {"end", end}, {"audio", audio}, {"gamma", 0.0}});
  }
  return {{"fps", 30}, {"seed", 1}, {"segments", segments}};
}

std::string model_or_random(const std::string& model, std::filesystem::path& scratch) {
  if (!model.empty()) return model;
  scratch = std::filesystem::temp_directory_path() / ("freetalker-bench-" + std::to_string(::getpid()));
  std::filesystem::create_directories(scratch);
  ModelBundle bundle = ModelBundle::create(DenoiserConfig{}, 1);
  TextEncoder::builtin({"a person walks forward and waves", "the speaker bows"}, bundle.config.text_dim, {}, 1)
      .store_in(bundle);
  const std::string path = (scratch / "paper-size-random.ftm").string();
  save_model(path, bundle);
  return path;
}

}  // namespace

void add_bench_seams_command(CLI::App& bench) {
  struct Options {
    std::string audio, timeline, model, method = "ddpm";
    int steps = 50, threads = 0;
    double smooth = 0;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = bench.add_subcommand("seams", "Seam smoothness of DoubleTake vs naive concatenation");
  auto* audio = sub->add_option("--audio", opt->audio, "speech file for the demo layout's audio segments")->check(CLI::ExistingFile);
  auto* timeline = sub->add_option("--timeline", opt->timeline, "measure this timeline instead of the demo layout")
                       ->check(CLI::ExistingFile);
  audio->excludes(timeline);
  sub->add_option("--model", opt->model, ".ftm (default: paper-size config, random weights — a trained model is what matters)");
  sub->add_option("--steps", opt->steps, "denoising steps")->capture_default_str();
  sub->add_option("--method", opt->method, "ddpm or ddim")->capture_default_str();
  sub->add_option("--threads", opt->threads, "torch threads (0 = all cores)")->capture_default_str();
  sub->add_option("--smooth", opt->smooth, "also measure on positions low-passed by a Gaussian of this σ (seconds)");
  sub->callback([opt] {
    std::filesystem::path scratch;
    GenerateConfig config;
    config.model = model_or_random(opt->model, scratch);
    config.steps = opt->steps;
    config.method = opt->method;
    config.threads = opt->threads;
    if (opt->audio.empty() && opt->timeline.empty()) throw Error("bench seams: give --audio (demo layout) or --timeline");
    const Timeline timeline = opt->timeline.empty()
                                  ? parse_timeline(demo_layout(std::filesystem::absolute(opt->audio).string()), "", "bench-demo")
                                  : load_timeline(opt->timeline);
    const GeneratedMotion joined = generate(timeline, config);
    config.handshakes = false;
    const GeneratedMotion naive = generate(timeline, config);
    if (!scratch.empty()) std::filesystem::remove_all(scratch);
    std::printf("bench seams: %s, %zu transitions, %d %s steps, model %s\n",
                opt->timeline.empty() ? "demo layout" : opt->timeline.c_str(), joined.transitions.size(), opt->steps,
                opt->method.c_str(), opt->model.empty() ? "paper-size random weights" : opt->model.c_str());
    const SeamReport a = measure_seams(joined.positions, joined.fps, joined.transitions);
    const SeamReport b = measure_seams(naive.positions, naive.fps, naive.transitions);
    std::printf("  largest joint-velocity jump within ±3 frames of each transition / median jump elsewhere:\n");
    for (size_t i = 0; i < a.ratios.size(); ++i)
      std::printf("    transition %2zu at %6.2f s: DoubleTake %6.2f   naive %6.2f\n", i + 1, joined.transitions[i], a.ratios[i],
                  b.ratios[i]);
    std::printf("  mean: DoubleTake %.2f, naive concatenation %.2f (worst %.2f vs %.2f; median jump %.2g vs %.2g m/frame²)\n",
                a.mean_ratio, b.mean_ratio, a.worst_ratio, b.worst_ratio, a.median_jump, b.median_jump);
    if (opt->smooth > 0) {
      SeamConfig smoothed;
      smoothed.smoothing_seconds = opt->smooth;
      const SeamReport c = measure_seams(joined.positions, joined.fps, joined.transitions, smoothed);
      const SeamReport d = measure_seams(naive.positions, naive.fps, naive.transitions, smoothed);
      std::printf("  low-passed (σ %.3g s): ", opt->smooth);
      for (size_t i = 0; i < c.ratios.size(); ++i) std::printf("%s%.1f/%.1f", i ? ", " : "", c.ratios[i], d.ratios[i]);
      std::printf("\n  low-passed mean: DoubleTake %.2f, naive concatenation %.2f (worst %.2f vs %.2f)\n", c.mean_ratio,
                  d.mean_ratio, c.worst_ratio, d.worst_ratio);
    }
  });
}

void add_bench_generate_command(CLI::App& bench) {
  struct Options {
    std::string layout = "demo", audio, model, method = "ddpm";
    double minutes = 1, eta = 0, smoothing = 0;
    double speech_guidance = GenerateConfig{}.speech_guidance, speech_smoothing = GenerateConfig{}.speech_smoothing;
    int steps = 50, threads = 0, batch = 8, repeats = 3;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = bench.add_subcommand("generate", "Wall time and peak memory of generate() on a benchmark timeline");
  sub->add_option("--layout", opt->layout, "demo (the paper's 7 segments, 31.5 s) or speech (audio only)")
      ->check(CLI::IsMember({"demo", "speech"}))
      ->capture_default_str();
  sub->add_option("--minutes", opt->minutes, "speech layout: talk length")->capture_default_str();
  sub->add_option("--steps", opt->steps, "denoising steps")->capture_default_str();
  sub->add_option("--method", opt->method, "ddpm or ddim")->capture_default_str();
  sub->add_option("--eta", opt->eta, "DDIM's stochasticity, 0 to 1")->capture_default_str();
  sub->add_option("--smoothing", opt->smoothing, "σ in model frames of a Gaussian over the finished motion")->capture_default_str();
  sub->add_option("--speech-guidance", opt->speech_guidance, "strength of what speech adds (1 = off)")->capture_default_str();
  sub->add_option("--speech-smoothing", opt->speech_smoothing, "σ in model frames over the frames with speech (0 = off)")
      ->capture_default_str();
  sub->add_option("--audio", opt->audio, "speech file for the audio segments")->required()->check(CLI::ExistingFile);
  sub->add_option("--model", opt->model, ".ftm (default: paper-size config, random weights)");
  sub->add_option("--threads", opt->threads, "torch threads (0 = all cores)")->capture_default_str();
  sub->add_option("--batch", opt->batch, "clips per batched forward")->capture_default_str();
  sub->add_option("--repeats", opt->repeats, "runs of each thread count; the fastest of each is printed")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  sub->callback([opt] {
    const std::filesystem::path audio = std::filesystem::absolute(opt->audio);
    std::filesystem::path scratch;
    const std::string model = model_or_random(opt->model, scratch);
    const double rss_before = peak_rss_mib();
    const Timeline timeline =
        parse_timeline(opt->layout == "demo" ? demo_layout(audio.string()) : speech_layout(audio.string(), opt->minutes), "",
                       "bench-" + opt->layout);
    GenerateConfig config;
    config.model = model;
    config.steps = opt->steps;
    config.method = opt->method;
    config.eta = opt->eta;
    config.smoothing = opt->smoothing;
    config.speech_guidance = opt->speech_guidance;
    config.speech_smoothing = opt->speech_smoothing;
    config.threads = opt->threads;
    config.max_batch = opt->batch;
    const auto timed = [&](int threads, GeneratedMotion& out) {
      config.threads = threads;
      const auto start = std::chrono::steady_clock::now();
      out = generate(timeline, config);
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    // Both timed runs find the model loaded, as a second Generate press does; otherwise the first run alone
    // would pay for reading the file and starting the text encoder, and the speed-up would read low.
    { const ModelLease preload = lease_model(model, config.device); }
    // The threaded run and the one-core run alternate, best of each: the machines are noisy.
    const int used = opt->threads <= 0 || opt->threads > hardware_threads() ? hardware_threads() : opt->threads;
    GeneratedMotion m, single;
    double seconds = 1e300, one_thread = 1e300;
    for (int r = 0; r < opt->repeats; ++r) {
      GeneratedMotion run;
      if (const double s = timed(opt->threads, run); s < seconds) seconds = s, m = std::move(run);
      if (used == 1) continue;
      if (const double s = timed(1, run); s < one_thread) one_thread = s, single = std::move(run);
    }
    if (used == 1) one_thread = seconds;
    if (!scratch.empty()) std::filesystem::remove_all(scratch);
    const double output_mib = (m.clip.rotations.size() + m.clip.translation.size() + m.positions.size()) * 8.0 / 1048576.0;
    std::printf("bench generate: layout %s, %.1f s of motion (%d frames at %g fps, %zu clips), %d %s steps, batch %d\n",
                opt->layout.c_str(), m.clip.frames() / m.fps, m.clip.frames(), m.fps, m.report["clips"].size(), opt->steps,
                opt->method.c_str(), opt->batch);
    const auto& stage = m.report["seconds"];
    std::printf("  wall %.1f s, best of %d (conditions %.2f s, sampling %.2f s, decoding %.2f s, the rest %.2f s); "
                "peak RSS %.0f MiB (%.0f MiB before; output %.1f MiB)\n",
                seconds, opt->repeats, double(stage["conditions"]), double(stage["sampling"]), double(stage["decoding"]),
                seconds - double(stage["conditions"]) - double(stage["sampling"]) - double(stage["decoding"]), peak_rss_mib(),
                rss_before, output_mib);
    if (used > 1)
      std::printf("  %d threads: %.2f× the speed of 1 thread (%.1f s), sampling %.2f×\n", used, one_thread / seconds,
                  one_thread, double(single.report["seconds"]["sampling"]) / double(m.report["seconds"]["sampling"]));
  });
}

}  // namespace ft::cli
#endif
