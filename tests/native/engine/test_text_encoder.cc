// Text encoders (DESIGN §6): builtin (trainable, stored in the model file) and clip (TorchScript tower +
// BPE file), both with tiny stand-ins the test makes itself.
#include "freetalker/engine/text_encoder.h"

#include <gtest/gtest.h>
#include <torch/script.h>

#include <fstream>

#include "engine/tiny_model.h"
#include "freetalker/base/error.h"
#include "freetalker/conditions/clip_tokenizer.h"
#include "freetalker/engine/model_file.h"
#include "engine/tiny_clip.h"
#include "test_support.h"

namespace {

const std::vector<std::string> kCaptions = {"a person walks forward", "the speaker waves with the right hand",
                                            "someone walks in a circle and waves", "a man bows to the audience"};

ft::ModelBundle tiny_bundle(int text_dim = 512) {
  ft::DenoiserConfig config = tiny_denoiser_config(1, 8);
  config.text_dim = text_dim;
  return ft::ModelBundle::create(config, 1);
}

}  // namespace

TEST(BuiltinTextEncoder, StemsMatchEmptyIsNullAndUnknownWordsAreReported) {
  ft::TextEncoder text = ft::TextEncoder::builtin(kCaptions, 512, {}, 7);
  text.train(false);
  EXPECT_EQ(text.type(), "builtin");
  const torch::Tensor e = text.encode({"walks forward", "Walking FORWARD!", "", "  ?! ", "a person bows"});
  ASSERT_EQ(e.sizes(), (std::vector<int64_t>{5, 512}));
  EXPECT_TRUE(torch::allclose(e[0], e[1])) << "walks/walking share a stem";
  EXPECT_EQ(e[2].abs().max().item<float>(), 0.0f) << "empty prompt = ∅";
  EXPECT_EQ(e[3].abs().max().item<float>(), 0.0f) << "punctuation only = ∅";
  EXPECT_GT((e[0] - e[4]).abs().max().item<float>(), 1e-3);
  EXPECT_EQ(text.unknown_words("a man moonwalks happily"), (std::vector<std::string>{"moonwalks", "happily"}));
  EXPECT_TRUE(text.unknown_words("the speaker walked forward").empty());
  const ft::TextPromptInfo info = text.inspect("The speaker walked");
  EXPECT_EQ(info.tokens, (std::vector<std::string>{"the", "speaker", "walk"}));
  EXPECT_FALSE(info.truncated);
  std::string paragraph;
  for (int i = 0; i < 200; ++i) paragraph += "walk ";
  EXPECT_TRUE(text.inspect(paragraph).truncated);
}

TEST(BuiltinTextEncoder, HostilePromptsNeverCrash) {
  ft::TextEncoder text = ft::TextEncoder::builtin(kCaptions, 64, {}, 7);
  std::string huge(1 << 20, 'a');
  for (size_t i = 0; i < huge.size(); i += 7) huge[i] = ' ';
  const std::vector<std::string> prompts = {std::string("wa\0ves", 6), "\x01\x02\x7f\x1b[31m", "\xff\xfe\xc3", "挥手 👋 🙇",
                                            huge, std::string(100000, '!')};
  const torch::Tensor e = text.encode(prompts);
  EXPECT_EQ(e.size(0), 6);
  EXPECT_TRUE(torch::isfinite(e).all().item<bool>());
  for (const auto& p : prompts) text.inspect(p);
}

TEST(BuiltinTextEncoder, TrainsAndRoundTripsThroughTheModelFile) {
  const auto dir = ft_test::scratch_dir();
  ft::TextEncoder text = ft::TextEncoder::builtin(kCaptions, 512, {}, 7);
  // Gradients reach the encoder: it trains jointly with the denoiser.
  text.train(true);
  torch::optim::Adam opt(text.parameters(), 1e-2);
  const torch::Tensor target = torch::ones({1, 512});
  double first = 0, last = 0;
  for (int i = 0; i < 30; ++i) {
    const torch::Tensor loss = (text.encode({"a person waves"}) - target).square().mean();
    if (i == 0) first = loss.item<double>();
    last = loss.item<double>();
    opt.zero_grad();
    loss.backward();
    opt.step();
  }
  EXPECT_LT(last, 0.5 * first);
  text.train(false);

  ft::ModelBundle model = tiny_bundle();
  text.store_in(model);
  const std::string path = (dir / "m.ftm").string();
  ft::save_model(path, model);
  const ft::ModelBundle loaded = ft::load_model(path);
  EXPECT_EQ(loaded.text_encoder["type"], "builtin");
  ft::TextEncoder back = ft::TextEncoder::from_bundle(loaded, dir.string());
  const std::vector<std::string> prompts = {"a person waves", "walks in a circle", "zebra crossing"};
  EXPECT_TRUE(torch::allclose(back.encode(prompts), text.encode(prompts)));
  EXPECT_EQ(back.unknown_words("zebra crossing"), text.unknown_words("zebra crossing"));
  EXPECT_NE(ft::describe_model(path).find("builtin"), std::string::npos);

  // A damaged encoder section is reported, not half-loaded.
  ft::ModelBundle broken = loaded;
  broken.text_encoder_tensors.erase("embedding.weight");
  ft_test::expect_error([&] { ft::TextEncoder::from_bundle(broken, ""); }, "tensor 'embedding.weight' missing");
  broken = loaded;
  broken.text_encoder["type"] = "word2vec";
  ft_test::expect_error([&] { ft::TextEncoder::from_bundle(broken, ""); }, "unknown type 'word2vec'");
}

TEST(NoTextEncoder, OnlyTheNullPromptIsAccepted) {
  ft::ModelBundle model = tiny_bundle(8);
  ft::TextEncoder text = ft::TextEncoder::from_bundle(model, "");
  EXPECT_EQ(text.type(), "none");
  EXPECT_EQ(text.encode({"", " "}).abs().max().item<float>(), 0.0f);
  ft_test::expect_error([&] { text.encode({"", "waves"}); }, "cannot read the prompt \"waves\"");
}

TEST(ClipTextEncoder, TokenisesLoadsTheTowerAndPadsToTwentyTokens) {
  const auto dir = ft_test::scratch_dir();
  const ft_test::TinyClip files = ft_test::write_tiny_clip(dir);
  ft::TextEncoder text = ft::TextEncoder::clip(files.tower, files.bpe);
  EXPECT_EQ(text.type(), "clip");
  EXPECT_EQ(text.output_dim(), 512);
  const torch::Tensor e = text.encode({"the walk", "", "The WALK"});
  EXPECT_EQ(e.sizes(), (std::vector<int64_t>{3, 512}));
  EXPECT_EQ(e[1].abs().max().item<float>(), 0.0f);
  EXPECT_TRUE(torch::allclose(e[0], e[2])) << "CLIP lower-cases";
  const ft::TextPromptInfo info = text.inspect("the walk");
  EXPECT_EQ(info.tokens, (std::vector<std::string>{"the</w>", "walk</w>"}));
  std::string long_prompt;
  for (int i = 0; i < 30; ++i) long_prompt += "the ";
  EXPECT_TRUE(text.inspect(long_prompt).truncated);
  EXPECT_EQ(text.inspect(long_prompt).tokens.size(), 20u);
  // Beyond 20 tokens nothing changes: the paper's limit.
  EXPECT_TRUE(torch::allclose(text.encode({long_prompt}), text.encode({long_prompt + "walk walk"})));

  // Stored in a model file with paths relative to it.
  ft::ModelBundle model = tiny_bundle();
  model.text_encoder = {{"type", "clip"}, {"tower", "tower.pt"}, {"bpe", "bpe.txt"}};
  ft::TextEncoder from_model = ft::TextEncoder::from_bundle(model, dir.string());
  EXPECT_TRUE(torch::allclose(from_model.encode({"the walk"}), e[0].unsqueeze(0)));
  model.text_encoder["tower"] = "elsewhere.pt";
  ft_test::expect_error([&] { ft::TextEncoder::from_bundle(model, dir.string()); }, "elsewhere.pt: CLIP text tower not found");
  // A tower whose width differs from the model's text_dim.
  const auto narrow_dir = dir / "narrow";
  std::filesystem::create_directories(narrow_dir);
  ft_test::write_tiny_clip(narrow_dir, 64);
  model.text_encoder = {{"type", "clip"}, {"tower", "narrow/tower.pt"}, {"bpe", "narrow/bpe.txt"}};
  ft_test::expect_error([&] { ft::TextEncoder::from_bundle(model, dir.string()); }, "gives 64 values per prompt");
}
