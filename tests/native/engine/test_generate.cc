// generate(): a real timeline (text, speech from BEAT, a gap, a short segment) through the tiny model.
#include "freetalker/engine/generate.h"

#include <gtest/gtest.h>

#include <atomic>
#include <fstream>

#include "freetalker/base/error.h"
#include "freetalker/engine/model_file.h"
#include "freetalker/engine/sampler.h"
#include "freetalker/eval/motion_metrics.h"
#include "freetalker/motion/foot_planting.h"
#include "freetalker/motion/motion_features.h"
#include "freetalker/motion/skeleton.h"
#include "freetalker/timeline/timeline.h"
#include "test_support.h"

namespace {

const std::string kTiny = std::string(FT_ASSETS_DIR) + "/models/tiny-random.ftm";

ft::Timeline talk(const std::filesystem::path& dir) {
  const std::string wav = ft_test::shared_path("data/beat/wav/2_scott_0_14_14.wav");
  nlohmann::json j = {{"fps", 30},
                      {"seed", 7},
                      {"segments",
                       {{{"start", 0.0}, {"end", 4.0}, {"text", "walks to the podium and waves"}},
                        {{"start", 4.0}, {"end", 12.0}, {"audio", wav}, {"audio_offset", 10.0}, {"gamma", 0.0}},
                        {{"start", 13.0}, {"end", 15.0}, {"text", "bows deeply"}, {"gamma", 1.0}, {"seed", 3}}}}};
  const std::string path = (dir / "talk.json").string();
  std::ofstream(path) << j.dump(1);
  return ft::load_timeline(path);
}

ft::GenerateConfig fast() {
  ft::GenerateConfig c;
  c.model = kTiny;
  c.steps = 4;
  c.method = "ddim";
  c.threads = 1;
  return c;
}

}  // namespace

TEST(Generate, TimelineBecomesOneMotionOfExactlyItsLength) {
  const ft::Timeline timeline = talk(ft_test::scratch_dir());
  std::vector<std::string> stages;
  double last = -1;
  const ft::GeneratedMotion m = ft::generate(timeline, fast(), [&](const ft::GenerateProgress& p) {
    if (stages.empty() || stages.back() != p.stage) stages.push_back(p.stage);
    EXPECT_GE(p.fraction, last);
    last = p.fraction;
  });
  EXPECT_EQ(m.clip.frames(), 450);  // 15 s at 30 fps
  EXPECT_DOUBLE_EQ(m.clip.fps, 30.0);
  EXPECT_EQ(m.positions.rows(), 450);
  EXPECT_EQ(m.positions.cols(), 165);
  EXPECT_TRUE(m.positions.allFinite());
  ASSERT_EQ(m.frame_segment.size(), 450u);
  EXPECT_EQ(m.frame_segment[0], 0);
  EXPECT_EQ(m.frame_segment[200], 1);
  EXPECT_EQ(m.frame_segment[375], -1);  // the gap 12–13 s
  EXPECT_EQ(m.frame_segment[449], 2);
  EXPECT_EQ(stages.front(), "conditions");
  EXPECT_EQ(stages.back(), "done");
  EXPECT_DOUBLE_EQ(last, 1.0);
  const nlohmann::json& r = m.report;
  EXPECT_EQ(r["frames"], 450);
  EXPECT_EQ(r["model_frames"], 300);
  EXPECT_EQ(r["text_encoder"], "builtin");
  ASSERT_EQ(r["segments"].size(), 3u);
  EXPECT_EQ(r["segments"][0]["unknown_words"], nlohmann::json::array({"and"}));
  EXPECT_EQ(r["segments"][1]["audio_frames"], 160);
  EXPECT_EQ(r["segments"][2]["unknown_words"], nlohmann::json::array({"deeply"}));
  EXPECT_GE(r["clips"].size(), 3u);
  EXPECT_FALSE(r["notes"].empty()) << "the 2-s 'bows' segment is padded to a full clip";
  ASSERT_EQ(m.transitions.size(), r["clips"].size() - 1);
  EXPECT_DOUBLE_EQ(m.transitions[0], (int(r["clips"][1]["start_frame"]) + 20) / 20.0);
  // The naive baseline (independent clips, no handshakes) runs through the same path and differs.
  ft::GenerateConfig naive = fast();
  naive.handshakes = false;
  const ft::GeneratedMotion n = ft::generate(timeline, naive);
  EXPECT_EQ(n.clip.frames(), 450);
  EXPECT_NE(n.clip.rotations, m.clip.rotations);
}

TEST(Generate, SeededCancellableAndClearAboutBadInput) {
  const auto dir = ft_test::scratch_dir();
  const ft::Timeline timeline = talk(dir);
  const ft::GeneratedMotion a = ft::generate(timeline, fast()), b = ft::generate(timeline, fast());
  EXPECT_EQ(a.clip.rotations, b.clip.rotations);
  ft::GenerateConfig other = fast();
  other.seed = 8;
  EXPECT_NE(ft::generate(timeline, other).clip.rotations, a.clip.rotations);

  std::atomic<bool> cancel{false};
  EXPECT_THROW(ft::generate(timeline, fast(),
                            [&](const ft::GenerateProgress& p) {
                              if (p.stage == "first take") cancel = true;
                            },
                            &cancel),
               ft::Cancelled);
  ft::GenerateConfig bad = fast();
  bad.steps = 0;
  ft_test::expect_error([&] { ft::generate(timeline, bad); }, "'steps' must be in [1, 1000]");
  bad = fast();
  bad.model = (dir / "nothing.ftm").string();
  ft_test::expect_error([&] { ft::generate(timeline, bad); }, "nothing.ftm");
  // A segment whose speech file is not audio: the error names the timeline and the segment.
  std::ofstream((dir / "notes.wav").string()) << "not audio";
  nlohmann::json j = {{"segments", {{{"start", 0.0}, {"end", 5.0}, {"audio", "notes.wav"}}}}};
  std::ofstream((dir / "bad.json").string()) << j.dump();
  ft_test::expect_error([&] { ft::generate(ft::load_timeline((dir / "bad.json").string()), fast()); },
                        "bad.json: segment 1: ");
}

// A model trained at a shifted noise schedule (DenoiserConfig::noise_shift) carries it in its file, and
// generate samples with it: the same weights at shift 1 and 4 give other motion, each reproducibly.
TEST(Generate, SamplesWithTheNoiseScheduleStoredInTheModel) {
  const auto dir = ft_test::scratch_dir();
  const ft::Timeline timeline = talk(dir);
  ft::ModelBundle bundle = ft::load_model(kTiny);
  ft::DenoiserConfig shifted = bundle.config;
  shifted.noise_shift = 4.0;
  bundle.reshape(shifted);
  const std::string path = (dir / "shifted.ftm").string();
  ft::save_model(path, bundle);
  EXPECT_EQ(ft::load_model(path).config.noise_shift, 4.0);
  EXPECT_EQ(ft::load_model(kTiny).config.noise_shift, 1.0);  // files without the key: the plain cosine

  ft::GenerateConfig config = fast();
  const ft::GeneratedMotion plain = ft::generate(timeline, config);
  config.model = path;
  const ft::GeneratedMotion a = ft::generate(timeline, config), b = ft::generate(timeline, config);
  EXPECT_EQ(a.clip.rotations, b.clip.rotations);
  EXPECT_GT((a.positions - plain.positions).cwiseAbs().maxCoeff(), 1e-3);
}

// Foot planting in generate() is motion/foot_planting.h on the sampled rows, streamed as DoubleTake emits
// them: the same rows as planting the unplanted talk at once, and feet that slide less.
TEST(Generate, PlantedFeetAreTheSampledTalkWithItsStanceFeetHeld) {
  const auto dir = ft_test::scratch_dir();
  const ft::Timeline timeline = talk(dir);
  ft::GenerateConfig config = fast();
  config.model = ft_test::test_data_path("models/synth-small.ftm");
  config.steps = 20;
  config.foot_planting = false;
  const ft::GeneratedMotion loose = ft::generate(timeline, config);
  EXPECT_EQ(loose.report["foot_planting"]["enabled"], false);
  config.foot_planting = true;
  const ft::GeneratedMotion planted = ft::generate(timeline, config);

  ft::Matrix expected = loose.features.cast<double>();
  ft::FootPlanting planting(ft::Skeleton::smplx_neutral(), 20.0);
  const ft::FootPlantingStats stats = ft::plant_feet(planting, expected);
  ASSERT_GT(stats.planted_steps, 0);
  EXPECT_EQ(planted.report["foot_planting"]["planted_steps"], stats.planted_steps);
  EXPECT_EQ(planted.report["foot_planting"]["model_steps"], int(expected.rows()) - 1);
  const ft::Matrix got = planted.features.cast<double>();
  using L = ft::FeatureLayout;
  EXPECT_LT((got.middleCols(L::kRootVelocity, 2) - expected.middleCols(L::kRootVelocity, 2)).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_EQ(got.col(L::kRootYawVelocity), expected.col(L::kRootYawVelocity));
  EXPECT_EQ(got.rightCols(L::kDim - L::kRootHeight), expected.rightCols(L::kDim - L::kRootHeight));

  const double before = ft::measure_foot_skating(loose.positions, timeline.fps).skating_fraction;
  const double after = ft::measure_foot_skating(planted.positions, timeline.fps).skating_fraction;
  std::printf("[ foot planting ] %d of %d model steps planted; feet slide in %.1f %% of frames, was %.1f %%\n",
              stats.planted_steps, stats.steps, 100 * after, 100 * before);
  EXPECT_LT(after, before);
}

namespace {

// Mean |second difference| of the model rows [from, to): the frame-to-frame jitter smoothing removes.
double jitter(const ft::MatrixF& rows, int from, int to) {
  const ft::MatrixF d2 = rows.middleRows(from + 2, to - from - 2) - 2 * rows.middleRows(from + 1, to - from - 2) +
                         rows.middleRows(from, to - from - 2);
  return d2.cwiseAbs().mean();
}

}  // namespace

// Speech smoothing takes the jitter off the frames with speech and leaves a text segment away from
// them as it was sampled.
TEST(Generate, SpeechSmoothingSmoothsTheSpeechAndLeavesTheTextAlone) {
  const ft::Timeline timeline = talk(ft_test::scratch_dir());
  ft::GenerateConfig config = fast();
  config.foot_planting = false;   // compare the sampled rows themselves
  config.speech_guidance = 1.0;   // the smoothing alone
  config.speech_smoothing = 0.0;
  const ft::GeneratedMotion plain = ft::generate(timeline, config);
  config.speech_smoothing = 1.6;
  const ft::GeneratedMotion smoothed = ft::generate(timeline, config);
  EXPECT_EQ(smoothed.report["speech_smoothing"], 1.6);
  // Model rows at 20 fps: the speech is 4–12 s (rows 80–240), the text before it 0–4 s.
  const double speech_before = jitter(plain.features, 90, 230), speech_after = jitter(smoothed.features, 90, 230);
  const double text_before = jitter(plain.features, 0, 40), text_after = jitter(smoothed.features, 0, 40);
  std::printf("[ speech smoothing ] jitter on speech %.4f -> %.4f, on the text before it %.4f -> %.4f\n", speech_before,
              speech_after, text_before, text_after);
  EXPECT_LT(speech_after, 0.5 * speech_before);
  EXPECT_NEAR(text_after, text_before, 0.05 * text_before);
  config.speech_smoothing = ft::kMaxSmoothingFrames + 1;
  ft_test::expect_error([&] { ft::generate(timeline, config); }, "speech_smoothing");
}
