// The model pool (engine/model_pool.h): a second generation of the same file reuses the loaded model,
// two at once never share one, and a rewritten file is loaded afresh.
#include "freetalker/engine/model_pool.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <thread>

#include "freetalker/base/error.h"
#include "freetalker/engine/generate.h"
#include "freetalker/timeline/timeline.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;
const std::string kTiny = std::string(FT_ASSETS_DIR) + "/models/tiny-random.ftm";

TEST(ModelPool, AReturnedModelIsLentAgainAndNeverTwiceAtOnce) {
  ft::clear_model_pool();
  const fs::path copy = ft_test::scratch_dir() / "pooled.ftm";
  fs::copy_file(kTiny, copy);
  const ft::InferenceModel* first = nullptr;
  {
    ft::ModelLease a = ft::lease_model(copy.string(), "cpu");
    EXPECT_FALSE(a.reused());
    first = &*a;
    ft::ModelLease b = ft::lease_model(copy.string(), "cpu");  // while a is out: another instance
    EXPECT_FALSE(b.reused());
    EXPECT_NE(&*b, first);
  }
  EXPECT_EQ(ft::idle_models(), 2);
  {
    ft::ModelLease again = ft::lease_model(copy.string(), "cpu");
    EXPECT_TRUE(again.reused());
    EXPECT_EQ(again->path, copy.string());
  }
  // Rewritten (another size and time): loaded afresh, and the pool keeps at most kIdleModels.
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  fs::remove(copy);
  fs::copy_file(std::string(FT_ASSETS_DIR) + "/models/default.ftm", copy);
  {
    ft::ModelLease fresh = ft::lease_model(copy.string(), "cpu");
    EXPECT_FALSE(fresh.reused());
    EXPECT_GT(fresh->bundle.config.latent_dim, 16);  // the other file's network
  }
  EXPECT_EQ(ft::idle_models(), ft::kIdleModels);
  ft::clear_model_pool();
  EXPECT_EQ(ft::idle_models(), 0);
}

TEST(ModelPool, GenerateSaysWhenItReusedTheModelAndGivesTheSameMotion) {
  ft::clear_model_pool();
  const ft::Timeline timeline = ft::parse_timeline(
      nlohmann::json::parse(R"({"fps": 20, "seed": 3, "segments": [{"start": 0, "end": 4, "text": "waves"}]})"), "", "t");
  ft::GenerateConfig config;
  config.model = kTiny;
  config.steps = 3;
  config.method = "ddim";
  config.threads = 1;
  const ft::GeneratedMotion first = ft::generate(timeline, config), second = ft::generate(timeline, config);
  EXPECT_FALSE(first.report["model_reused"].get<bool>());
  EXPECT_TRUE(second.report["model_reused"].get<bool>());
  EXPECT_EQ(first.features, second.features);  // nothing of the first generation stayed in the model
  ft_test::expect_error([&] { ft::lease_model("/nonexistent/model.ftm", "cpu"); }, "/nonexistent/model.ftm");
}

}  // namespace
