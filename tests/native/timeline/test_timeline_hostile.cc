// Hostile timeline JSON, as native/fuzz/fuzz_timeline.cc feeds it (issue 21): whatever the text, the
// answer is a Timeline or an ft::Error with a short message naming the source, and parse_timeline_text
// (the fuzzer's entry point, which load_timeline reads its file into) is the same parser as the file path.
#include "freetalker/timeline/timeline.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "freetalker/base/error.h"
#include "test_support.h"

namespace {

std::string message_of(const std::string& text) {
  try {
    ft::parse_timeline(nlohmann::json::parse(text), "", "hostile.json");
  } catch (const ft::Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no ft::Error for " << text.substr(0, 80);
  return "";
}

// The error message used to dump the offending value whole: dump() recurses once per level, so 100,000
// nested '[' (200 KB of JSON, which nlohmann parses without recursion) overflowed the stack.
TEST(TimelineHostile, DeeplyNestedValuesAreNamedNotDumped) {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  EXPECT_EQ(message_of(R"({"segments": [)" + deep + "]}"),
            "hostile.json: segment 1: expected a JSON object, got an array of 1 item");
  const std::string fps = message_of(R"({"fps": {"a": )" + deep + R"(, "b": 2}, "segments": []})");
  EXPECT_EQ(fps.rfind("hostile.json: 'fps' must be a number in ", 0), 0u) << fps;
  EXPECT_NE(fps.find("], got an object with 2 keys"), std::string::npos) << fps;
}

// A long value is cut, at a character boundary so the message stays UTF-8 (Python turns it into a str).
TEST(TimelineHostile, LongValuesAreCutInMessages) {
  std::string text;
  for (int k = 0; k < 5000; ++k) text += "\xc3\xa9";  // é
  const std::string message = message_of(R"({"segments": [{"start": 0, "end": 1, "gamma": ")" + text +
                                         R"("}]})");
  EXPECT_LT(message.size(), 200u) << message;
  const std::string tail = message.substr(message.rfind("got \"") + 5);
  ASSERT_GE(tail.size(), 3u);
  EXPECT_EQ(tail.substr(tail.size() - 3), "...");
  EXPECT_EQ(tail.size() % 2, 1u) << "cut inside a two-byte character";  // pairs of bytes, then "..."
}

TEST(TimelineHostile, TextEntryPointIsTheFileParser) {
  const ft::Timeline t =
      ft::parse_timeline_text(R"({"fps": 24, "segments": [{"start_frame": 24, "end_frame": 48, "text": "bows"}]})", "",
                              "talk.json");
  ASSERT_EQ(t.segments.size(), 1u);
  EXPECT_DOUBLE_EQ(t.segments[0].start, 1.0);
  EXPECT_EQ(t.source, "talk.json");
  ft_test::expect_error([] { ft::parse_timeline_text("{\"fps\": 30, ", "", "talk.json"); }, "talk.json: not valid JSON");
  ft_test::expect_error([] { ft::parse_timeline_text("", "", "talk.json"); }, "talk.json: not valid JSON");
  ft_test::expect_error([] { ft::parse_timeline_text(R"({"fps": 30, "fps": 24, "segments": []})", "", "talk.json"); },
                        "talk.json: the key 'fps' is given twice");
}

}  // namespace
