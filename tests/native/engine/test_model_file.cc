// The .ftm model file: round trips, every refusal of a broken file, describe_model, the tiny asset.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "engine/tiny_model.h"
#include "freetalker/base/error.h"
#include "freetalker/engine/model_file.h"
#include "freetalker/engine/text_encoder.h"
#include "freetalker/io/npy.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;

const std::string kTinyAsset = std::string(FT_ASSETS_DIR) + "/models/tiny-random.ftm";
// The tiny asset's text vocabulary: a few stage actions (assets/models/README.md).
const std::vector<std::string> kTinyCaptions = {
    "a person walks forward", "the speaker walks to the podium", "someone turns around", "a man waves with the right hand",
    "a woman waves both hands", "the speaker bows to the audience", "a person points at the audience",
    "someone claps", "a person nods", "the speaker shrugs", "a person raises both arms", "someone stands idle",
    "a person walks in a circle", "the speaker steps to the left", "a person crosses the arms"};

ft::DenoiserConfig small_config() { return tiny_denoiser_config(2, 10, 40); }

ft::ModelBundle small_model() {
  at::set_num_threads(1);
  ft::ModelBundle model = ft::ModelBundle::create(small_config(), 11);
  model.mean = torch::linspace(-1, 1, 659);
  model.std = torch::linspace(1e-3, 2, 659);
  model.card = {{"name", "small-test"}, {"licence", "CC0-1.0"}, {"data", "none"}};
  model.training = {{"step", 42}, {"loss", {0.9, 0.5}}};
  model.text_encoder = {{"type", "builtin"}, {"vocabulary", {"wave", "walk"}}};
  model.text_encoder_tensors["embedding"] = torch::randn({4, 3});
  return model;
}

torch::Tensor sample_output(ft::Denoiser& net, const ft::DenoiserConfig& c) {
  torch::NoGradGuard no_grad;
  torch::manual_seed(99);
  const int64_t frames = std::min(c.max_frames, 8);
  return net->forward(torch::randn({2, frames, c.motion_dim}), torch::tensor({0, c.diffusion_steps - 1}),
                      torch::randn({2, c.text_dim}), torch::randn({2, frames, c.audio_dim}));
}

// A saved small model, and a way to write a broken copy of it by editing its npz members.
class ModelFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ft_test::scratch_dir();
    good_ = (dir_ / "good.ftm").string();
    ft::save_model(good_, small_model());
  }

  std::string broken(const std::string& name, const std::function<void(ft::NpzFile&)>& edit) const {
    ft::NpzFile members = ft::read_npz(good_);
    edit(members);
    const std::string path = (dir_ / name).string();
    ft::write_npz(path, members);
    return path;
  }

  std::string with_manifest(const std::string& name, const std::function<void(nlohmann::json&)>& edit) const {
    return broken(name, [&](ft::NpzFile& members) {
      nlohmann::json manifest = nlohmann::json::parse(members.at("manifest").text);
      edit(manifest);
      members["manifest"] = ft::NpyArray::from_string(manifest.dump());
    });
  }

  std::string poison_stats(const std::string& name, std::size_t index, double value) const {
    return broken(name, [=](ft::NpzFile& members) { members.at("stats/std").values.at(index) = value; });
  }

  std::string with_bytes(const std::string& name, const std::string& bytes) const {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  }

  static void expect_load_error(const std::string& path, const std::string& why) {
    try {
      ft::load_model(path);
      ADD_FAILURE() << "no ft::Error thrown for " << path << "; expected one mentioning '" << why << "'";
    } catch (const ft::Error& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << "message should start with the file: " << message;
      EXPECT_NE(message.find(why), std::string::npos) << message;
    }
  }

  fs::path dir_;
  std::string good_;
};

TEST_F(ModelFile, RoundTripKeepsEverythingAndGivesBitwiseEqualOutputs) {
  ft::ModelBundle original = small_model();
  original.denoiser->eval();
  const std::string path = (dir_ / "again.ftm").string();
  ft::save_model(path, original);
  ft::ModelBundle loaded = ft::load_model(path);

  EXPECT_FALSE(loaded.denoiser->is_training());
  EXPECT_EQ(loaded.format_version, ft::kModelFormatVersion);
  EXPECT_EQ(loaded.config.to_json(), original.config.to_json());
  EXPECT_EQ(loaded.card, original.card);
  EXPECT_EQ(loaded.training, original.training);
  EXPECT_EQ(loaded.text_encoder, original.text_encoder);
  ASSERT_EQ(loaded.text_encoder_tensors.count("embedding"), 1u);
  EXPECT_TRUE(torch::equal(loaded.text_encoder_tensors["embedding"], original.text_encoder_tensors["embedding"]));
  EXPECT_TRUE(torch::equal(loaded.mean, original.mean));
  EXPECT_TRUE(torch::equal(loaded.std, original.std));
  EXPECT_TRUE(torch::equal(sample_output(loaded.denoiser, loaded.config),
                           sample_output(original.denoiser, original.config)));
}

// Regrowing to another text gain keeps the function (only how fast training moves text changes), and the
// file keeps the gain.
TEST_F(ModelFile, SetTextGainKeepsEveryOutputAndIsSaved) {
  ft::ModelBundle model = small_model();
  model.denoiser->eval();
  const torch::Tensor before = sample_output(model.denoiser, model.config);
  model.set_text_gain(16.0);
  EXPECT_EQ(model.config.text_gain, 16.0);
  EXPECT_EQ(model.denoiser->config().text_gain, 16.0);
  EXPECT_FALSE(model.denoiser->is_training());
  EXPECT_TRUE(torch::allclose(sample_output(model.denoiser, model.config), before, 1e-5, 1e-5));
  const std::string path = (dir_ / "gained.ftm").string();
  ft::save_model(path, model);
  ft::ModelBundle loaded = ft::load_model(path);
  EXPECT_EQ(loaded.config.text_gain, 16.0);
  EXPECT_TRUE(torch::allclose(sample_output(loaded.denoiser, loaded.config), before, 1e-5, 1e-5));
  ft_test::expect_error([&] { model.set_text_gain(-1.0); }, "'text_gain'");
  EXPECT_EQ(model.config.text_gain, 16.0);
}

TEST_F(ModelFile, CreateIsReproducibleFromTheSeed) {
  ft::ModelBundle a = ft::ModelBundle::create(small_config(), 5), b = ft::ModelBundle::create(small_config(), 5);
  ft::ModelBundle c = ft::ModelBundle::create(small_config(), 6);
  const auto first = [](ft::ModelBundle& m) { return m.denoiser->named_parameters()["motion_in.weight"]; };
  EXPECT_TRUE(torch::equal(first(a), first(b)));
  EXPECT_FALSE(torch::equal(first(a), first(c)));
  EXPECT_TRUE(a.denoiser->is_training());
  EXPECT_TRUE(torch::equal(a.std, torch::ones({659})));
}

TEST_F(ModelFile, NumpyCanReadTheArchiveLayout) {
  const ft::NpzFile members = ft::read_npz(good_);
  EXPECT_TRUE(members.at("manifest").is_text());
  EXPECT_EQ(members.at("weights/motion_out.weight").dtype, ft::NpyDType::f32);
  EXPECT_EQ(members.at("weights/positions").shape, (std::vector<std::size_t>{40, 16}));
  EXPECT_EQ(members.at("text_encoder/embedding").shape, (std::vector<std::size_t>{4, 3}));
  EXPECT_EQ(members.at("stats/std").shape, (std::vector<std::size_t>{659}));
}

TEST_F(ModelFile, RefusesFilesThatAreNotModels) {
  expect_load_error((dir_ / "absent.ftm").string(), "cannot open");
  expect_load_error(with_bytes("text.ftm", "hello, I am a text file\n"), "not a FreeTalker model file");
  expect_load_error(with_bytes("empty.ftm", ""), "not a FreeTalker model file");
  const std::string motion = (dir_ / "motion.ftm").string();
  ft::write_npz(motion, {{"poses", ft::NpyArray::from_values({1, 3}, {0, 0, 0})}});
  expect_load_error(motion, "not a FreeTalker model file (no 'manifest' member)");
  expect_load_error(with_manifest("format.ftm", [](nlohmann::json& m) { m["format"] = "other-model"; }),
                    "not a FreeTalker model file (manifest format is \"other-model\"");
}

TEST_F(ModelFile, KeepsTheAudioFeatureSettings) {
  ft::ModelBundle model = small_model();
  model.audio.wavlm_module = "wavlm_large.pt";
  model.audio.pitch_floor = 60.0;
  const std::string path = (dir_ / "audio.ftm").string();
  ft::save_model(path, model);
  const ft::ModelBundle loaded = ft::load_model(path);
  EXPECT_EQ(loaded.audio.to_json(), model.audio.to_json());
  EXPECT_NE(ft::describe_model(path).find("WavLM wavlm_large.pt"), std::string::npos);
  expect_load_error(with_manifest("audio.ftm", [](nlohmann::json& m) { m["audio"] = {{"hop", 0}}; }),
                    "manifest 'audio': AudioFeatureConfig.hop");
}

TEST_F(ModelFile, RefusesBrokenManifests) {
  expect_load_error(broken("json.ftm", [](ft::NpzFile& m) { m["manifest"] = ft::NpyArray::from_string("{oops"); }),
                    "manifest is not valid JSON");
  expect_load_error(broken("number.ftm", [](ft::NpzFile& m) { m["manifest"] = ft::NpyArray::from_scalar(1); }),
                    "manifest is not text");
  expect_load_error(with_manifest("newer.ftm", [](nlohmann::json& m) { m["version"] = 2; }),
                    "made by a newer FreeTalker (format 2; this build reads up to 1)");
  expect_load_error(with_manifest("version.ftm", [](nlohmann::json& m) { m.erase("version"); }), "'version'");
  expect_load_error(with_manifest("noconfig.ftm", [](nlohmann::json& m) { m.erase("config"); }),
                    "manifest has no 'config'");
  expect_load_error(with_manifest("card.ftm", [](nlohmann::json& m) { m["card"] = "x"; }),
                    "manifest 'card' must be a JSON object");
  expect_load_error(with_manifest("heads.ftm", [](nlohmann::json& m) { m["config"]["heads"] = 3; }),
                    "is not divisible by 'heads' = 3");
  expect_load_error(with_manifest("key.ftm", [](nlohmann::json& m) { m["config"]["depth"] = 3; }),
                    "unknown key 'depth'");
  // A config far bigger than the file must fail before the constructor tries to allocate it.
  expect_load_error(with_manifest("huge.ftm", [](nlohmann::json& m) { m["config"]["latent_dim"] = 8192; }),
                    "parameters but the file holds only");
}

// diffusion_steps changes no parameter count but sizes the positions table the constructor fills: 2^20
// rows once passed the parameter check and were allocated and computed before any shape was compared
// (issue 21; at latent_dim 256 that is 1 GiB of floats, twice: the table and its tensor copy).
TEST_F(ModelFile, RefusesAPositionsTableLargerThanTheFile) {
  expect_load_error(with_manifest("steps.ftm", [](nlohmann::json& m) { m["config"]["diffusion_steps"] = 1 << 20; }),
                    "the config's positions table (1,048,576 rows from max_frames and diffusion_steps, × 16) is larger than");
  expect_load_error(with_manifest("frames.ftm", [](nlohmann::json& m) { m["config"]["max_frames"] = 65536; }),
                    "the config's positions table (65,537 rows");
}

// A card nested 100,000 deep (200 KB of '[') overflowed the stack: loading copies the card into the
// bundle and saving dumps it, both one recursion per level (issue 21, found by hand next to
// fuzz_model_file). The manifest is edited as text, since building such a value with nlohmann here
// would recurse just the same.
TEST_F(ModelFile, RefusesManifestsNestedDeeperThanAnyRealOne) {
  const auto nested_card = [&](const std::string& name, int depth) {
    return broken(name, [depth](ft::NpzFile& members) {
      std::string text = members.at("manifest").text;
      const std::size_t card = text.find("\"card\":");
      ASSERT_NE(card, std::string::npos);
      text.insert(card + 7, "{\"deep\": " + std::string(depth, '[') + std::string(depth, ']') + ", \"was\": ");
      text.insert(text.find('}', text.find("\"was\": ", card)) + 1, "}");
      members["manifest"] = ft::NpyArray::from_string(text);
    });
  };
  expect_load_error(nested_card("deep.ftm", 100000), "manifest nests values deeper than 64 levels");
  EXPECT_EQ(ft::load_model(nested_card("shallow.ftm", 40)).card["deep"].size(), 1u);
}

TEST_F(ModelFile, RefusesTruncatedFilesCleanly) {
  std::ifstream in(good_, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (std::size_t keep : {std::size_t{3}, std::size_t{64}, bytes.size() / 3, bytes.size() / 2, bytes.size() - 30,
                           bytes.size() - 1}) {
    SCOPED_TRACE(keep);
    expect_load_error(with_bytes("cut.ftm", bytes.substr(0, keep)), keep < 4 ? "not a FreeTalker" : "");
  }
  expect_load_error(with_bytes("half.ftm", bytes.substr(0, bytes.size() / 2)), "damaged or truncated model file");
}

TEST_F(ModelFile, RefusesMissingUnexpectedAndMisshapenWeights) {
  expect_load_error(broken("missing.ftm", [](ft::NpzFile& m) { m.erase("weights/motion_out.bias"); }),
                    "weight 'motion_out.bias' missing");
  expect_load_error(broken("extra.ftm",
                           [](ft::NpzFile& m) {
                             m["weights/encoder.layers.2.linear1.bias"] = m.at("weights/encoder.layers.1.linear1.bias");
                           }),
                    "unexpected weight 'encoder.layers.2.linear1.bias'");
  expect_load_error(broken("shape.ftm",
                           [](ft::NpzFile& m) {
                             ft::NpyArray& w = m.at("weights/motion_in.weight");
                             w.shape = {w.shape[1], w.shape[0]};
                           }),
                    "weight 'motion_in.weight' has shape 659×16, the config needs 16×659");
  expect_load_error(broken("int.ftm",
                           [](ft::NpzFile& m) {
                             ft::NpyArray& w = m.at("weights/token_in.bias");
                             w = ft::NpyArray::from_values(w.shape, std::vector<double>(w.size()),
                                                           ft::NpyDType::i32);
                           }),
                    "weight 'token_in.bias' is not float data");
  expect_load_error(broken("member.ftm", [](ft::NpzFile& m) { m["optimiser/state"] = ft::NpyArray::from_scalar(1); }),
                    "unexpected member 'optimiser/state'");
}

TEST_F(ModelFile, RefusesNonFiniteWeightsAndStats) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const auto poison = [&](const std::string& file, const std::string& key, std::size_t index, double value) {
    return broken(file, [=](ft::NpzFile& m) { m.at(key).values.at(index) = value; });
  };
  expect_load_error(poison("nan.ftm", "weights/encoder.layers.1.linear1.weight", 7, nan),
                    "weight 'encoder.layers.1.linear1.weight' holds NaN (first at flat index 7)");
  expect_load_error(poison("inf.ftm", "weights/positions", 0, -inf), "weight 'positions' holds Inf");
  expect_load_error(poison("mean.ftm", "stats/mean", 100, nan), "stats/mean holds NaN");
  expect_load_error(poison("stdinf.ftm", "stats/std", 3, inf), "stats/std holds Inf");
  expect_load_error(poison("text.ftm", "text_encoder/embedding", 2, nan), "text encoder tensor 'embedding' holds NaN");
}

TEST_F(ModelFile, RefusesBadStats) {
  expect_load_error(poison_stats("zero.ftm", 5, 0.0), "stats/std[5] = 0 is not positive");
  expect_load_error(poison_stats("negative.ftm", 658, -1.0), "stats/std[658] = -1 is not positive");
  expect_load_error(broken("short.ftm",
                           [](ft::NpzFile& m) {
                             ft::NpyArray& s = m.at("stats/std");
                             s.values.pop_back();
                             s.shape = {658};
                           }),
                    "stats/std has shape 658, expected 659 (the config's motion_dim)");
  expect_load_error(broken("nomean.ftm", [](ft::NpzFile& m) { m.erase("stats/mean"); }), "stats/mean missing");
}

TEST_F(ModelFile, SaveRefusesWhatLoadWouldRefuse) {
  const std::string path = (dir_ / "refused.ftm").string();
  ft::ModelBundle model = small_model();
  {
    torch::NoGradGuard no_grad;
    model.denoiser->named_parameters()["text_in.bias"][0] = NAN;
  }
  EXPECT_THROW(ft::save_model(path, model), ft::Error);
  model = small_model();
  model.std[3] = 0;
  EXPECT_THROW(ft::save_model(path, model), ft::Error);
  model = small_model();
  model.config.layers = 3;
  EXPECT_THROW(ft::save_model(path, model), ft::Error);
  EXPECT_THROW(ft::save_model(path, ft::ModelBundle{}), ft::Error);
  EXPECT_FALSE(fs::exists(path));
}

TEST_F(ModelFile, DescribeModelShowsWhatTheFileHolds) {
  const std::string text = ft::describe_model(good_);
  for (const char* part : {"FreeTalker model file, format 1", "file size:", "bytes)", "parameters", "latent_dim: 16",
                           "ff_dim: 32", "dropout: 0.1", "diffusion_steps: 40", "stats (659 dims)",
                           "1 dims at the 1e-3 floor", "text encoder: builtin, 1 tensors (12 values)",
                           "vocabulary: [2 entries]", "training: step 42", "loss: [2 entries]",
                           "\"name\": \"small-test\""})
    EXPECT_NE(text.find(part), std::string::npos) << "missing '" << part << "' in:\n" << text;
  const std::string count = std::to_string(small_config().parameter_count());
  EXPECT_NE(text.find(count.substr(0, count.size() - 3) + "," + count.substr(count.size() - 3)), std::string::npos)
      << text;
  EXPECT_THROW(ft::describe_model((dir_ / "absent.ftm").string()), ft::Error);
}

TEST_F(ModelFile, TinyAssetIsValid) {
  ASSERT_TRUE(fs::exists(kTinyAsset)) << kTinyAsset << " missing: see assets/models/README.md";
  EXPECT_LT(fs::file_size(kTinyAsset), 2u << 20);
  ft::ModelBundle model = ft::load_model(kTinyAsset);
  EXPECT_EQ(model.config.latent_dim, 32);
  EXPECT_EQ(model.config.layers, 2);
  EXPECT_EQ(model.config.heads, 2);
  EXPECT_EQ(model.config.ff_dim, 64);
  EXPECT_EQ(model.config.max_frames, 180);
  EXPECT_EQ(model.config.motion_dim, 659);
  EXPECT_EQ(model.config.audio_dim, 1133);
  EXPECT_EQ(model.config.text_dim, 512);
  EXPECT_EQ(model.config.diffusion_steps, 1000);
  EXPECT_EQ(model.card.value("name", ""), "tiny-random");
  ft::TextEncoder text = ft::TextEncoder::from_bundle(model, "");
  EXPECT_EQ(text.type(), "builtin");
  EXPECT_EQ(text.unknown_words("walks to the podium and waves"), std::vector<std::string>{"and"});
  EXPECT_GT(text.encode({"waves"}).abs().max().item<float>(), 0.0f);
  at::set_num_threads(1);
  const torch::Tensor out = sample_output(model.denoiser, model.config);
  EXPECT_TRUE(torch::isfinite(out).all().item<bool>());
}

// Writes assets/models/tiny-random.ftm. Run on purpose only (assets/models/README.md):
//   build/tests/ft_engine_tests --gtest_also_run_disabled_tests --gtest_filter='*DISABLED_WriteTinyAsset*'
TEST(ModelFileAsset, DISABLED_WriteTinyAsset) {
  ft::DenoiserConfig config;
  config.latent_dim = 32;
  config.layers = 2;
  config.heads = 2;
  config.ff_dim = 64;
  config.max_frames = 180;
  ft::ModelBundle model = ft::ModelBundle::create(config, 1);
  model.card = {{"name", "tiny-random"},
                {"purpose", "tests only: random weights, produces noise-like motion"},
                {"licence", "CC0-1.0 (random numbers, no data)"},
                {"data", "none"},
                {"seed", 1}};
  model.training = {{"step", 0}};
  // A small builtin text encoder (random weights too) so prompts, unknown words and γ run end to end.
  ft::BuiltinTextEncoderConfig text;
  text.embed_dim = 16;
  text.hidden_dim = 32;
  text.hash_buckets = 64;
  ft::TextEncoder::builtin(kTinyCaptions, config.text_dim, text, 1).store_in(model);
  fs::create_directories(fs::path(kTinyAsset).parent_path());
  ft::save_model(kTinyAsset, model);
  EXPECT_NO_THROW(ft::load_model(kTinyAsset));
}

}  // namespace
