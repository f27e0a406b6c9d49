// The timeline JSON (DESIGN §9, docs/TIMELINE.md): values, path resolution, validation messages, round trip.
#include "freetalker/timeline/timeline.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "freetalker/base/error.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The timeline only checks that audio files exist (decoding happens in audio_decode), so any bytes do.
void touch(const fs::path& file) { std::ofstream(file, std::ios::binary) << "RIFF"; }

// The example of docs/TIMELINE.md and the interface.
json example() {
  return json::parse(R"({"fps": 30, "seed": 7,
    "segments": [{"start": 0.0, "end": 4.0, "text": "walks to the podium and waves"},
                 {"start": 4.0, "end": 12.5, "audio": "speech.wav", "audio_offset": 0.0, "gamma": 0.0},
                 {"start": 12.5, "end": 15.0, "text": "bows", "gamma": 1.0, "seed": 3}]})");
}

// `segments[i]` replaced by `segment` in the example; parsed next to a speech.wav in `dir`.
void expect_segment_error(const fs::path& dir, int i, const json& segment, const std::string& needle) {
  json j = example();
  j["segments"][i] = segment;
  ft_test::expect_error([&] { ft::parse_timeline(j, dir.string(), "talk.json"); },
                        "talk.json: segment " + std::to_string(i + 1) + ": " + needle);
}

TEST(Timeline, ExampleParsesWithItsValues) {
  const fs::path dir = ft_test::scratch_dir();
  touch(dir / "speech.wav");
  const ft::Timeline t = ft::parse_timeline(example(), dir.string(), "talk.json");
  EXPECT_EQ(t.fps, 30);
  EXPECT_EQ(t.seed, 7u);
  EXPECT_EQ(t.source, "talk.json");
  ASSERT_EQ(t.segments.size(), 3u);
  const ft::TimelineSegment& wave = t.segments[0];
  EXPECT_EQ(wave.text, "walks to the podium and waves");
  EXPECT_TRUE(wave.has_text());
  EXPECT_FALSE(wave.has_audio());
  EXPECT_EQ(wave.gamma, ft::kDefaultGamma);  // default
  EXPECT_FALSE(wave.seed.has_value());
  const ft::TimelineSegment& talk = t.segments[1];
  EXPECT_EQ(talk.start, 4.0);
  EXPECT_EQ(talk.end, 12.5);
  EXPECT_FALSE(talk.has_text());
  EXPECT_EQ(talk.gamma, 0.0);
  EXPECT_EQ(fs::path(talk.audio), fs::absolute(dir / "speech.wav").lexically_normal());
  EXPECT_TRUE(fs::path(talk.audio).is_absolute());
  ASSERT_TRUE(t.segments[2].seed.has_value());
  EXPECT_EQ(*t.segments[2].seed, 3u);
  EXPECT_EQ(t.segments[2].index, 2);
  EXPECT_EQ(t.duration(), 15.0);
  EXPECT_EQ(t.output_frames(), 450);
  EXPECT_EQ(t.segment_at(4.0), 1);  // half-open: 4.0 belongs to the second segment
  EXPECT_EQ(t.segment_at(15.0), -1);
}

TEST(Timeline, LoadResolvesAudioNextToTheJsonNotTheWorkingDirectory) {
  const fs::path dir = ft_test::scratch_dir();
  fs::create_directories(dir / "talk" / "sound");
  touch(dir / "talk" / "sound" / "speech.wav");
  json j = example();
  j["segments"][1]["audio"] = "sound/speech.wav";
  std::ofstream(dir / "talk" / "timeline.json") << j.dump(1);
  const ft::Timeline t = ft::load_timeline((dir / "talk" / "timeline.json").string());
  EXPECT_EQ(fs::path(t.segments[1].audio), fs::absolute(dir / "talk" / "sound" / "speech.wav").lexically_normal());
  EXPECT_EQ(t.source, (dir / "talk" / "timeline.json").string());

  // An absolute path is kept as it is.
  j["segments"][1]["audio"] = fs::absolute(dir / "talk" / "sound" / "speech.wav").string();
  EXPECT_EQ(ft::parse_timeline(j, "/nowhere", "t.json").segments[1].audio, j["segments"][1]["audio"]);
}

TEST(Timeline, LoadNamesMissingAndBrokenFiles) {
  const fs::path dir = ft_test::scratch_dir();
  ft_test::expect_error([&] { ft::load_timeline((dir / "absent.json").string()); }, "absent.json: cannot open");
  std::ofstream(dir / "broken.json") << "{\"fps\": 30, ";
  ft_test::expect_error([&] { ft::load_timeline((dir / "broken.json").string()); }, "broken.json: not valid JSON");
  // A missing audio file names the timeline file, the segment and the path that was tried.
  std::ofstream(dir / "talk.json") << example().dump();
  ft_test::expect_error([&] { ft::load_timeline((dir / "talk.json").string()); },
                        "talk.json: segment 2: audio file \"speech.wav\" not found");
}

TEST(Timeline, SegmentErrorsNameTheSegment) {
  const fs::path dir = ft_test::scratch_dir();
  touch(dir / "speech.wav");
  expect_segment_error(dir, 2, {{"start", 12.5}, {"end", 15.0}, {"txt", "bows"}}, "unknown key 'txt'");
  expect_segment_error(dir, 2, {{"end", 15.0}}, "missing key 'start'");
  expect_segment_error(dir, 2, {{"start", 12.5}}, "missing key 'end'");
  expect_segment_error(dir, 2, {{"start", "12.5"}, {"end", 15.0}}, "'start' must be a finite number");
  expect_segment_error(dir, 0, {{"start", -1.0}, {"end", 4.0}}, "starts before 0 s");
  expect_segment_error(dir, 2, {{"start", 15.0}, {"end", 15.0}}, "must end after it starts [15.0, 15.0)");
  expect_segment_error(dir, 2, {{"start", 12.5}, {"end", 1e9}}, "ends at 1e+09 s, beyond the 86400.0 s");
  expect_segment_error(dir, 2, {{"start", 12.5}, {"end", 15.0}, {"text", 3}}, "'text' must be a string");
  expect_segment_error(dir, 2, {{"start", 12.5}, {"end", 15.0}, {"audio", "gone.wav"}},
                       "audio file \"gone.wav\" not found");
  expect_segment_error(dir, 1, {{"start", 4.0}, {"end", 12.5}, {"audio", "speech.wav"}, {"audio_offset", -0.5}},
                       "'audio_offset' must be >= 0 s");
  expect_segment_error(dir, 1, {{"start", 4.0}, {"end", 12.5}, {"audio", "speech.wav"}, {"audio_offset", "0"}},
                       "'audio_offset' must be a finite number");
  expect_segment_error(dir, 2, {{"start", 12.5}, {"end", 15.0}, {"audio_offset", 1.0}},
                       "'audio_offset' given without 'audio'");
  for (const json& gamma : {json(-0.1), json(10.5), json("1"), json(nullptr)})
    expect_segment_error(dir, 2, {{"start", 12.5}, {"end", 15.0}, {"gamma", gamma}}, "'gamma' must be a number in [0, 10]");
  for (const json& seed : {json(-3), json(3.5), json("3"), json(9223372036854775808ull)})
    expect_segment_error(dir, 2, {{"start", 12.5}, {"end", 15.0}, {"seed", seed}}, "'seed' must be an integer in [0, 2^63)");
  expect_segment_error(dir, 2, {{"start", 12.5}, {"end_frame", 450}}, "give 'start'/'end' (seconds) or 'start_frame'/'end_frame'");
  expect_segment_error(dir, 2, {{"start_frame", 375}}, "missing key 'end_frame'");
  expect_segment_error(dir, 2, {{"start_frame", 375.5}, {"end_frame", 450}}, "'start_frame' must be an integer");
  expect_segment_error(dir, 2, "bows", "expected a JSON object");
}

TEST(Timeline, OverlapNamesBothSegmentsAndTheirTimes) {
  const fs::path dir = ft_test::scratch_dir();
  // JSON order 0, 1, 2, 3 but by start: 0 [0,2), 1 [3,5), 3 [4,6): the later-starting one is at fault.
  const json j = {{"segments",
                   {{{"start", 0.0}, {"end", 2.0}}, {{"start", 3.0}, {"end", 5.0}}, {{"start", 7.0}, {"end", 8.0}},
                    {{"start", 4.0}, {"end", 6.0}}}}};
  ft_test::expect_error([&] { ft::parse_timeline(j, dir.string(), "talk.json"); },
                        "talk.json: segment 4: [4.0, 6.0) overlaps segment 2 [3.0, 5.0)");
  // Touching ends are not overlaps (half-open ranges).
  const json touching = {{"segments", {{{"start", 0.0}, {"end", 2.0}}, {{"start", 2.0}, {"end", 3.0}}}}};
  EXPECT_EQ(ft::parse_timeline(touching, dir.string(), "t.json").segments.size(), 2u);
}

TEST(Timeline, TopLevelErrorsNameTheFile) {
  const fs::path dir = ft_test::scratch_dir();
  touch(dir / "speech.wav");
  const auto expect_top = [&](const json& j, const std::string& needle) {
    ft_test::expect_error([&] { ft::parse_timeline(j, dir.string(), "talk.json"); }, "talk.json: " + needle);
  };
  json j = example();
  j["speed"] = 2;
  expect_top(j, "unknown key 'speed'");
  // Below 1 fps a timeline in seconds rounds to (nearly) no frames: 0.001 fps wrote empty outputs.
  for (const json& fps : {json(0), json(-30), json(0.001), json(0.5), json(1001), json("30")}) {
    j = example();
    j["fps"] = fps;
    expect_top(j, "'fps' must be a number in [1, 1000]");
  }
  j = example();
  j["seed"] = -1;
  expect_top(j, "'seed' must be an integer in [0, 2^63)");
  j["seed"] = 1.5;
  expect_top(j, "'seed' must be an integer in [0, 2^63)");
  j["seed"] = 18446744073709551615ull;  // was accepted: the CLI and Python could not even hold it
  expect_top(j, "'seed' must be an integer in [0, 2^63)");
  expect_top(json{{"fps", 30}}, "missing key 'segments'");
  expect_top(json{{"segments", json::array()}}, "'segments' is empty");
  expect_top(json{{"segments", json::object()}}, "'segments' must be an array");
  expect_top(json::array(), "a timeline must be a JSON object");
}

TEST(Timeline, GapsIdleSegmentsAndAnyOrderAreAllowed) {
  const fs::path dir = ft_test::scratch_dir();
  const json j = {{"segments", {{{"start", 6.0}, {"end", 8.0}, {"text", "bows"}}, {{"start", 1.0}, {"end", 3.0}}}}};
  const ft::Timeline t = ft::parse_timeline(j, dir.string(), "t.json");
  EXPECT_EQ(t.fps, 30);  // default
  EXPECT_EQ(t.seed, 0u);
  ASSERT_EQ(t.segments.size(), 2u);
  EXPECT_EQ(t.segments[0].start, 1.0);  // sorted by start…
  EXPECT_EQ(t.segments[0].index, 1);    // …keeping the JSON position
  EXPECT_FALSE(t.segments[0].has_text() || t.segments[0].has_audio());  // explicit idle
  EXPECT_EQ(t.segments[1].text, "bows");
  EXPECT_EQ(t.duration(), 8.0);  // the gap before the first segment counts
  EXPECT_EQ(t.segment_at(0.5), -1);
  EXPECT_EQ(t.segment_at(4.0), -1);
}

TEST(Timeline, FramesAreSceneFramesAtTheTimelineFps) {
  const fs::path dir = ft_test::scratch_dir();
  const json j = {{"fps", 24},
                  {"segments", {{{"start_frame", 0}, {"end_frame", 36}}, {{"start", 1.5}, {"end", 2.5}}}}};
  const ft::Timeline t = ft::parse_timeline(j, dir.string(), "t.json");
  EXPECT_DOUBLE_EQ(t.segments[0].end, 1.5);  // 36 frames at 24 fps
  EXPECT_EQ(t.output_frames(), 60);
  // Frames at 30 fps against seconds that overlap them.
  const json overlap = {{"fps", 30},
                        {"segments", {{{"start_frame", 0}, {"end_frame", 46}}, {{"start", 1.5}, {"end", 2.5}}}}};
  ft_test::expect_error([&] { ft::parse_timeline(overlap, dir.string(), "t.json"); }, "segment 2: [1.5, 2.5) overlaps segment 1");
}

TEST(Timeline, ArrivalTargetsAreReadAndChecked) {
  const fs::path dir = ft_test::scratch_dir();
  touch(dir / "speech.wav");
  json j = example();
  j["segments"][0]["arrive"] = {0.5, 3.0};
  j["segments"][2]["arrive"] = {-1, 2};
  j["segments"][2]["arrive_in"] = "talk";
  j["segments"][2]["arrive_facing"] = 90;
  const ft::Timeline t = ft::parse_timeline(j, dir.string(), "talk.json");
  ASSERT_TRUE(t.segments[0].arrive && t.segments[2].arrive);
  EXPECT_FALSE(t.segments[1].arrive);
  EXPECT_EQ(t.segments[0].arrive->x, 0.5);
  EXPECT_EQ(t.segments[0].arrive->z, 3.0);
  EXPECT_FALSE(t.segments[0].arrive->in_talk_frame);
  EXPECT_FALSE(t.segments[0].arrive->facing_degrees);
  EXPECT_TRUE(t.segments[2].arrive->in_talk_frame);
  EXPECT_EQ(*t.segments[2].arrive->facing_degrees, 90.0);
  const json written = ft::timeline_to_json(t);
  EXPECT_EQ(ft::timeline_to_json(ft::parse_timeline(written, "/elsewhere", "talk.json")), written);

  const json base = {{"start", 12.5}, {"end", 15.0}, {"text", "walks"}};
  const auto with = [&](const json& extra) { json s = base; s.update(extra); return s; };
  for (const json& to : {json(3.0), json({1.0}), json({1.0, 2.0, 3.0}), json({"1", 2.0}), json({1.0, nullptr})})
    expect_segment_error(dir, 2, with({{"arrive", to}}), "'arrive' must be [x, z] in metres");
  expect_segment_error(dir, 2, with({{"arrive", {0.0, -2000.0}}}), "'arrive' is 2000 m away; at most 1000 m");
  expect_segment_error(dir, 2, with({{"arrive", {1.0, 2.0}}, {"arrive_in", "world"}}), "'arrive_in' must be \"segment\" or \"talk\"");
  expect_segment_error(dir, 2, with({{"arrive", {1.0, 2.0}}, {"arrive_facing", "left"}}), "'arrive_facing' must be a finite number");
  expect_segment_error(dir, 2, with({{"arrive", {1.0, 2.0}}, {"arrive_facing", 1000}}), "'arrive_facing' must be in [-720, 720]");
  expect_segment_error(dir, 2, with({{"arrive_facing", 90}}), "'arrive_facing' given without 'arrive'");
  expect_segment_error(dir, 2, with({{"arrive_in", "talk"}}), "'arrive_in' given without 'arrive'");
}

TEST(Timeline, ToJsonRoundTrips) {
  const fs::path dir = ft_test::scratch_dir();
  touch(dir / "speech.wav");
  json j = example();
  j["fps"] = 29.97;
  j["segments"].push_back({{"start_frame", 500}, {"end_frame", 520}, {"seed", 9223372036854775807ull}});
  std::swap(j["segments"][0], j["segments"][2]);  // out of order on purpose
  const ft::Timeline t = ft::parse_timeline(j, dir.string(), "talk.json");
  const json written = ft::timeline_to_json(t);
  // Parsed from anywhere: audio paths are absolute now.
  const ft::Timeline back = ft::parse_timeline(json::parse(written.dump()), "/elsewhere", "talk.json");
  EXPECT_EQ(ft::timeline_to_json(back), written);
  EXPECT_EQ(back.fps, 29.97);
  EXPECT_EQ(back.seed, 7u);
  ASSERT_EQ(back.segments.size(), t.segments.size());
  for (std::size_t i = 0; i < t.segments.size(); ++i) {
    const ft::TimelineSegment &a = t.segments[i], &b = back.segments[i];
    EXPECT_EQ(a.index, b.index);
    EXPECT_EQ(a.start, b.start);  // exact: the JSON keeps every double bit
    EXPECT_EQ(a.end, b.end);
    EXPECT_EQ(a.text, b.text);
    EXPECT_EQ(a.audio, b.audio);
    EXPECT_EQ(a.audio_offset, b.audio_offset);
    EXPECT_EQ(a.gamma, b.gamma);
    EXPECT_EQ(a.seed, b.seed);
  }
  EXPECT_EQ(written["segments"][0]["text"], "bows");  // JSON order is kept, not start order
  EXPECT_EQ(*back.segments.back().seed, 9223372036854775807ull);  // the largest seed, 2^63 − 1
}

}  // namespace

TEST(Timeline, SeedsBuiltInCodeAreAccepted) {
  // nlohmann::json built in C++ holds 7 as a signed integer (a parsed file holds it as unsigned).
  const nlohmann::json j = {{"seed", 1234567}, {"segments", {{{"start", 0.0}, {"end", 1.0}, {"seed", 3}}}}};
  const ft::Timeline t = ft::parse_timeline(j, "", "code");
  EXPECT_EQ(t.seed, 1234567u);
  EXPECT_EQ(t.segments[0].seed, std::optional<std::uint64_t>(3));
  ft_test::expect_error([] { ft::parse_timeline({{"seed", -1}, {"segments", {{{"start", 0.0}, {"end", 1.0}}}}}, "", "code"); },
                        "'seed' must be an integer in [0, 2^63)");
}

// A key given twice kept only the last value, silently; a folder given as the timeline said nothing useful.
TEST(Timeline, DuplicateKeysAndFoldersAreRefusedByName) {
  const auto dir = ft_test::scratch_dir();
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream((dir / name).string()) << text;
    return (dir / name).string();
  };
  ft_test::expect_error([&] { ft::load_timeline(write("top.json", R"({"fps": 30, "fps": 24, "segments": [{"start": 0, "end": 1}]})")); },
                        "the key 'fps' is given twice");
  ft_test::expect_error(
      [&] { ft::load_timeline(write("seg.json", R"({"segments": [{"start": 0, "end": 1, "gamma": 1, "gamma": 3}]})")); },
      "the key 'gamma' is given twice");
  // The same key in two different objects is fine.
  EXPECT_EQ(ft::load_timeline(write("ok.json", R"({"segments": [{"start": 0, "end": 1}, {"start": 1, "end": 2}]})")).segments.size(), 2u);
  ft_test::expect_error([&] { ft::load_timeline(dir.string()); }, "it is a folder, not a file");
  ft_test::expect_error([&] { ft::load_timeline((dir / "absent.json").string()); }, "cannot open the timeline file: not found");
}
