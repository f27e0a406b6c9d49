// The seam criterion (DESIGN §9, issue 5): on a trained model, DoubleTake's transitions stand out from the
// motion around them far less than naive concatenation of independently sampled clips. The model is
// tests/data/models/synth-small.ftm, trained on the procedural corpus (its README has the recipe): a
// random-weight model cannot show it, its every frame is a jump.
#include <gtest/gtest.h>

#include <cstdio>

#include "freetalker/engine/generate.h"
#include "freetalker/eval/seam_metrics.h"
#include "freetalker/timeline/timeline.h"
#include "test_support.h"

TEST(Seams, DoubleTakeBeatsNaiveConcatenationOnATrainedModel) {
  const char* prompts[] = {"a person waves with the right hand", "a person bows", "the person raises both hands",
                           "a person claps", "the speaker points to the left", "a person nods",
                           "the person crosses the arms", "a person shrugs"};
  nlohmann::json segments = nlohmann::json::array();
  for (int i = 0; i < 8; ++i) segments.push_back({{"start", 4.0 * i}, {"end", 4.0 * (i + 1)}, {"text", prompts[i]}});
  const ft::Timeline timeline = ft::parse_timeline({{"fps", 30}, {"seed", 3}, {"segments", segments}}, "", "seams");
  ft::GenerateConfig config;
  config.model = ft_test::test_data_path("models/synth-small.ftm");
  config.steps = 50;
  config.threads = 2;
  const ft::GeneratedMotion joined = ft::generate(timeline, config);
  config.handshakes = false;  // independent clips, joined as they are
  const ft::GeneratedMotion naive = ft::generate(timeline, config);
  ASSERT_EQ(joined.transitions.size(), 7u);
  ASSERT_EQ(naive.transitions, joined.transitions);
  const ft::SeamReport a = ft::measure_seams(joined.positions, joined.fps, joined.transitions);
  const ft::SeamReport b = ft::measure_seams(naive.positions, naive.fps, naive.transitions);
  std::printf("[ seams ] jump at a transition / median jump elsewhere, mean (worst): DoubleTake %.1f (%.1f), "
              "naive %.1f (%.1f)\n", a.mean_ratio, a.worst_ratio, b.mean_ratio, b.worst_ratio);
  EXPECT_LT(a.mean_ratio, 0.5 * b.mean_ratio);
  EXPECT_LT(a.worst_ratio, b.worst_ratio);
  int better = 0;
  for (size_t i = 0; i < a.ratios.size(); ++i) better += a.ratios[i] < b.ratios[i];
  EXPECT_GE(better, 5) << "DoubleTake should smooth most transitions, not just the average";
}
