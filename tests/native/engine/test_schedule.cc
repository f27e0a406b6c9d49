// Noise schedules: the DESIGN §8 check values, golden arrays from the independent numpy implementation
// (tests/golden/make_sampler_golden.py), respacing and input validation.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "freetalker/base/error.h"
#include "freetalker/engine/schedule.h"
#include "freetalker/io/npy.h"
#include "test_support.h"

namespace {

ft::NpyArray golden(const std::string& name) {
  return ft::read_npy(ft_test::test_data_path("../golden/" + name + ".npy"));
}

// Both sides compute in double with the same libm; 1e-10 relative leaves room for the cancellation in
// β = 1 − ratio at the start of the schedule (ratio ≈ 1 − 4e-5 amplifies one ulp ~2.5e4 times).
void expect_close(double actual, double expected, const std::string& what) {
  EXPECT_LE(std::abs(actual - expected), 1e-10 * std::abs(expected) + 1e-300)
      << what << ": " << actual << " vs " << expected;
}

// The rows make_sampler_golden.py writes, in its order.
std::vector<const std::vector<double>*> schedule_rows(const ft::NoiseSchedule& s) {
  return {&s.betas,
          &s.alphas_cumprod,
          &s.alphas_cumprod_prev,
          &s.posterior_variance,
          &s.posterior_log_variance_clipped,
          &s.posterior_mean_coef1,
          &s.posterior_mean_coef2};
}
const char* const kRowNames[] = {
    "beta", "alpha_bar", "alpha_bar_prev", "posterior_variance", "log_variance_clipped", "coef1", "coef2"};

using ft_test::expect_error;

TEST(Schedule, CosineCheckValuesFromSpec) {
  const auto s = ft::NoiseSchedule::cosine(1000);
  ASSERT_EQ(s.num_steps(), 1000);
  EXPECT_NEAR(s.betas[0], 4.128e-5, 5e-9);
  EXPECT_NEAR(s.alphas_cumprod[899], 0.02409, 5e-6);
  EXPECT_NEAR(s.sqrt_alphas_cumprod[899], 0.1552, 5e-5);
  EXPECT_DOUBLE_EQ(s.betas[999], 0.999);                 // clipped
  EXPECT_NEAR(s.posterior_variance[1], 2.179e-5, 5e-9);  // σ²₁, DESIGN notes §5.2
  EXPECT_EQ(s.posterior_variance[0], 0.0);
  EXPECT_EQ(s.posterior_log_variance_clipped[0], s.posterior_log_variance_clipped[1]);
  EXPECT_EQ(s.alphas_cumprod_prev[0], 1.0);
  EXPECT_EQ(s.posterior_mean_coef2[0], 0.0);
  EXPECT_NEAR(s.posterior_mean_coef1[0], 1.0, 1e-10);
  for (int i = 0; i < 1000; ++i) EXPECT_EQ(s.timestep_map[static_cast<std::size_t>(i)], i);
}

TEST(Schedule, BaseArraysMatchGolden) {
  const auto s = ft::NoiseSchedule::cosine(1000);
  const auto indices = golden("sched_indices");
  const auto expected = golden("sched_base");
  ASSERT_EQ(expected.shape, (std::vector<std::size_t>{7, indices.size()}));
  const auto rows = schedule_rows(s);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (std::size_t j = 0; j < indices.size(); ++j) {
      const auto t = static_cast<std::size_t>(indices.values[j]);
      expect_close((*rows[r])[t], expected.values[r * indices.size() + j],
                   std::string(kRowNames[r]) + "[" + std::to_string(t) + "]");
    }
  }
}

TEST(Schedule, Respaced50MatchesGolden) {
  const auto base = ft::NoiseSchedule::cosine(1000);
  const auto s = base.respaced(ft::evenly_spaced_timesteps(1000, 50));
  const auto map = golden("sched_resp50_map");
  const auto expected = golden("sched_resp50");
  ASSERT_EQ(s.num_steps(), 50);
  ASSERT_EQ(expected.shape, (std::vector<std::size_t>{7, 50}));
  for (std::size_t k = 0; k < 50; ++k) EXPECT_EQ(s.timestep_map[k], static_cast<int>(map.values[k]));
  const auto rows = schedule_rows(s);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (std::size_t k = 0; k < 50; ++k) {
      expect_close((*rows[r])[k], expected.values[r * 50 + k],
                   std::string(kRowNames[r]) + "[" + std::to_string(k) + "]");
    }
  }
}

TEST(Schedule, EvenlySpacedMatchesImprovedDiffusion) {
  const auto counts = golden("spaced_counts");
  const auto steps = golden("spaced_steps");
  std::size_t offset = 0;
  for (double c : counts.values) {
    const int count = static_cast<int>(c);
    const auto got = ft::evenly_spaced_timesteps(1000, count);
    ASSERT_EQ(got.size(), static_cast<std::size_t>(count)) << count;
    for (std::size_t i = 0; i < got.size(); ++i) {
      ASSERT_EQ(got[i], static_cast<int>(steps.values[offset + i])) << "count " << count << " index " << i;
    }
    EXPECT_EQ(got.front(), 0);
    EXPECT_EQ(got.back(), 999);
    offset += got.size();
  }
  EXPECT_EQ(offset, steps.size());
  EXPECT_EQ(ft::evenly_spaced_timesteps(1000, 1), std::vector<int>{999});  // the noisiest step
  expect_error([] { ft::evenly_spaced_timesteps(1000, 0); }, "count 0");
  expect_error([] { ft::evenly_spaced_timesteps(1000, 1001); }, "count 1001");
  expect_error([] { ft::evenly_spaced_timesteps(0, 1); }, "base steps");
}

TEST(Schedule, RespacedKeepsBaseAlphaBar) {
  const auto base = ft::NoiseSchedule::cosine(1000);
  const std::vector<int> kept = {3, 100, 420, 899, 999};
  const auto s = base.respaced(kept);
  EXPECT_EQ(s.timestep_map, kept);
  for (std::size_t k = 0; k < kept.size(); ++k) {
    const auto t = static_cast<std::size_t>(kept[k]);
    EXPECT_NEAR(s.alphas_cumprod[k] / base.alphas_cumprod[t], 1.0, 1e-12) << k;
    EXPECT_NEAR(s.sqrt_one_minus_alphas_cumprod[k], base.sqrt_one_minus_alphas_cumprod[t], 1e-14) << k;
  }
  EXPECT_NEAR(s.betas[0], 1.0 - base.alphas_cumprod[3], 1e-15);
  EXPECT_NEAR(s.betas[2], 1.0 - base.alphas_cumprod[420] / base.alphas_cumprod[100], 1e-15);
}

TEST(Schedule, RespacedWithEveryStepIsTheBase) {
  const auto base = ft::NoiseSchedule::cosine(1000);
  const auto s = base.respaced(ft::evenly_spaced_timesteps(1000, 1000));
  ASSERT_EQ(s.num_steps(), 1000);
  EXPECT_EQ(s.timestep_map, base.timestep_map);
  for (std::size_t i = 0; i < 1000; ++i) {
    EXPECT_NEAR(s.betas[i], base.betas[i], 1e-12 * base.betas[i] + 1e-15) << i;
    EXPECT_NEAR(s.posterior_mean_coef1[i], base.posterior_mean_coef1[i], 1e-9) << i;
  }
}

TEST(Schedule, RespacingTwiceStillMapsToBaseTimesteps) {
  const auto base = ft::NoiseSchedule::cosine(1000);
  const auto fifty = base.respaced(ft::evenly_spaced_timesteps(1000, 50));
  const auto ten = fifty.respaced({0, 10, 49});
  EXPECT_EQ(ten.timestep_map, (std::vector<int>{0, fifty.timestep_map[10], 999}));
  EXPECT_NEAR(ten.alphas_cumprod[1] / base.alphas_cumprod[static_cast<std::size_t>(fifty.timestep_map[10])],
              1.0, 1e-12);
}

TEST(Schedule, OneStepScheduleHasFiniteLogVariance) {
  const auto s = ft::NoiseSchedule::cosine(1000).respaced({999});
  ASSERT_EQ(s.num_steps(), 1);
  EXPECT_TRUE(std::isfinite(s.posterior_log_variance_clipped[0]));
  EXPECT_EQ(s.posterior_mean_coef2[0], 0.0);
}

// A shifted schedule is the plain one at lower SNR: ᾱ/(1 − ᾱ) divided by shift² at every step, so
// a step of a 50-step chain sits where the plain schedule is noisier; shift 1 is the plain one exactly.
TEST(Schedule, ShiftDividesEveryStepsSignalToNoiseRatioBySquaredShift) {
  const auto plain = ft::NoiseSchedule::cosine(1000), unit = ft::NoiseSchedule::cosine(1000, 0.999, 1.0);
  EXPECT_EQ(unit.alphas_cumprod, plain.alphas_cumprod);
  EXPECT_EQ(unit.betas, plain.betas);
  const auto shifted = ft::NoiseSchedule::cosine(1000, 0.999, 4.0);
  const auto snr = [](const ft::NoiseSchedule& s, int t) { return s.alphas_cumprod[t] / (1.0 - s.alphas_cumprod[t]); };
  for (int t : {0, 1, 100, 500, 900, 970, 998, 999})
    EXPECT_NEAR(snr(plain, t) / snr(shifted, t), 16.0, 16.0 * 1e-9) << "t = " << t;
  EXPECT_NEAR(shifted.alphas_cumprod[500], 0.0573, 5e-4);   // plain 0.492: the middle step is mostly noise
  for (int t = 1; t < 1000; ++t) {
    ASSERT_GT(shifted.betas[t], 0.0);
    ASSERT_LT(shifted.alphas_cumprod[t], shifted.alphas_cumprod[t - 1]);
    ASSERT_GT(shifted.posterior_variance[t], 0.0);
  }
  // Respacing keeps the shifted ᾱ at the kept steps, as for the plain schedule.
  const auto draft = shifted.respaced(ft::evenly_spaced_timesteps(1000, 50));
  for (int k = 0; k < draft.num_steps(); ++k)
    EXPECT_NEAR(draft.alphas_cumprod[k], shifted.alphas_cumprod[draft.timestep_map[k]], 1e-15);
}

TEST(Schedule, RejectsBadInput) {
  const auto base = ft::NoiseSchedule::cosine(10);
  expect_error([] { ft::NoiseSchedule::from_betas({}); }, "no betas");
  expect_error([] { ft::NoiseSchedule::from_betas({0.1, 0.0}); }, "beta[1]");
  expect_error([] { ft::NoiseSchedule::from_betas({1.5}); }, "beta[0]");
  expect_error([] { ft::NoiseSchedule::from_betas({std::numeric_limits<double>::quiet_NaN()}); }, "beta[0]");
  expect_error([] { ft::NoiseSchedule::cosine(0); }, "steps");
  expect_error([] { ft::NoiseSchedule::cosine(10, 1.5); }, "max_beta");
  expect_error([] { ft::NoiseSchedule::cosine(10, 0.999, 0.5); }, "shift");
  expect_error([] { ft::NoiseSchedule::cosine(10, 0.999, 65.0); }, "shift");
  expect_error([] { ft::NoiseSchedule::cosine(10, 0.999, std::numeric_limits<double>::quiet_NaN()); }, "shift");
  expect_error([&] { base.respaced({}); }, "no timesteps");
  expect_error([&] { base.respaced({0, 10}); }, "timestep 10");
  expect_error([&] { base.respaced({-1, 3}); }, "timestep -1");
  expect_error([&] { base.respaced({4, 2}); }, "sorted");
  expect_error([&] { base.respaced({2, 2}); }, "sorted");
  EXPECT_NO_THROW(ft::NoiseSchedule::from_betas({0.5, 1.0}));
}

}  // namespace
