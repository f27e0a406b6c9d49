// freetalker bench load [MODEL…] — how long loading a model file takes (the default model: < 2 s).
// freetalker bench sampler — per-step time of guided sampling with the paper-size denoiser, its
// achieved GFLOP/s, and a plain GEMM of the same matrix shapes as the machine's practical limit.
#ifdef FT_HAVE_ENGINE
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "freetalker/base/assets.h"
#include "freetalker/base/error.h"
#include "freetalker/engine/guidance.h"
#include "freetalker/engine/model_file.h"
#include "freetalker/engine/sampler.h"
#include "freetalker/engine/text_encoder.h"
#include "freetalker/engine/threads.h"
#include "freetalker/motion/skeleton.h"

namespace ft::cli {
namespace {

struct MatmulShape {
  std::int64_t rows, inner, cols;  // [rows × inner] · [inner × cols]
  double flops() const { return 2.0 * rows * inner * cols; }
};

// The products of one guided step with `rows` forward rows (2 per item: text and ∅) of N frames:
// dense layers as [rows·tokens × in] · [in × out], attention as per-(row, head) [tokens × tokens] ones.
struct StepShapes {
  std::vector<MatmulShape> dense;
  std::int64_t attention_batch = 0, tokens = 0, head_dim = 0, layers = 0;
  double flops() const {
    double f = 0;
    for (const auto& s : dense) f += s.flops();
    return f + layers * 2.0 * (2.0 * attention_batch * tokens * tokens * head_dim);  // QKᵀ and A·V
  }
};

StepShapes step_shapes(const DenoiserConfig& c, std::int64_t rows, std::int64_t frames) {
  const std::int64_t d = c.latent_dim, tokens = frames + 1;
  StepShapes s;
  s.dense = {{rows * frames, c.motion_dim, d}, {rows * frames, c.audio_dim, d}, {rows, c.text_dim, d},
             {rows, d, d},                     {rows, d, d},                     {rows * tokens, 2 * d, d},
             {rows * frames, d, c.motion_dim}};
  for (int l = 0; l < c.layers; ++l) {
    s.dense.push_back({rows * tokens, d, 3 * d});
    s.dense.push_back({rows * tokens, d, d});
    s.dense.push_back({rows * tokens, d, c.ff_dim});
    s.dense.push_back({rows * tokens, c.ff_dim, d});
  }
  s.attention_batch = rows * c.heads;
  s.tokens = tokens;
  s.head_dim = d / c.heads;
  s.layers = c.layers;
  return s;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The same products as bare torch::mm / torch::bmm calls: the practical limit of this machine's BLAS.
double gemm_seconds(const StepShapes& shapes, int repeats) {
  std::vector<std::pair<torch::Tensor, torch::Tensor>> dense;
  for (const auto& s : shapes.dense) dense.emplace_back(torch::randn({s.rows, s.inner}), torch::randn({s.inner, s.cols}));
  const auto bh = shapes.attention_batch, n = shapes.tokens, dh = shapes.head_dim;
  const auto q = torch::randn({bh, n, dh}), k = torch::randn({bh, dh, n}), a = torch::randn({bh, n, n}),
             v = torch::randn({bh, n, dh});
  double best = 1e30;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    for (const auto& [x, w] : dense) torch::mm(x, w);
    for (int l = 0; l < shapes.layers; ++l) {
      torch::bmm(q, k);
      torch::bmm(a, v);
    }
    best = std::min(best, seconds_since(t0));
  }
  return best;
}

struct BenchOptions {
  std::string batches = "2,8,16", model;
  int steps = 10, frames = 180, threads = 0;
  bool json = false;
};

void run_sampler_bench(const BenchOptions& opt) {
  torch::NoGradGuard no_grad;
  const int threads = configure_threads(opt.threads);
  ModelBundle bundle = opt.model.empty() ? ModelBundle::create(DenoiserConfig{}, 1) : load_model(opt.model);
  const DenoiserConfig& c = bundle.config;
  if (opt.frames < 1 || opt.frames > c.max_frames)
    throw Error("--frames must be in [1, " + std::to_string(c.max_frames) + "]");
  if (opt.steps < 1 || opt.steps > c.diffusion_steps) throw Error("--steps out of range");
  bundle.denoiser->eval();
  const NoiseSchedule schedule = c.noise_schedule();

  std::vector<int> batches;
  std::stringstream list(opt.batches);
  for (std::string item; std::getline(list, item, ',');) batches.push_back(std::stoi(item));
  nlohmann::json out = {{"parameters", bundle.denoiser->parameter_count()}, {"threads", threads},
                        {"frames", opt.frames}, {"steps", opt.steps}, {"batches", nlohmann::json::array()}};
  if (!opt.json)
    std::printf("denoiser %lld parameters, %d frames, %d steps, %d threads; guided: 2 forward rows per item\n"
                "%5s %12s %9s %14s %9s\n",
                static_cast<long long>(bundle.denoiser->parameter_count()), opt.frames, opt.steps, threads, "batch",
                "ms/step", "GFLOP/s", "GEMM GFLOP/s", "of GEMM");
  for (int b : batches) {
    if (b < 1) throw Error("--batches: batch sizes must be positive");
    torch::manual_seed(0);
    GuidedConditions cond{torch::randn({b, c.text_dim}), std::vector<bool>(b, true),
                          torch::randn({b, opt.frames, c.audio_dim}), std::vector<double>(b, 0.5)};
    const X0Predictor predict = guided_predictor(bundle.denoiser, cond);
    SamplerConfig sc;
    sc.steps = opt.steps;
    SamplerConfig warm_up;
    warm_up.steps = 2;
    sample(predict, {b, opt.frames, c.motion_dim}, schedule, warm_up);
    const auto t0 = std::chrono::steady_clock::now();
    sample(predict, {b, opt.frames, c.motion_dim}, schedule, sc);
    const double per_step = seconds_since(t0) / opt.steps;
    const StepShapes shapes = step_shapes(c, 2 * b, opt.frames);
    const double flops = shapes.flops();
    const double gemm = gemm_seconds(shapes, 3);
    const double gflops = flops / per_step * 1e-9, gemm_gflops = flops / gemm * 1e-9;
    out["batches"].push_back({{"batch", b}, {"ms_per_step", per_step * 1e3}, {"gflops", gflops},
                              {"gemm_gflops", gemm_gflops}, {"gflop_per_step", flops * 1e-9}});
    if (!opt.json)
      std::printf("%5d %12.1f %9.1f %14.1f %8.0f%%\n", b, per_step * 1e3, gflops, gemm_gflops, 100 * gflops / gemm_gflops);
  }
  if (opt.json) std::printf("%s\n", out.dump(1).c_str());
}

// Wall time of load_model + the text encoder (what generate() does before sampling), per file: the
// first load in this process, and the median of the repeats after it — what a second Generate press in
// the add-on or a Python session pays (a pretrained text encoder's weights are read once per process).
void run_load_bench(const std::vector<std::string>& models, int repeats) {
  std::printf("%-44s %10s %10s %12s %12s\n", "model", "MiB", "params", "first (s)", "again (s)");
  for (const std::string& path : models) {
    std::vector<double> seconds;
    std::int64_t params = 0;
    for (int r = 0; r <= repeats; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      ModelBundle m = load_model(path);
      TextEncoder text = TextEncoder::from_bundle(m, std::filesystem::path(path).parent_path().string());
      seconds.push_back(seconds_since(t0));
      params = m.denoiser->parameter_count();
    }
    const double first = seconds.front();
    seconds.erase(seconds.begin());
    std::sort(seconds.begin(), seconds.end());
    std::printf("%-44s %10.1f %10lld %12.3f %12.3f\n", path.c_str(), std::filesystem::file_size(path) / 1048576.0,
                static_cast<long long>(params), first, seconds[seconds.size() / 2]);
  }
}

}  // namespace

void add_bench_command(CLI::App& app) {
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks that print figures");
  bench->require_subcommand(1);
  auto opt = std::make_shared<BenchOptions>();
  CLI::App* sampler = bench->add_subcommand("sampler", "Per-step time and GFLOP/s of guided sampling vs plain GEMM");
  sampler->add_option("--batches", opt->batches, "comma-separated batch sizes")->capture_default_str();
  sampler->add_option("--steps", opt->steps, "sampling steps to time")->capture_default_str();
  sampler->add_option("--frames", opt->frames, "frames per clip")->capture_default_str();
  sampler->add_option("--threads", opt->threads, "torch threads (0 = all cores)")->capture_default_str();
  sampler->add_option("--model", opt->model, ".ftm model (default: paper-size config, random weights)");
  sampler->add_flag("--json", opt->json, "print JSON instead of a table");
  sampler->callback([opt] { run_sampler_bench(*opt); });
  auto load_models = std::make_shared<std::vector<std::string>>();
  auto load_repeats = std::make_shared<int>(5);
  CLI::App* load = bench->add_subcommand("load", "Time to load a model file and its text encoder: the first load and the median of the repeats after it");
  load->add_option("models", *load_models, ".ftm files (default: the bundled default and tiny-random)");
  load->add_option("--repeats", *load_repeats, "loads per file after the first")->capture_default_str();
  load->callback([load_models, load_repeats] {
    std::vector<std::string> models = *load_models;
    if (models.empty()) {
      const std::string dir = (std::filesystem::path(assets_dir()) / "models").string();
      for (const char* name : {"default.ftm", "tiny-random.ftm"})
        if (std::filesystem::exists(dir + "/" + name)) models.push_back(dir + "/" + name);
    }
    run_load_bench(models, std::max(1, *load_repeats));
  });
  add_bench_generate_command(*bench);
  add_bench_seams_command(*bench);
}

}  // namespace ft::cli
#endif
