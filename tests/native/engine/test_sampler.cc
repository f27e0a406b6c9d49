// Samplers: golden chains from the independent numpy implementation (tests/golden/make_sampler_golden.py)
// fed the same noise through SampleHooks::noise, plus seeding, progress, cancel, inpainting and
// validation. The predictor is the analytic x̂0 = tanh(0.5·x_t)·(1 − t/1000) + 0.1 both sides share.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <atomic>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "freetalker/base/error.h"
#include "freetalker/engine/sampler.h"
#include "freetalker/engine/schedule.h"
#include "freetalker/io/npy.h"
#include "test_support.h"

namespace {

// Both chains run in float64 on identical noise (measured ~1e-15); float32 chains stay within ~1e-7.
constexpr double kFloat64Tolerance = 1e-12;

const ft::NoiseSchedule& base_schedule() {
  static const ft::NoiseSchedule schedule = ft::NoiseSchedule::cosine(1000);
  return schedule;
}

torch::Tensor golden(const std::string& name) {
  at::set_num_threads(1);  // the tensors are tiny; threads only add start-up cost
  const ft::NpyArray a = ft::read_npy(ft_test::test_data_path("../golden/" + name + ".npy"));
  const std::vector<int64_t> shape(a.shape.begin(), a.shape.end());
  return torch::tensor(a.values, torch::kFloat64).reshape(shape);
}

torch::Tensor analytic_x0(const torch::Tensor& x_t, const torch::Tensor& t) {
  const torch::Tensor scale = (1.0 - t.to(x_t.dtype()) / 1000.0).view({-1, 1, 1});
  return torch::tanh(0.5 * x_t) * scale + 0.1;
}

// Hands out the rows of a [draws, B, N, D] array in order and records how many were taken.
struct FixedNoise {
  torch::Tensor rows;
  int taken = 0;
  std::function<torch::Tensor(at::IntArrayRef)> hook() {
    return [this](at::IntArrayRef shape) {
      if (taken >= rows.size(0)) throw std::runtime_error("fixed noise exhausted");
      torch::Tensor z = rows[taken++];
      EXPECT_EQ(z.sizes(), shape);
      return z;
    };
  }
};

ft::SamplerConfig config_for(int steps, ft::SamplerMethod method, torch::ScalarType dtype = torch::kFloat64) {
  ft::SamplerConfig config;
  config.steps = steps;
  config.method = method;
  config.dtype = dtype;
  return config;
}

// Runs one golden case; returns the largest absolute deviation from the numpy chain.
double golden_deviation(const std::string& noise_name, const std::string& out_name, ft::SamplerConfig config,
                        ft::SampleHooks hooks = {}) {
  FixedNoise noise{golden(noise_name)};
  hooks.noise = noise.hook();
  const torch::Tensor expected = golden(out_name);
  const torch::Tensor got = ft::sample(analytic_x0, expected.sizes(), base_schedule(), config, hooks);
  EXPECT_EQ(got.scalar_type(), config.dtype);
  EXPECT_EQ(noise.taken, noise.rows.size(0)) << "draws differ from the documented order";
  const double deviation = (got.to(torch::kFloat64) - expected).abs().max().item<double>();
  // Kept in the XML report (--gtest_output=xml) so the achieved precision can be quoted.
  std::ostringstream text;
  text << deviation;
  ::testing::Test::RecordProperty(out_name + (config.dtype == torch::kFloat64 ? "_f64" : "_f32"), text.str());
  return deviation;
}

using ft_test::expect_error;

TEST(SamplerGolden, Ddpm1000Steps) {
  EXPECT_LE(golden_deviation("ddpm1000_noise", "ddpm1000_out", config_for(1000, ft::SamplerMethod::ddpm)),
            kFloat64Tolerance);
  // float32 chain on the same noise: 1000 steps of rounding stay well inside 1e-5.
  EXPECT_LE(golden_deviation("ddpm1000_noise", "ddpm1000_out",
                             config_for(1000, ft::SamplerMethod::ddpm, torch::kFloat32)),
            1e-5);
}

TEST(SamplerGolden, RespacedDdpm10Steps) {
  EXPECT_LE(golden_deviation("ddpm10_noise", "ddpm10_out", config_for(10, ft::SamplerMethod::ddpm)),
            kFloat64Tolerance);
  EXPECT_LE(golden_deviation("ddpm10_noise", "ddpm10_out",
                             config_for(10, ft::SamplerMethod::ddpm, torch::kFloat32)),
            1e-5);
}

TEST(SamplerGolden, SoftInpaintingDdpm10Steps) {
  ft::SampleHooks hooks;
  hooks.inpaint_mask = golden("inpaint_mask");  // [2, 6, 1], broadcast over features
  hooks.inpaint_target = golden("inpaint_target");
  EXPECT_LE(
      golden_deviation("ddpm10_noise", "ddpm10_inpaint_out", config_for(10, ft::SamplerMethod::ddpm), hooks),
      kFloat64Tolerance);
}

TEST(SamplerGolden, Ddim10Steps) {
  EXPECT_LE(golden_deviation("ddim10_noise", "ddim10_out", config_for(10, ft::SamplerMethod::ddim)),
            kFloat64Tolerance);
  EXPECT_LE(golden_deviation("ddim10_noise", "ddim10_out",
                             config_for(10, ft::SamplerMethod::ddim, torch::kFloat32)),
            1e-5);
}

TEST(SamplerGolden, PartialRenoisingAtNineTenths) {
  ft::SampleHooks hooks;
  hooks.x_start = golden("partial_x_start");
  auto ddpm = config_for(10, ft::SamplerMethod::ddpm);
  ddpm.start_fraction = 0.9;
  EXPECT_LE(golden_deviation("ddpm10_partial_noise", "ddpm10_partial_out", ddpm, hooks), kFloat64Tolerance);
  auto ddim = config_for(10, ft::SamplerMethod::ddim);
  ddim.start_fraction = 0.9;
  EXPECT_LE(golden_deviation("ddim10_partial_noise", "ddim10_partial_out", ddim, hooks), kFloat64Tolerance);
}

// DDIM's σ² = η²·β̃: at η = 1 each step is the DDPM posterior written another way, so on the same noise
// it must reproduce the numpy DDPM chain.
TEST(SamplerGolden, DdimAtEtaOneIsTheDdpmChain) {
  auto config = config_for(10, ft::SamplerMethod::ddim);
  config.eta = 1.0;
  EXPECT_LE(golden_deviation("ddpm10_noise", "ddpm10_out", config), 1e-10);
}

TEST(Sampler, DdimEtaInBetweenDrawsEveryStepAndLiesBetweenTheTwo) {
  const std::vector<int64_t> shape{2, 6, 5};
  FixedNoise noise{golden("ddpm10_noise")};   // 10 draws: x_T and one per step k > 0
  auto sample_with = [&](double eta) {
    noise.taken = 0;
    ft::SampleHooks hooks;
    hooks.noise = noise.hook();
    auto config = config_for(10, ft::SamplerMethod::ddim);
    config.eta = eta;
    return ft::sample(analytic_x0, shape, base_schedule(), config, hooks);
  };
  const torch::Tensor deterministic = sample_with(0.0);
  EXPECT_EQ(noise.taken, 1);
  const torch::Tensor half = sample_with(0.5);
  EXPECT_EQ(noise.taken, 10);
  const torch::Tensor full = sample_with(1.0);
  const double to_deterministic = (half - deterministic).norm().item<double>();
  const double to_full = (half - full).norm().item<double>();
  const double apart = (full - deterministic).norm().item<double>();
  EXPECT_GT(to_deterministic, 0.05 * apart);
  EXPECT_GT(to_full, 0.05 * apart);
  EXPECT_LT(to_deterministic, apart);
  EXPECT_LT(to_full, apart);
}

TEST(Sampler, SmoothingRemovesFrameJitterButKeepsSlowMotionInPlace) {
  const torch::Tensor frame = torch::arange(40, torch::kFloat64).view({1, 40, 1});
  const torch::Tensor ramp = 0.05 * frame;                                      // slow, steady motion
  const torch::Tensor jitter = torch::where(frame.remainder(2) == 0, 1.0, -1.0).to(torch::kFloat64);
  const torch::Tensor smoothed = ft::smooth_over_time(torch::cat({ramp, ramp + 0.2 * jitter}, 2), 0.6);
  const torch::Tensor inner = smoothed.narrow(1, 3, 34);   // away from the replicated edges
  // A symmetric kernel keeps a straight line where it is: no lag, no change of speed.
  EXPECT_LT((inner.select(2, 0) - ramp.narrow(1, 3, 34).squeeze(2)).abs().max().item<double>(), 1e-12);
  // The frame-to-frame alternation keeps a third of its size at σ = 0.6 frames: the kernel's gain at
  // the Nyquist rate, (1 − 2e^(−1/0.72) + 2e^(−4/0.72)) / (1 + 2e^(−1/0.72) + 2e^(−4/0.72)) = 0.338.
  const double left = (inner.select(2, 1) - inner.select(2, 0)).abs().max().item<double>();
  EXPECT_NEAR(left, 0.2 * 0.338, 0.2 * 0.002);
  EXPECT_TRUE(torch::equal(ft::smooth_over_time(ramp, 0.0), ramp));
  ft_test::expect_error([] { ft::smooth_over_time(torch::zeros({4, 3}), 1.0); }, "[B, N, D]");
  ft_test::expect_error([] { ft::smooth_over_time(torch::zeros({1, 4, 3}), -1.0); }, "sigma must be ≥ 0");
}

TEST(Sampler, SmoothingKeepsInpaintedFramesExact) {
  const std::vector<int64_t> shape{2, 12, 3};
  auto config = config_for(5, ft::SamplerMethod::ddim, torch::kFloat32);
  config.seed = 3;
  ft::SampleHooks hooks;
  hooks.inpaint_target = torch::randn(shape, torch::kFloat32);
  hooks.inpaint_mask = torch::zeros({2, 12, 1});
  hooks.inpaint_mask.narrow(1, 0, 4).fill_(1.0);   // the first four frames are given
  const torch::Tensor plain = ft::sample(analytic_x0, shape, base_schedule(), config, hooks);
  config.smoothing = 1.0;
  const torch::Tensor smoothed = ft::sample(analytic_x0, shape, base_schedule(), config, hooks);
  EXPECT_TRUE(torch::equal(smoothed.narrow(1, 0, 4), hooks.inpaint_target.narrow(1, 0, 4)));
  EXPECT_GT((smoothed - plain).narrow(1, 4, 8).abs().max().item<double>(), 1e-3);
}

TEST(Sampler, WeightedSmoothingActsOnlyWhereItsWeightIs) {
  // Item 0 is smoothed on its last six frames only, item 1 everywhere: weight 0 leaves a frame as the
  // chain made it, weight 1 gives the full filter, and `smoothing` then applies on top.
  const std::vector<int64_t> shape{2, 12, 3};
  auto config = config_for(5, ft::SamplerMethod::ddpm, torch::kFloat64);
  config.seed = 4;
  const torch::Tensor plain = ft::sample(analytic_x0, shape, base_schedule(), config);
  ft::SampleHooks hooks;
  hooks.smoothing_weight = torch::zeros({2, 12, 1}, torch::kFloat64);
  hooks.smoothing_weight[0].narrow(0, 6, 6).fill_(1.0);
  hooks.smoothing_weight[1].fill_(1.0);
  config.weighted_smoothing = 1.2;
  const torch::Tensor weighted = ft::sample(analytic_x0, shape, base_schedule(), config, hooks);
  const torch::Tensor full = ft::smooth_over_time(plain, 1.2);
  EXPECT_TRUE(torch::equal(weighted[0].narrow(0, 0, 6), plain[0].narrow(0, 0, 6)));
  EXPECT_TRUE(torch::allclose(weighted[0].narrow(0, 6, 6), full[0].narrow(0, 6, 6), 0, 1e-12));
  EXPECT_TRUE(torch::allclose(weighted[1], full[1], 0, 1e-12));
  EXPECT_GT((full - plain).abs().max().item<double>(), 1e-3);   // the filter changes this chain
  // Without a weight the setting does nothing (generate only gives one where there is speech).
  EXPECT_TRUE(torch::equal(ft::sample(analytic_x0, shape, base_schedule(), config), plain));
  config.smoothing = 0.8;
  const torch::Tensor both = ft::sample(analytic_x0, shape, base_schedule(), config, hooks);
  EXPECT_TRUE(torch::allclose(both, ft::smooth_over_time(weighted, 0.8), 0, 1e-12));
}

TEST(Sampler, SameSeedSameMotionOtherSeedOther) {
  auto config = config_for(20, ft::SamplerMethod::ddpm, torch::kFloat32);
  config.seed = 11;
  const auto a = ft::sample(analytic_x0, {2, 6, 5}, base_schedule(), config);
  const auto b = ft::sample(analytic_x0, {2, 6, 5}, base_schedule(), config);
  config.seed = 12;
  const auto c = ft::sample(analytic_x0, {2, 6, 5}, base_schedule(), config);
  EXPECT_TRUE(torch::equal(a, b));
  EXPECT_FALSE(torch::equal(a, c));
  EXPECT_EQ(a.scalar_type(), torch::kFloat32);
  EXPECT_TRUE(torch::isfinite(a).all().item<bool>());
}

TEST(Sampler, ProgressReportsEveryStepWithNetworkTimesteps) {
  const auto config = config_for(50, ft::SamplerMethod::ddim, torch::kFloat32);
  const auto expected_t = ft::evenly_spaced_timesteps(1000, 50);
  std::vector<int> steps, timesteps, seen_by_network;
  ft::SampleHooks hooks;
  hooks.progress = [&](const ft::SampleProgress& p) {
    EXPECT_EQ(p.total, 50);
    ASSERT_NE(p.x0_hat, nullptr);
    EXPECT_EQ(p.x0_hat->sizes(), (at::IntArrayRef{1, 4, 3}));
    steps.push_back(p.step);
    timesteps.push_back(p.timestep);
  };
  auto predictor = [&](const torch::Tensor& x, const torch::Tensor& t) {
    EXPECT_EQ(t.scalar_type(), torch::kInt64);
    EXPECT_EQ(t.sizes(), (at::IntArrayRef{1}));
    seen_by_network.push_back(static_cast<int>(t[0].item<int64_t>()));
    return analytic_x0(x, t);
  };
  ft::sample(predictor, {1, 4, 3}, base_schedule(), config, hooks);
  ASSERT_EQ(steps.size(), 50u);
  for (int i = 0; i < 50; ++i) {
    EXPECT_EQ(steps[static_cast<std::size_t>(i)], i + 1);
    EXPECT_EQ(timesteps[static_cast<std::size_t>(i)], expected_t[static_cast<std::size_t>(49 - i)]);
  }
  EXPECT_EQ(seen_by_network, timesteps);
}

TEST(Sampler, SecondTakeOfFullChainStartsAt899) {
  auto config = config_for(1000, ft::SamplerMethod::ddpm, torch::kFloat32);
  config.start_fraction = 0.9;
  ft::SampleHooks hooks;
  hooks.x_start = torch::zeros({1, 2, 2});
  std::vector<int> seen;
  auto predictor = [&](const torch::Tensor& x, const torch::Tensor& t) {
    seen.push_back(static_cast<int>(t[0].item<int64_t>()));
    return analytic_x0(x, t);
  };
  ft::sample(predictor, {1, 2, 2}, base_schedule(), config, hooks);
  ASSERT_EQ(seen.size(), 900u);
  EXPECT_EQ(seen.front(), 899);
  EXPECT_EQ(seen.back(), 0);
}

TEST(Sampler, CancelStopsAfterTheFlaggedStep) {
  std::atomic<bool> cancel{false};
  int predictions = 0;
  ft::SampleHooks hooks;
  hooks.cancel = &cancel;
  hooks.progress = [&](const ft::SampleProgress& p) {
    if (p.step == 3) cancel = true;
  };
  auto predictor = [&](const torch::Tensor& x, const torch::Tensor& t) {
    ++predictions;
    return analytic_x0(x, t);
  };
  EXPECT_THROW(
      ft::sample(predictor, {1, 3, 2}, base_schedule(), config_for(10, ft::SamplerMethod::ddpm), hooks),
      ft::Cancelled);
  EXPECT_EQ(predictions, 3);
}

TEST(Sampler, FullMaskReturnsTheTargetExactly) {
  ft::SampleHooks hooks;
  hooks.inpaint_target = torch::randn({2, 5, 4}, torch::kFloat32);
  hooks.inpaint_mask = torch::ones({2, 5, 4});
  for (auto method : {ft::SamplerMethod::ddpm, ft::SamplerMethod::ddim}) {
    for (int steps : {1000, 25}) {
      const auto out = ft::sample(analytic_x0, {2, 5, 4}, base_schedule(),
                                  config_for(steps, method, torch::kFloat32), hooks);
      EXPECT_TRUE(torch::equal(out, hooks.inpaint_target)) << steps;
    }
  }
}

TEST(Sampler, EditHookSeesEveryStepBeforeThePosterior) {
  std::vector<int> ks;
  ft::SampleHooks hooks;
  hooks.edit_x0 = [&](torch::Tensor& x0, int k) {
    ks.push_back(k);
    x0 = torch::full_like(x0, 0.25);  // reassignment must be honoured, not only in-place edits
  };
  const auto out =
      ft::sample(analytic_x0, {1, 3, 2}, base_schedule(), config_for(5, ft::SamplerMethod::ddpm), hooks);
  EXPECT_EQ(ks, (std::vector<int>{4, 3, 2, 1, 0}));
  EXPECT_TRUE(torch::equal(out, torch::full({1, 3, 2}, 0.25, torch::kFloat64)));
}

TEST(Sampler, OneStepPredictsFromPureNoiseAtTheLastTimestep) {
  std::vector<int> seen;
  auto predictor = [&](const torch::Tensor& x, const torch::Tensor& t) {
    seen.push_back(static_cast<int>(t[0].item<int64_t>()));
    return analytic_x0(x, t);
  };
  ft::sample(predictor, {1, 2, 2}, base_schedule(), config_for(1, ft::SamplerMethod::ddpm));
  EXPECT_EQ(seen, std::vector<int>{999});
}

TEST(Sampler, RejectsBadConfigurationClearly) {
  const auto& base = base_schedule();
  const std::vector<int64_t> shape{2, 4, 3};
  auto run = [&](ft::SamplerConfig config, ft::SampleHooks hooks = {}) {
    ft::sample(analytic_x0, shape, base, config, hooks);
  };
  expect_error([&] { run(config_for(0, ft::SamplerMethod::ddpm)); }, "steps must be positive");
  expect_error([&] { run(config_for(1001, ft::SamplerMethod::ddpm)); }, "exceeds");
  auto partial = config_for(10, ft::SamplerMethod::ddpm);
  for (double bad : {0.0, -0.5, 1.5}) {
    partial.start_fraction = bad;
    expect_error([&] { run(partial); }, "start_fraction");
  }
  auto stochastic = config_for(10, ft::SamplerMethod::ddim);
  for (double bad : {-0.1, 1.5, std::nan("")}) {
    stochastic.eta = bad;
    expect_error([&] { run(stochastic); }, "eta must lie in [0, 1]");
  }
  stochastic.eta = 0.0;
  for (double bad : {-0.5, ft::kMaxSmoothingFrames + 1}) {
    stochastic.smoothing = bad;
    expect_error([&] { run(stochastic); }, "smoothing must lie in [0, 10");
  }
  stochastic.smoothing = 0.0;
  stochastic.weighted_smoothing = ft::kMaxSmoothingFrames + 1;
  expect_error([&] { run(stochastic); }, "weighted_smoothing must lie in [0, 10");
  stochastic.weighted_smoothing = 1.0;
  ft::SampleHooks weights;
  weights.smoothing_weight = torch::ones({2, 3, 1});
  expect_error([&] { run(stochastic, weights); }, "smoothing_weight must be [2, 4, 1]");
  weights.smoothing_weight = torch::full({2, 4, 1}, 1.5);
  expect_error([&] { run(stochastic, weights); }, "smoothing_weight values must lie in [0, 1]");
  partial.start_fraction = 0.01;  // rounds to zero of 10 steps
  ft::SampleHooks with_start;
  with_start.x_start = torch::zeros({2, 4, 3});
  expect_error([&] { run(partial, with_start); }, "leaves no step");
  partial.start_fraction = 0.5;
  expect_error([&] { run(partial); }, "x_start");
  ft::SampleHooks wrong_start;
  wrong_start.x_start = torch::zeros({2, 4, 2});
  expect_error([&] { run(partial, wrong_start); }, "x_start shape");

  ft::SampleHooks mask_only;
  mask_only.inpaint_mask = torch::ones({2, 4, 3});
  expect_error([&] { run(config_for(5, ft::SamplerMethod::ddpm), mask_only); }, "both");
  ft::SampleHooks bad_mask;
  bad_mask.inpaint_target = torch::zeros({2, 4, 3});
  bad_mask.inpaint_mask = torch::ones({2, 3, 3});
  expect_error([&] { run(config_for(5, ft::SamplerMethod::ddpm), bad_mask); }, "inpaint_mask shape");
  bad_mask.inpaint_mask = torch::full({2, 4, 1}, 1.5);
  expect_error([&] { run(config_for(5, ft::SamplerMethod::ddpm), bad_mask); }, "[0, 1]");
  ft::SampleHooks bad_target;
  bad_target.inpaint_target = torch::zeros({2, 4});
  bad_target.inpaint_mask = torch::ones({2, 4, 3});
  expect_error([&] { run(config_for(5, ft::SamplerMethod::ddpm), bad_target); }, "inpaint_target shape");

  ft::SampleHooks bad_noise;
  bad_noise.noise = [](at::IntArrayRef) { return torch::zeros({3}); };
  expect_error([&] { run(config_for(5, ft::SamplerMethod::ddpm), bad_noise); }, "noise hook returned");
  expect_error(
      [&] {
        ft::sample(analytic_x0, {2, 4}, base, config_for(5, ft::SamplerMethod::ddpm));
      },
      "[B, N, D]");
  auto wrong_output = [](const torch::Tensor& x, const torch::Tensor&) { return x.narrow(2, 0, 1); };
  expect_error([&] { ft::sample(wrong_output, shape, base, config_for(5, ft::SamplerMethod::ddpm)); },
               "predictor returned");
}

}  // namespace
