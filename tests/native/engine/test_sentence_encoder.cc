// The pretrained sentence encoder (all-MiniLM-L6-v2 on libtorch): embeddings equal to an independent
// reference (tests/golden/make_minilm_golden.py: Hugging Face tokenizers + numpy float64 forward), and the
// minilm text encoder as a model stores and reloads it.
#include "freetalker/engine/sentence_encoder.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "freetalker/engine/text_encoder.h"
#include "test_support.h"

namespace {

std::string minilm_dir() { return std::string(FT_ASSETS_DIR) + "/text_encoders/all-MiniLM-L6-v2"; }

nlohmann::json golden() {
  std::ifstream in(std::string(FT_TEST_DATA_DIR) + "/../golden/minilm_golden.json");
  return nlohmann::json::parse(in);
}

const ft::SentenceEncoder& encoder() {
  static const ft::SentenceEncoder e = ft::SentenceEncoder::load(minilm_dir());
  return e;
}

class SentenceEncoderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(std::filesystem::exists(minilm_dir() + "/model.safetensors")) << minilm_dir() << " missing: run ./setup.sh";
  }
};

TEST_F(SentenceEncoderTest, EmbeddingsMatchTheIndependentReferenceWithin1e4) {
  const nlohmann::json g = golden();
  std::vector<std::string> prompts;
  for (const auto& c : g.at("cases")) prompts.push_back(c.at("prompt").get<std::string>());
  EXPECT_EQ(encoder().dim(), 384);
  EXPECT_EQ(encoder().max_tokens(), g.at("max_tokens").get<int>());
  const torch::Tensor e = encoder().encode(prompts);  // one batch: padding must not change any row
  ASSERT_EQ(e.sizes(), (std::vector<int64_t>{int64_t(prompts.size()), 384}));
  for (std::size_t i = 0; i < prompts.size(); ++i) {
    const auto expected = g.at("cases")[i].at("embedding").get<std::vector<float>>();
    const torch::Tensor reference = torch::tensor(expected);
    EXPECT_LT((e[int64_t(i)] - reference).abs().max().item<float>(), 1e-4) << prompts[i];
  }
  // Alone, a prompt gives the same row as inside the padded batch.
  EXPECT_LT((encoder().encode({prompts[2]})[0] - e[2]).abs().max().item<float>(), 1e-5);
}

TEST_F(SentenceEncoderTest, ParaphrasesLieCloserThanOtherActions) {
  const torch::Tensor e = encoder().encode({"takes a bow", "bows to the audience", "walks to the left",
                                            "greets the audience with a raised hand", "waves"});
  auto cosine = [&](int a, int b) { return (e[a] * e[b]).sum().item<float>(); };
  EXPECT_NEAR(e[0].norm().item<float>(), 1.0f, 1e-5);
  EXPECT_GT(cosine(0, 1), cosine(0, 2) + 0.2f);
  EXPECT_GT(cosine(3, 4), cosine(3, 2));
}

TEST_F(SentenceEncoderTest, MiniLmTextEncoderRoundTripsThroughAModelFile) {
  ft::TextEncoder text = ft::TextEncoder::minilm();
  EXPECT_EQ(text.type(), "minilm");
  EXPECT_TRUE(text.frozen());
  EXPECT_FALSE(text.trainable());
  ft::ModelBundle model;
  model.config.text_dim = 384;
  text.store_in(model);
  EXPECT_EQ(model.text_encoder.at("name"), ft::kMiniLmName);
  EXPECT_TRUE(model.text_encoder_tensors.empty());  // the weights stay in the installed package
  ft::TextEncoder back = ft::TextEncoder::from_bundle(model, "");
  const torch::Tensor a = text.encode({"takes a bow", ""}), b = back.encode({"takes a bow", ""});
  EXPECT_TRUE(torch::equal(a, b));
  EXPECT_EQ(b[1].abs().sum().item<float>(), 0.0f);  // "" is the null condition ∅, exact zeros
  const ft::TextPromptInfo info = text.inspect("emoji 👋🎤 applauds");
  EXPECT_EQ(info.unknown_words, (std::vector<std::string>{"👋🎤"}));
  EXPECT_NE(std::find(info.tokens.begin(), info.tokens.end(), "##lau"), info.tokens.end());
}

TEST_F(SentenceEncoderTest, AnotherEncoderUnderTheSameNameIsRefused) {
  ft::ModelBundle model;
  model.config.text_dim = 384;
  ft::TextEncoder::minilm().store_in(model);
  model.text_encoder["probe"][0] = model.text_encoder["probe"][0].get<float>() + 0.1f;
  ft_test::expect_error([&] { ft::TextEncoder::from_bundle(model, ""); }, "other embeddings");
}

TEST(SentenceEncoderMissing, AMissingEncoderSaysHowToInstallIt) {
  ft_test::expect_error([] { ft::TextEncoder::minilm("no-such-encoder"); }, "./setup.sh");
  ft_test::expect_error([] { ft::TextEncoder::minilm("no-such-encoder"); }, "text_encoders/no-such-encoder");
  ft_test::expect_error([] { ft::SentenceEncoder::load("/no/such/folder"); }, "/no/such/folder");
}

}  // namespace
