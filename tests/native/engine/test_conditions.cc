// TalkConditions: a segment playing a slice of a long recording reads only that slice (and 1 s of
// context), and gets the same speech rows as the whole file's features would give.
#include "freetalker/engine/conditions.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "audio_test_signals.h"
#include "freetalker/base/constants.h"
#include "freetalker/conditions/audio_features.h"
#include "freetalker/conditions/audio_decode.h"
#include "freetalker/timeline/timeline.h"
#include "freetalker/timeline/timeline_plan.h"
#include "test_support.h"

namespace {

const std::string kTiny = std::string(FT_ASSETS_DIR) + "/models/tiny-random.ftm";
const std::string kSpeech = ft_test::shared_path("data/beat/wav/2_scott_0_14_14.wav");

// The speech rows a one-segment talk plays from `audio` at `offset` seconds, next to the same rows of
// the whole file's features as the model sees them.
void expect_rows_of_whole_file(const std::filesystem::path& dir, const std::string& audio, double offset,
                               double seconds) {
  nlohmann::json j = {{"fps", 20}, {"segments", {{{"start", 0.0}, {"end", seconds}, {"audio", audio},
                                                  {"audio_offset", offset}}}}};
  std::ofstream((dir / "talk.json").string()) << j.dump();
  const ft::Timeline timeline = ft::load_timeline((dir / "talk.json").string());
  ft::InferenceModel model = ft::InferenceModel::load(kTiny);
  const ft::TimelinePlan plan = ft::plan_timeline(timeline);
  const ft::TalkConditions talk = ft::TalkConditions::build(timeline, plan, model);
  const int frames = int(seconds * ft::kModelFps), first = int(offset * ft::kModelFps);
  const torch::Tensor got = talk.speech_rows(0, frames);
  ft::AudioFeatureConfig config = model.bundle.audio;
  const ft::MatrixF whole = ft::audio_features_from_file(audio, config);
  const ft::MatrixF expected = ft::speech_as_model_sees(whole.middleRows(first, frames), config);
  const auto cpu = got.contiguous();
  const Eigen::Map<const ft::MatrixF> rows(cpu.data_ptr<float>(), cpu.size(0), cpu.size(1));
  // The onset flag is a peak picker's decision: compare it exactly; the rest to float rounding.
  EXPECT_EQ(rows.col(ft::kAudioOnset), expected.col(ft::kAudioOnset)) << audio;
  EXPECT_LT((rows.leftCols(ft::kAudioWavlm) - expected.leftCols(ft::kAudioWavlm)).cwiseAbs().maxCoeff(), 2e-3) << audio;
  EXPECT_EQ(talk.segment_report[0]["audio_frames"].get<int>(), frames);
}

}  // namespace

TEST(TalkConditions, ASliceOfARecordingGivesTheWholeFilesRows) {
  expect_rows_of_whole_file(ft_test::scratch_dir(), kSpeech, 12.0, 6.0);
}

TEST(TalkConditions, ASliceOfA44kRecordingGivesTheWholeFilesRowsToo) {
  const ft::DecodedAudio speech = ft::decode_audio(kSpeech);
  const auto dir = ft_test::scratch_dir();
  const std::string path = (dir / "speech44k.wav").string();
  ft_test::write_audio(path, ft::resample_audio(speech.samples, 16000, 44100), 44100, 1, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  expect_rows_of_whole_file(dir, path, 7.35, 5.0);  // a start that is no whole number of 44.1 kHz frames per row
}

TEST(TalkConditions, AnOffsetPastTheEndIsRefusedNamingTheSegment) {
  const auto dir = ft_test::scratch_dir();
  nlohmann::json j = {{"segments", {{{"start", 0.0}, {"end", 4.0}, {"audio", kSpeech}, {"audio_offset", 5000.0}}}}};
  std::ofstream((dir / "talk.json").string()) << j.dump();
  const ft::Timeline timeline = ft::load_timeline((dir / "talk.json").string());
  ft::InferenceModel model = ft::InferenceModel::load(kTiny);
  try {
    ft::TalkConditions::build(timeline, ft::plan_timeline(timeline), model);
    FAIL() << "an offset past the end was accepted";
  } catch (const ft::Error& e) {
    EXPECT_NE(std::string(e.what()).find("segment 1: audio_offset 5000"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("past the end"), std::string::npos) << e.what();
  }
}
