// The MDM-style denoiser: size, shapes, determinism, conditioning and input validation.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "engine/tiny_model.h"
#include "freetalker/base/error.h"
#include "freetalker/engine/denoiser.h"
#include "freetalker/engine/threads.h"
#include "test_support.h"

namespace {

// Small enough that a forward pass takes milliseconds; real feature sizes so shapes are the product's.
ft::DenoiserConfig tiny_config() { return tiny_denoiser_config(2, 12, 50); }

struct Inputs {
  torch::Tensor x_t, t, text, audio;
};

Inputs random_inputs(const ft::DenoiserConfig& config, int64_t batch, int64_t frames, std::uint64_t seed) {
  torch::manual_seed(seed);
  return {torch::randn({batch, frames, config.motion_dim}), torch::randint(0, config.diffusion_steps, {batch}),
          torch::randn({batch, config.text_dim}), torch::randn({batch, frames, config.audio_dim})};
}

torch::Tensor run(ft::Denoiser& net, const Inputs& in) {
  torch::NoGradGuard no_grad;
  return net->forward(in.x_t, in.t, in.text, in.audio);
}

ft::Denoiser tiny_net(std::uint64_t seed = 3) {
  at::set_num_threads(1);
  torch::manual_seed(seed);
  ft::Denoiser net(tiny_config());
  net->eval();
  return net;
}

using ft_test::expect_error;

// A network of `config` (plain's shape plus a new, zero-initialised path) holding plain's weights.
ft::Denoiser grown_from(const ft::Denoiser& plain, const ft::DenoiserConfig& config) {
  ft::Denoiser grown(config);
  grown->eval();
  auto params = grown->named_parameters();
  torch::NoGradGuard no_grad;
  for (const auto& item : plain->named_parameters()) params[item.key()].copy_(item.value());
  return grown;
}

TEST(Denoiser, PaperConfigHasTheOfficialParameterCount) {
  // 7,340,947 = the official count; the sinusoidal table is a buffer, not a parameter, in both.
  const ft::DenoiserConfig paper;
  EXPECT_EQ(paper.parameter_count(), 7340947);
  ft::Denoiser net(paper);
  EXPECT_EQ(net->parameter_count(), 7340947);
  EXPECT_EQ(net->named_buffers()["positions"].sizes(), (std::vector<int64_t>{1000, 256}));
}

TEST(Denoiser, AnalyticParameterCountMatchesTheModule) {
  ft::DenoiserConfig odd = tiny_config();
  odd.motion_dim = 7, odd.audio_dim = 5, odd.text_dim = 3, odd.latent_dim = 12, odd.heads = 3, odd.ff_dim = 9;
  odd.layers = 3;
  ft::DenoiserConfig with_text_frames = odd;
  with_text_frames.text_frames = 1;
  ft::DenoiserConfig guided = odd;
  guided.guidance_max = 4.0;
  ft::DenoiserConfig skipping = odd;
  skipping.output_skip = 8.0;
  for (const ft::DenoiserConfig& config : {tiny_config(), odd, with_text_frames, guided, skipping}) {
    ft::Denoiser net(config);
    EXPECT_EQ(net->parameter_count(), config.parameter_count());
  }
}

TEST(Denoiser, StateDictNamesAreStable) {
  // The model file stores weights by these names; renaming a member breaks every saved model.
  ft::Denoiser net = tiny_net();
  const auto parameters = net->named_parameters();
  for (const char* name : {"motion_in.weight", "audio_in.bias", "text_in.weight", "token_in.weight",
                           "time_mlp.0.weight", "time_mlp.2.bias", "encoder.layers.0.self_attn.in_proj_weight",
                           "encoder.layers.1.self_attn.out_proj.weight", "encoder.layers.1.linear1.weight",
                           "encoder.layers.1.linear2.bias", "encoder.layers.0.norm1.weight",
                           "encoder.layers.0.norm2.bias", "motion_out.weight"})
    EXPECT_NE(parameters.find(name), nullptr) << name;
  EXPECT_EQ(net->named_buffers().size(), 1u);
}

TEST(Denoiser, PositionTableIsSinusoidal) {
  ft::Denoiser net = tiny_net();
  const torch::Tensor pe = net->named_buffers()["positions"];
  EXPECT_EQ(pe.size(0), 50);  // max(max_frames + 1, diffusion_steps)
  const int d = 16;
  for (int p : {0, 1, 7, 49})
    for (int i : {0, 3, 7}) {
      const double angle = p * std::pow(10000.0, -2.0 * i / d);
      EXPECT_NEAR(pe[p][2 * i].item<double>(), std::sin(angle), 1e-6) << p << " " << i;
      EXPECT_NEAR(pe[p][2 * i + 1].item<double>(), std::cos(angle), 1e-6) << p << " " << i;
    }
}

TEST(Denoiser, OutputIsMotionPerFrame) {
  ft::Denoiser net = tiny_net();
  const torch::Tensor out = run(net, random_inputs(net->config(), 3, 12, 1));
  EXPECT_EQ(out.sizes(), (std::vector<int64_t>{3, 12, 659}));
  EXPECT_TRUE(torch::isfinite(out).all().item<bool>());
  EXPECT_EQ(run(net, random_inputs(net->config(), 1, 1, 1)).sizes(), (std::vector<int64_t>{1, 1, 659}));
}

TEST(Denoiser, EvalModeIsDeterministicAndTrainModeUsesDropout) {
  ft::Denoiser net = tiny_net();
  const Inputs in = random_inputs(net->config(), 2, 8, 2);
  EXPECT_TRUE(torch::equal(run(net, in), run(net, in)));
  net->train();
  EXPECT_FALSE(torch::equal(run(net, in), run(net, in)));
}

// Sampling (eval, no grad) uses ATen's fused encoder-layer kernel; training (grad on) uses the module
// path. Both must compute the same network. Paper width so the attention heads are realistic.
TEST(Denoiser, FusedInferencePathMatchesTheModulePath) {
  at::set_num_threads(1);
  torch::manual_seed(5);
  ft::DenoiserConfig config;
  config.layers = 2;
  config.max_frames = 30;
  ft::Denoiser net(config);
  net->eval();
  const Inputs in = random_inputs(config, 2, 30, 4);
  const torch::Tensor fused = run(net, in);
  torch::Tensor reference;
  {
    torch::AutoGradMode grad_on(true);  // grad mode on: the module path
    reference = net->forward(in.x_t, in.t, in.text, in.audio).detach();
  }
  EXPECT_LT((fused - reference).abs().max().item<double>(), 1e-4);
  EXPECT_GT(reference.abs().max().item<double>(), 0.1);
}

// Sampling on 2 cores splits a batch's rows between them (threads.h); the motion must not depend on it.
TEST(Denoiser, SamplingSplitOverCoresGivesTheOneCoreResult) {
  if (ft::hardware_threads() < 2) GTEST_SKIP() << "one core: nothing to split";
  ft::Denoiser net = tiny_net();
  const Inputs in = random_inputs(net->config(), 5, 12, 6);
  torch::Tensor one_core, two_cores;
  {
    const ft::ThreadCountScope scope(1);
    one_core = run(net, in);
  }
  {
    const ft::ThreadCountScope scope(2);
    ASSERT_EQ(ft::row_parts(5), 2);
    two_cores = run(net, in);
  }
  EXPECT_LT((two_cores - one_core).abs().max().item<double>(), 1e-5);
  EXPECT_GT(one_core.abs().max().item<double>(), 0.1);
}

TEST(Denoiser, BatchItemsDoNotInteract) {
  // Guards the batch-first ↔ sequence-first transposes: attention must mix frames, never batch items.
  ft::Denoiser net = tiny_net();
  const Inputs both = random_inputs(net->config(), 2, 10, 4);
  const Inputs first{both.x_t.slice(0, 0, 1), both.t.slice(0, 0, 1), both.text.slice(0, 0, 1),
                     both.audio.slice(0, 0, 1)};
  EXPECT_TRUE(torch::allclose(run(net, both).slice(0, 0, 1), run(net, first), 1e-5, 1e-6));
}

TEST(Denoiser, EveryConditionChangesTheOutput) {
  ft::Denoiser net = tiny_net();
  const Inputs in = random_inputs(net->config(), 2, 6, 5);
  const torch::Tensor base = run(net, in);
  Inputs later = in;
  later.t = in.t + 1;
  Inputs no_text = in;
  no_text.text = torch::zeros_like(in.text);
  Inputs no_audio = in;
  no_audio.audio = torch::zeros_like(in.audio);
  Inputs other_motion = in;
  other_motion.x_t = in.x_t * 0.5;
  for (const Inputs* changed : {&later, &no_text, &no_audio, &other_motion}) {
    const torch::Tensor out = run(net, *changed);
    // Per batch item: each condition must reach the output of the item it belongs to.
    for (int b = 0; b < 2; ++b) EXPECT_GT((out[b] - base[b]).abs().max().item<double>(), 1e-6);
  }
}

TEST(Denoiser, TextReachesEveryFrameThroughAttention) {
  ft::Denoiser net = tiny_net();
  const Inputs in = random_inputs(net->config(), 1, 8, 6);
  Inputs no_text = in;
  no_text.text = torch::zeros_like(in.text);
  const torch::Tensor per_frame = (run(net, in) - run(net, no_text)).abs().amax(-1)[0];
  for (int f = 0; f < 8; ++f) EXPECT_GT(per_frame[f].item<double>(), 1e-7) << "frame " << f;
}

// The per-frame text path (config.text_frames) starts at zero, so a model grown with it computes what
// the model without it did; once trained, text reaches each frame token directly.
TEST(Denoiser, TheTextFramesPathStartsSilentAndThenCarriesTextToEveryFrame) {
  ft::Denoiser plain = tiny_net(8);
  ft::DenoiserConfig config = tiny_config();
  config.text_frames = 1;
  ft::Denoiser grown = grown_from(plain, config);
  auto grown_params = grown->named_parameters();
  const Inputs in = random_inputs(config, 2, 8, 9);
  EXPECT_TRUE(torch::equal(run(grown, in), run(plain, in)));

  {
    torch::NoGradGuard no_grad;
    grown_params["text_frames_in.weight"].normal_(0, 0.1);
  }
  Inputs other_text = in;
  other_text.text = torch::randn_like(in.text);
  const torch::Tensor changed = (run(grown, in) - run(grown, other_text)).abs().amax(-1);
  const torch::Tensor through_attention = (run(plain, in) - run(plain, other_text)).abs().amax(-1);
  for (int f = 0; f < 8; ++f) EXPECT_GT(changed[0][f].item<double>(), through_attention[0][f].item<double>()) << "frame " << f;

  EXPECT_FALSE(tiny_config().to_json().contains("text_frames"));  // files without it stay as they were
  EXPECT_EQ(ft::DenoiserConfig::from_json(config.to_json()).text_frames, 1);
  nlohmann::json bad = config.to_json();
  bad["text_frames"] = 2;
  expect_error([&] { ft::DenoiserConfig::from_json(bad).validate(); }, "'text_frames' = 2 must be in [0, 1]");
}

// The output skip (config.output_skip, its gain) starts shut, so a model grown with it predicts as
// before; it is a linear map of x_t, weighted over the timesteps by ᾱ_t and scaled by the gain, and as
// the identity it passes x_t through.
TEST(Denoiser, TheOutputSkipStartsShutAndOpenPassesXtThrough) {
  ft::Denoiser plain = tiny_net(8);
  ft::DenoiserConfig config = tiny_config();
  config.output_skip = 4.0;
  ft::Denoiser grown = grown_from(plain, config);
  const Inputs in = random_inputs(config, 2, 8, 9);
  EXPECT_TRUE(torch::equal(run(grown, in), run(plain, in)));

  auto params = grown->named_parameters();
  {
    torch::NoGradGuard no_grad;
    params["motion_out.weight"].zero_();
    params["motion_out.bias"].zero_();
    params["skip.weight"].copy_(torch::eye(config.motion_dim) * 0.25);  // × the gain 4: ᾱ_t of x_t
    params["skip.weight"][0][0] = 0.0;                                   // feature 0 stays shut
  }
  Inputs quiet = in;
  quiet.t = torch::tensor({0, 40}, torch::kLong);
  const std::vector<double> signal = config.noise_schedule().alphas_cumprod;
  const torch::Tensor share = torch::tensor({signal[0], signal[40]}, torch::kFloat).view({2, 1, 1});
  const torch::Tensor out = run(grown, quiet);
  EXPECT_TRUE(torch::allclose(out.slice(2, 1), share * in.x_t.slice(2, 1), 0, 1e-6));
  EXPECT_GT(signal[0], 0.99);  // at t 0 all of x_t passes
  EXPECT_LT(signal[40], 0.5);  // the noisier, the less
  EXPECT_EQ(out.select(2, 0).abs().max().item<double>(), 0.0);

  EXPECT_FALSE(tiny_config().to_json().contains("output_skip"));  // files without it stay as they were
  EXPECT_EQ(ft::DenoiserConfig::from_json(config.to_json()).output_skip, 4.0);
  nlohmann::json bad = config.to_json();
  bad["output_skip"] = -1.0;
  expect_error([&] { ft::DenoiserConfig::from_json(bad).validate(); }, "'output_skip' = -1.000000 must be in [0, 1000]");
}

// A guided student's γ input (config.guidance_max, issue 20) starts at zero too; once trained, each
// row's γ changes that row's prediction, an undefined γ is γ 1, and a model without it refuses one.
TEST(Denoiser, TheGuidanceInputStartsSilentAndThenEachRowsGammaSteersIt) {
  ft::Denoiser plain = tiny_net(8);
  ft::DenoiserConfig config = tiny_config();
  config.guidance_max = 4.0;
  ft::Denoiser guided = grown_from(plain, config);
  auto params = guided->named_parameters();
  const Inputs in = random_inputs(config, 3, 8, 9);
  torch::NoGradGuard no_grad;
  const torch::Tensor gamma = torch::tensor({0.5, 2.5, 4.0});
  EXPECT_TRUE(torch::equal(guided->forward(in.x_t, in.t, in.text, in.audio, gamma), run(plain, in)));

  params["guidance_mlp.2.weight"].normal_(0, 0.5);
  const torch::Tensor at_gamma = guided->forward(in.x_t, in.t, in.text, in.audio, gamma);
  const torch::Tensor other = guided->forward(in.x_t, in.t, in.text, in.audio, torch::tensor({0.5, 1.0, 4.0}));
  EXPECT_TRUE(torch::equal(at_gamma[0], other[0]));  // rows do not interact
  EXPECT_GT((at_gamma[1] - other[1]).abs().max().item<double>(), 1e-3);
  EXPECT_TRUE(torch::allclose(guided->forward(in.x_t, in.t, in.text, in.audio), guided->forward(in.x_t, in.t, in.text, in.audio, torch::ones({3})), 1e-6, 1e-6));

  expect_error([&] { plain->forward(in.x_t, in.t, in.text, in.audio, gamma); }, "takes no γ input");
  expect_error([&] { guided->forward(in.x_t, in.t, in.text, in.audio, torch::ones({2})); }, "gamma must be [3] floating");
  EXPECT_FALSE(tiny_config().to_json().contains("guidance_max"));
  EXPECT_EQ(ft::DenoiserConfig::from_json(config.to_json()).guidance_max, 4.0);
  nlohmann::json bad = config.to_json();
  bad["guidance_max"] = -1;
  expect_error([&] { ft::DenoiserConfig::from_json(bad).validate(); }, "'guidance_max' = -1");
}

// The schedule's shift changes no weight (the network is the same), is stored only when it is not the
// plain cosine's 1, and is range-checked like every other field.
TEST(Denoiser, TheNoiseShiftIsPartOfTheConfigButNotOfTheNetwork) {
  ft::DenoiserConfig config = tiny_config();
  EXPECT_FALSE(config.to_json().contains("noise_shift"));
  EXPECT_EQ(config.noise_schedule().alphas_cumprod, ft::NoiseSchedule::cosine(50).alphas_cumprod);
  config.noise_shift = 4.0;
  EXPECT_EQ(ft::DenoiserConfig::from_json(config.to_json()).noise_shift, 4.0);
  EXPECT_EQ(config.parameter_count(), tiny_config().parameter_count());
  EXPECT_NEAR(config.noise_schedule().alphas_cumprod[25], ft::NoiseSchedule::cosine(50, 0.999, 4.0).alphas_cumprod[25], 0);
  nlohmann::json bad = config.to_json();
  bad["noise_shift"] = 0.5;
  expect_error([&] { ft::DenoiserConfig::from_json(bad).validate(); }, "'noise_shift' = 0.5");
  bad["noise_shift"] = "4";
  expect_error([&] { ft::DenoiserConfig::from_json(bad); }, "'noise_shift' must be a number");
}

// The text gain multiplies what token 0 reads of the text (so the text embedding moves the output as
// much as a gain-1 net's embedding times the gain would), adds no weight, is stored only when it is
// not 1, and is range-checked.
TEST(Denoiser, TheTextGainScalesTheTextToken0Reads) {
  ft::Denoiser plain = tiny_net(5);
  ft::DenoiserConfig config = tiny_config();
  EXPECT_FALSE(config.to_json().contains("text_gain"));
  config.text_gain = 4.0;
  EXPECT_EQ(ft::DenoiserConfig::from_json(config.to_json()).text_gain, 4.0);
  EXPECT_EQ(config.parameter_count(), tiny_config().parameter_count());
  torch::manual_seed(5);
  ft::Denoiser gained(config);
  gained->eval();
  Inputs in = random_inputs(tiny_config(), 2, 6, 8);
  const torch::Tensor from_gained = run(gained, in);
  EXPECT_FALSE(torch::allclose(from_gained, run(plain, in), 1e-4, 1e-4));
  in.text = in.text * 4.0;
  EXPECT_TRUE(torch::allclose(from_gained, run(plain, in), 1e-5, 1e-5));
  nlohmann::json bad = config.to_json();
  bad["text_gain"] = 0.0;
  expect_error([&] { ft::DenoiserConfig::from_json(bad).validate(); }, "'text_gain' = 0.0");
  bad["text_gain"] = "4";
  expect_error([&] { ft::DenoiserConfig::from_json(bad); }, "'text_gain' must be a number");
}

TEST(Denoiser, BadInputsThrowClearErrors) {
  ft::Denoiser net = tiny_net();
  const ft::DenoiserConfig& c = net->config();
  const Inputs good = random_inputs(c, 2, 6, 7);
  auto with = [&](auto edit) {
    Inputs in = good;
    edit(in);
    return [&net, in] { run(net, in); };
  };
  expect_error(with([&](Inputs& in) { in.x_t = torch::randn({2, 6, 658}); }), "x_t must be [B, N, 659]");
  expect_error(with([&](Inputs& in) { in.x_t = torch::randn({2, 659}); }), "x_t must be");
  expect_error(with([&](Inputs& in) {
                 in.x_t = torch::randn({2, 13, 659});
                 in.audio = torch::randn({2, 13, 1133});
               }),
               "13 frames, the model takes at most 12");
  expect_error(with([&](Inputs& in) { in.x_t = torch::randn({2, 0, 659}); }), "is empty");
  expect_error(with([&](Inputs& in) { in.t = torch::zeros({3}, torch::kLong); }), "t must be [2]");
  expect_error(with([&](Inputs& in) { in.t = torch::zeros({2}); }), "integer timesteps");
  expect_error(with([&](Inputs& in) { in.t = torch::tensor({0, 50}); }), "timestep 50 is outside [0, 50)");
  expect_error(with([&](Inputs& in) { in.t = torch::tensor({-1, 3}); }), "timestep -1 is outside");
  expect_error(with([&](Inputs& in) { in.text = torch::randn({2, 511}); }), "text must be [2, 512]");
  expect_error(with([&](Inputs& in) { in.audio = torch::randn({2, 5, 1133}); }), "audio must be [2, 6, 1133]");
  expect_error(with([&](Inputs& in) { in.audio = torch::Tensor(); }), "audio is undefined");
  EXPECT_NO_THROW(with([&](Inputs& in) { in.t = torch::tensor({0, 49}, torch::kInt); })());
}

TEST(Denoiser, ConfigValidationNamesTheField) {
  const auto broken = [](auto edit) {
    ft::DenoiserConfig config;
    edit(config);
    return [config] { config.validate(); };
  };
  EXPECT_NO_THROW(ft::DenoiserConfig().validate());
  expect_error(broken([](ft::DenoiserConfig& c) { c.heads = 3; }),
               "'latent_dim' = 256 is not divisible by 'heads' = 3");
  expect_error(broken([](ft::DenoiserConfig& c) { c.latent_dim = 0; }), "'latent_dim'");
  expect_error(broken([](ft::DenoiserConfig& c) { c.latent_dim = 15, c.heads = 3; }), "must be even");
  expect_error(broken([](ft::DenoiserConfig& c) { c.layers = 0; }), "'layers' = 0");
  expect_error(broken([](ft::DenoiserConfig& c) { c.ff_dim = -4; }), "'ff_dim'");
  expect_error(broken([](ft::DenoiserConfig& c) { c.motion_dim = 0; }), "'motion_dim'");
  expect_error(broken([](ft::DenoiserConfig& c) { c.max_frames = 0; }), "'max_frames'");
  expect_error(broken([](ft::DenoiserConfig& c) { c.diffusion_steps = 0; }), "'diffusion_steps'");
  expect_error(broken([](ft::DenoiserConfig& c) { c.dropout = 1.0; }), "'dropout'");
  expect_error(broken([](ft::DenoiserConfig& c) { c.dropout = -0.1; }), "'dropout'");
  expect_error(broken([](ft::DenoiserConfig& c) { c.dropout = std::nan(""); }), "'dropout'");
  expect_error(
      [] {
        ft::DenoiserConfig config;
        config.heads = 5;
        ft::Denoiser net(config);  // the constructor validates too
      },
      "not divisible");
}

TEST(Denoiser, ConfigJsonRoundTripsAndRejectsUnknownKeys) {
  ft::DenoiserConfig config = tiny_config();
  config.dropout = 0.25;
  const nlohmann::json j = config.to_json();
  EXPECT_EQ(j.size(), 10u);
  const ft::DenoiserConfig back = ft::DenoiserConfig::from_json(j);
  EXPECT_EQ(back.to_json(), j);
  EXPECT_EQ(back.latent_dim, 16);
  EXPECT_EQ(back.dropout, 0.25);
  // Missing keys keep their defaults, so a hand-written training config may list only what differs.
  EXPECT_EQ(ft::DenoiserConfig::from_json({{"layers", 3}}).latent_dim, 256);

  nlohmann::json extra = j;
  extra["latent_size"] = 16;
  expect_error([&] { ft::DenoiserConfig::from_json(extra); }, "unknown key 'latent_size'");
  expect_error([] { ft::DenoiserConfig::from_json({{"layers", "8"}}); }, "'layers' must be an integer");
  expect_error([] { ft::DenoiserConfig::from_json({{"layers", 2.5}}); }, "'layers' must be an integer");
  expect_error([] { ft::DenoiserConfig::from_json({{"dropout", "high"}}); }, "'dropout' must be a number");
  expect_error([] { ft::DenoiserConfig::from_json({{"heads", 1LL << 40}}); }, "'heads'");
  expect_error([] { ft::DenoiserConfig::from_json(nlohmann::json::array()); }, "expected a JSON object");
}

}  // namespace
