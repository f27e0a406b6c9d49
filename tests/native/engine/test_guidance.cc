// Text guidance (paper eq. 2): γ = 0 and γ = 1 are bit-exact single branches, mixed γ blends the two
// branches of one batched forward, items without text always use ∅, and bad conditions fail clearly.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "engine/tiny_model.h"
#include "freetalker/base/error.h"
#include "freetalker/engine/denoiser.h"
#include "freetalker/engine/guidance.h"
#include "freetalker/engine/sampler.h"
#include "freetalker/engine/schedule.h"
#include "freetalker/motion/motion_features.h"
#include "test_support.h"

namespace {

constexpr int64_t kFrames = 6;

ft::Denoiser small_net() {
  at::set_num_threads(1);
  torch::manual_seed(21);
  ft::Denoiser net(tiny_denoiser_config(1, 8));
  net->eval();
  return net;
}

struct Batch {
  torch::Tensor x_t, t, text, audio;
};

Batch random_batch(const ft::Denoiser& net, int64_t items) {
  torch::manual_seed(5);
  const auto& c = net->config();
  return {torch::randn({items, kFrames, c.motion_dim}), torch::randint(0, 1000, {items}),
          torch::randn({items, c.text_dim}), torch::randn({items, kFrames, c.audio_dim})};
}

torch::Tensor forward(ft::Denoiser& net, const Batch& b, const torch::Tensor& text) {
  torch::NoGradGuard no_grad;
  return net->forward(b.x_t, b.t, text, b.audio);
}

ft::GuidedConditions conditions(const Batch& b, std::vector<bool> has_text, std::vector<double> gamma) {
  return {b.text, std::move(has_text), b.audio, std::move(gamma)};
}

using ft_test::expect_error;

// A guided student (guidance_max 3) whose γ input carries weight, so a wrong γ would show.
ft::Denoiser guided_net() {
  at::set_num_threads(1);
  torch::manual_seed(21);
  ft::DenoiserConfig config = tiny_denoiser_config(1, 8);
  config.guidance_max = 3.0;
  ft::Denoiser net(config);
  {
    torch::NoGradGuard no_grad;
    net->named_parameters()["guidance_mlp.2.weight"].normal_(0, 0.5);
  }
  net->eval();
  return net;
}

torch::Tensor forward_at(ft::Denoiser& net, const Batch& b, const torch::Tensor& text, std::vector<double> gamma) {
  torch::NoGradGuard no_grad;
  return net->forward(b.x_t, b.t, text, b.audio, torch::tensor(gamma, torch::kFloat));
}

// The student learnt the guided prediction: one row per item, γ as its input (∅ rows at 1), no ∅ mix.
TEST(Guidance, AGuidedStudentRunsOneRowPerItemWithGammaAsItsInput) {
  auto net = guided_net();
  const Batch b = random_batch(net, 4);
  const ft::GuidedConditions c = conditions(b, {true, true, false, true}, {2.5, 1.0, 2.0, 0.0});
  EXPECT_EQ(ft::guided_forward_rows(c, 3.0), 4);
  EXPECT_EQ(ft::guided_forward_rows(c), 5);  // an unguided model mixes both branches for γ 2.5
  const torch::Tensor got = ft::guided_predictor(net, c)(b.x_t, b.t);
  torch::Tensor text = b.text.clone();
  text[2].zero_(), text[3].zero_();
  EXPECT_TRUE(torch::allclose(got, forward_at(net, b, text, {2.5, 1.0, 1.0, 1.0}), 1e-5, 1e-6));
}

// Beyond the γ it learnt, the straight line of eq. 2 continues: ∅ + (γ / γ_max)·(x̂0(γ_max) − ∅).
TEST(Guidance, BeyondItsRangeAGuidedStudentExtrapolatesFromNull) {
  auto net = guided_net();
  const Batch b = random_batch(net, 2);
  const ft::GuidedConditions c = conditions(b, {true, true}, {6.0, 3.0});
  EXPECT_EQ(ft::guided_forward_rows(c, 3.0), 3);
  const torch::Tensor got = ft::guided_predictor(net, c)(b.x_t, b.t);
  const torch::Tensor at_max = forward_at(net, b, b.text, {3.0, 3.0});
  const torch::Tensor null = forward_at(net, b, torch::zeros_like(b.text), {1.0, 1.0});
  EXPECT_TRUE(torch::allclose(got[0], null[0] + 2.0 * (at_max[0] - null[0]), 1e-4, 1e-5));
  EXPECT_TRUE(torch::allclose(got[1], at_max[1], 1e-5, 1e-6));
}

TEST(Guidance, GammaZeroIsExactlyTheSpeechOnlyBranch) {
  auto net = small_net();
  const Batch b = random_batch(net, 3);
  const auto predict = ft::guided_predictor(net, conditions(b, {true, true, true}, {0.0, 0.0, 0.0}));
  EXPECT_TRUE(torch::equal(predict(b.x_t, b.t), forward(net, b, torch::zeros_like(b.text))));
}

TEST(Guidance, GammaOneIsExactlyTheTextBranch) {
  auto net = small_net();
  const Batch b = random_batch(net, 3);
  const auto predict = ft::guided_predictor(net, conditions(b, {true, true, true}, {1.0, 1.0, 1.0}));
  EXPECT_TRUE(torch::equal(predict(b.x_t, b.t), forward(net, b, b.text)));
}

TEST(Guidance, ItemsWithoutTextUseNullTextWhateverTheirGamma) {
  auto net = small_net();
  const Batch b = random_batch(net, 2);  // b.text is non-zero: it must be ignored
  const auto predict = ft::guided_predictor(net, conditions(b, {false, false}, {1.0, 2.5}));
  EXPECT_TRUE(torch::equal(predict(b.x_t, b.t), forward(net, b, torch::zeros_like(b.text))));
}

TEST(Guidance, MixedGammaBlendsBothBranchesPerItem) {
  auto net = small_net();
  const Batch b = random_batch(net, 4);
  const std::vector<double> gamma = {0.5, 1.0, 2.5, 0.7};
  const auto predict = ft::guided_predictor(net, conditions(b, {true, true, true, false}, gamma));
  const torch::Tensor got = predict(b.x_t, b.t);
  const torch::Tensor with_text = forward(net, b, b.text);
  const torch::Tensor without_text = forward(net, b, torch::zeros_like(b.text));
  // Different batch compositions may round differently, so these compare to float32 precision.
  for (int64_t i = 0; i < 3; ++i) {
    const double g = gamma[static_cast<std::size_t>(i)];
    const torch::Tensor expected = g * with_text[i] + (1.0 - g) * without_text[i];
    EXPECT_TRUE(torch::allclose(got[i], expected, 1e-5, 1e-5)) << "item " << i;
  }
  EXPECT_TRUE(torch::allclose(got[3], without_text[3], 1e-5, 1e-5));
  EXPECT_FALSE(torch::allclose(got[0], with_text[0], 1e-3, 1e-3));  // guidance really changed something
}

TEST(Guidance, OneBatchedForwardWithAnExtraRowOnlyWhereBranchesMix) {
  auto net = small_net();
  const Batch b = random_batch(net, 5);
  EXPECT_EQ(
      ft::guided_forward_rows(conditions(b, {true, true, true, false, false}, {0.0, 1.0, 0.5, 0.5, 1.0})), 6);
  EXPECT_EQ(
      ft::guided_forward_rows(conditions(b, {true, true, true, true, true}, {2.0, 2.0, 2.0, 2.0, -1.0})), 10);
  EXPECT_EQ(ft::guided_forward_rows(conditions(b, {false, false, false, false, false}, {2.0, 0, 0, 0, 0})),
            5);
}

TEST(Guidance, PredictorDoesNotRecordGradients) {
  auto net = small_net();
  const Batch b = random_batch(net, 2);
  const auto predict = ft::guided_predictor(net, conditions(b, {true, true}, {0.5, 1.0}));
  EXPECT_FALSE(predict(b.x_t, b.t).requires_grad());
}

TEST(Guidance, DrivesTheSamplerEndToEnd) {
  auto net = small_net();
  const Batch b = random_batch(net, 2);
  ft::SamplerConfig config;
  config.steps = 4;
  config.method = ft::SamplerMethod::ddim;
  config.seed = 9;
  const auto predict = ft::guided_predictor(net, conditions(b, {true, false}, {0.5, 1.0}));
  const auto schedule = ft::NoiseSchedule::cosine(1000);
  const torch::Tensor a = ft::sample(predict, {2, kFrames, 659}, schedule, config);
  const torch::Tensor again = ft::sample(predict, {2, kFrames, 659}, schedule, config);
  EXPECT_EQ(a.sizes(), (at::IntArrayRef{2, kFrames, 659}));
  EXPECT_TRUE(torch::isfinite(a).all().item<bool>());
  EXPECT_TRUE(torch::equal(a, again));
}

TEST(Guidance, RejectsInconsistentConditions) {
  auto net = small_net();
  const Batch b = random_batch(net, 2);
  expect_error([&] { ft::guided_predictor(net, conditions(b, {true}, {1.0, 1.0})); }, "has_text");
  expect_error([&] { ft::guided_predictor(net, conditions(b, {true, true}, {1.0})); }, "gamma");
  expect_error(
      [&] {
        ft::guided_predictor(net,
                             conditions(b, {true, true}, {1.0, std::numeric_limits<double>::infinity()}));
      },
      "not finite");
  ft::GuidedConditions wrong_audio = conditions(b, {true, true}, {1.0, 1.0});
  wrong_audio.audio = b.audio.narrow(0, 0, 1);
  expect_error([&] { ft::guided_predictor(net, wrong_audio); }, "audio batch");
  wrong_audio.audio = b.audio[0];
  expect_error([&] { ft::guided_predictor(net, wrong_audio); }, "audio must be");
  ft::GuidedConditions no_text = conditions(b, {true, true}, {1.0, 1.0});
  no_text.text = torch::Tensor();
  expect_error([&] { ft::guided_predictor(net, no_text); }, "text must be");

  const auto predict = ft::guided_predictor(net, conditions(b, {true, true}, {0.5, 1.0}));
  expect_error([&] { predict(b.x_t.narrow(0, 0, 1), b.t.narrow(0, 0, 1)); }, "x_t must be");
  expect_error([&] { predict(b.x_t.narrow(1, 0, 3), b.t); }, "x_t must be");
  expect_error([&] { predict(b.x_t, b.t.narrow(0, 0, 1)); }, "t must be");
}

// Speech guidance: x̂0 + (s − 1)·(D(c, a) − D(c, 0)) with c each item's primary text, for items with
// speech; items on silence and s = 1 are untouched, and the silent rows are left out below speech_from.
TEST(Guidance, SpeechGuidanceAmplifiesWhatSpeechAddsToEachItemsOwnBranch) {
  auto net = small_net();
  Batch b = random_batch(net, 3);
  b.audio[2].zero_();  // item 2 has no speech: nothing to amplify
  ft::GuidedConditions c = conditions(b, {true, false, true}, {1.0, 1.0, 0.5});
  c.speech_scale = 2.5;
  EXPECT_EQ(ft::guided_forward_rows(c), 3 + 1 + 2);  // item 2's ∅ row; silent rows for items 0 and 1
  const torch::Tensor got = ft::guided_predictor(net, c)(b.x_t, b.t);

  const torch::Tensor with_text = forward(net, b, b.text), without_text = forward(net, b, torch::zeros_like(b.text));
  Batch silent = b;
  silent.audio = torch::zeros_like(b.audio);
  const torch::Tensor text_on_silence = forward(net, silent, b.text);
  const torch::Tensor null_on_silence = forward(net, silent, torch::zeros_like(b.text));
  const torch::Tensor upper = ft::speech_guidance_columns(net->config().motion_dim);   // the legs stay as predicted
  EXPECT_TRUE(torch::allclose(got[0], with_text[0] + 1.5 * upper * (with_text[0] - text_on_silence[0]), 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(got[1], without_text[1] + 1.5 * upper * (without_text[1] - null_on_silence[1]), 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(got[2], 0.5 * with_text[2] + 0.5 * without_text[2], 1e-5, 1e-5));

  ft::GuidedConditions off = conditions(b, {true, false, true}, {1.0, 1.0, 0.5});
  off.speech_scale = 1.0;
  EXPECT_EQ(ft::guided_forward_rows(off), 4);
}

// Gestures are the upper body's: the root, the legs and the foot contacts are not strengthened, so
// stronger speech does not slide the feet; the spine, arms, hands and head are.
TEST(Guidance, SpeechGuidanceStrengthensTheUpperBodyAndLeavesRootLegsAndFeetAlone) {
  using L = ft::FeatureLayout;
  const torch::Tensor columns = ft::speech_guidance_columns(L::kDim);
  ASSERT_EQ(columns.numel(), L::kDim);
  const auto value = [&](int column) { return columns[column].item<float>(); };
  for (int joint : {0, 1, 2, 4, 5, 7, 8, 10, 11})
    for (int column : ft::joint_feature_columns(joint)) EXPECT_EQ(value(column), 0.0f) << "joint " << joint << " column " << column;
  for (int joint : {3, 6, 9, 12, 15, 16, 19, 21, 40})   // spine, neck, head, shoulder, elbow, wrist, a finger
    for (int column : ft::joint_feature_columns(joint)) EXPECT_EQ(value(column), 1.0f) << "joint " << joint;
  for (int c = L::kContacts; c < L::kDim; ++c) EXPECT_EQ(value(c), 0.0f);
  EXPECT_EQ(value(L::kRootYawVelocity), 0.0f);
  EXPECT_EQ(value(L::kRootHeight), 0.0f);
  EXPECT_TRUE(torch::equal(ft::speech_guidance_columns(12), torch::ones({12})));   // no joints to tell apart

  auto net = small_net();
  const Batch b = random_batch(net, 1);
  ft::GuidedConditions c = conditions(b, {false}, {0.0});
  c.speech_scale = 4.0;
  const torch::Tensor got = ft::guided_predictor(net, c)(b.x_t, b.t), plain = forward(net, b, torch::zeros_like(b.text));
  const torch::Tensor legs = torch::tensor(ft::joint_feature_columns(7), torch::kInt64);   // the left ankle
  const torch::Tensor wrist = torch::tensor(ft::joint_feature_columns(21), torch::kInt64);
  EXPECT_TRUE(torch::allclose(got.index_select(2, legs), plain.index_select(2, legs), 1e-5, 1e-5));
  EXPECT_FALSE(torch::allclose(got.index_select(2, wrist), plain.index_select(2, wrist), 1e-3, 1e-3));
  ft_test::expect_error([] { ft::joint_feature_columns(55); }, "joint 55");
}

// The batch with every item at network timestep t: either side of a guidance interval's bound.
Batch at_timestep(const Batch& b, int64_t t) {
  Batch out = b;
  out.t = torch::full({b.x_t.size(0)}, t, torch::kInt64);
  return out;
}

TEST(Guidance, SpeechGuidanceOnlyFromItsTimestepOn) {
  auto net = small_net();
  Batch b = random_batch(net, 2);
  ft::GuidedConditions c = conditions(b, {false, false}, {0.0, 0.0});
  c.speech_scale = 3.0;
  c.speech_from = 500;
  const auto predict = ft::guided_predictor(net, c);
  const Batch at_low = at_timestep(b, 499), at_high = at_timestep(b, 500);
  const torch::Tensor &low = at_low.t, &high = at_high.t;
  EXPECT_TRUE(torch::equal(predict(b.x_t, low), forward(net, at_low, torch::zeros_like(b.text))));
  EXPECT_FALSE(torch::allclose(predict(b.x_t, high), forward(net, at_high, torch::zeros_like(b.text))));
  c.speech_scale = std::numeric_limits<double>::quiet_NaN();
  expect_error([&] { ft::guided_predictor(net, c); }, "speech_scale is not finite");
}

// A text guidance interval: γ > 1 extrapolates from text_from on; below it the item is its plain text
// prediction (γ capped at 1), computed without the ∅ rows when every mixing item has γ > 1, while a
// γ < 1 item keeps its mix on every step.
TEST(Guidance, TextGuidanceAboveOneOnlyFromItsTimestepOn) {
  auto net = small_net();
  Batch b = random_batch(net, 2);
  ft::GuidedConditions strong = conditions(b, {true, true}, {2.5, 4.0});
  strong.text_from = 500;
  const auto predict = ft::guided_predictor(net, strong);
  const Batch at_low = at_timestep(b, 499), at_high = at_timestep(b, 500);
  const torch::Tensor &low = at_low.t, &high = at_high.t;
  EXPECT_TRUE(torch::equal(predict(b.x_t, low), forward(net, at_low, b.text)));  // one branch, bit-exact
  const torch::Tensor with_text = forward(net, at_high, b.text), without_text = forward(net, at_high, torch::zeros_like(b.text));
  const torch::Tensor got = predict(b.x_t, high);
  EXPECT_TRUE(torch::allclose(got[0], 2.5 * with_text[0] - 1.5 * without_text[0], 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(got[1], 4.0 * with_text[1] - 3.0 * without_text[1], 1e-5, 1e-5));

  ft::GuidedConditions mixed = conditions(b, {true, true}, {0.5, 2.5});
  mixed.text_from = 500;
  const torch::Tensor below = ft::guided_predictor(net, mixed)(b.x_t, low);
  const torch::Tensor low_with = forward(net, at_low, b.text), low_without = forward(net, at_low, torch::zeros_like(b.text));
  EXPECT_TRUE(torch::allclose(below[0], 0.5 * low_with[0] + 0.5 * low_without[0], 1e-5, 1e-5));  // γ < 1 kept
  EXPECT_TRUE(torch::allclose(below[1], low_with[1], 1e-5, 1e-5));                                 // γ 2.5 capped
}

// Below text_from the ∅ rows of γ > 1 items would only be weighted 0: the forward leaves them out and
// keeps those of γ < 1 items, which mix on every step; silent rows join from speech_from on.
TEST(Guidance, BelowTextFromOnlyItemsUnderOneRunTheirNullRows) {
  auto net = small_net();
  Batch b = random_batch(net, 3);
  ft::GuidedConditions c = conditions(b, {true, true, true}, {0.5, 2.5, 4.0});
  c.text_from = 500;
  EXPECT_EQ(ft::guided_forward_rows(c, 0.0, 500), 6);
  EXPECT_EQ(ft::guided_forward_rows(c, 0.0, 499), 4);
  c.gamma = {1.0, 2.5, 4.0};
  EXPECT_EQ(ft::guided_forward_rows(c, 0.0, 499), 3);
  c.gamma = {0.5, 0.2, 4.0};
  c.speech_scale = 3.0;
  c.speech_from = 700;
  EXPECT_EQ(ft::guided_forward_rows(c, 0.0, 499), 5);
  EXPECT_EQ(ft::guided_forward_rows(c, 0.0, 700), 9);
  EXPECT_EQ(ft::guided_forward_rows(c), 9);  // the noisiest step: every row

  // What the γ 2.5 item gets below text_from without its ∅ row is still its plain text branch, and the
  // γ 0.5 item beside it still mixes.
  c = conditions(b, {true, true, true}, {0.5, 2.5, 0.5});
  c.text_from = 500;
  const Batch at_low = at_timestep(b, 499);
  const torch::Tensor below = ft::guided_predictor(net, c)(b.x_t, at_low.t);
  const torch::Tensor with_text = forward(net, at_low, b.text), without_text = forward(net, at_low, torch::zeros_like(b.text));
  EXPECT_TRUE(torch::allclose(below[1], with_text[1], 1e-6, 1e-6));
  EXPECT_TRUE(torch::allclose(below[0], 0.5 * with_text[0] + 0.5 * without_text[0], 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(below[2], 0.5 * with_text[2] + 0.5 * without_text[2], 1e-5, 1e-5));
}

}  // namespace

TEST(Guidance, SpeechSmoothingCoversTheFramesWithSpeechAndFadesOutsideThem) {
  // Item 0 speaks on frames 10–19 of 40; item 1 is silent.
  torch::Tensor audio = torch::zeros({2, 40, 5});
  audio[0].narrow(0, 10, 10).uniform_(-1.0, 1.0);
  audio[0][15].zero_();   // a silent frame inside the speech is still covered
  const torch::Tensor w = ft::speech_smoothing_weight(audio);
  ASSERT_EQ(w.sizes(), (std::vector<int64_t>{2, 40, 1}));
  const torch::Tensor mine = w[0].squeeze(1);
  EXPECT_TRUE(torch::allclose(mine.narrow(0, 10, 5), torch::ones({5})));
  EXPECT_TRUE(torch::allclose(mine.narrow(0, 16, 4), torch::ones({4})));
  EXPECT_GT(mine[15].item<double>(), 0.9);
  // Outside the speech it falls steadily to nothing within 3σ of the fade.
  const int fade = static_cast<int>(std::ceil(3 * ft::kSpeechSmoothingFeatherFrames));
  for (int f = 20; f < 20 + fade; ++f) EXPECT_GE(mine[f].item<double>(), mine[f + 1].item<double>());
  EXPECT_GT(mine[20].item<double>(), 0.5);
  EXPECT_EQ(mine.narrow(0, 20 + fade, 40 - 20 - fade).abs().max().item<double>(), 0.0);
  EXPECT_EQ(mine.narrow(0, 0, 10 - fade).abs().max().item<double>(), 0.0);
  EXPECT_EQ(w[1].abs().max().item<double>(), 0.0);
  ft_test::expect_error([] { ft::speech_smoothing_weight(torch::zeros({40, 5})); }, "[B, N, audio_dim]");
}
