#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "freetalker/base/error.h"
#include "freetalker/conditions/text_tokenizer.h"

namespace {

using Tokens = std::vector<std::string>;

void expect_same_stem(const Tokens& group) {
  const std::string first = ft::stem_word(group.front());
  for (const auto& w : group) EXPECT_EQ(ft::stem_word(w), first) << w << " vs " << group.front();
}

template <class F>
void expect_error_mentioning(F&& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "expected ft::Error mentioning " << needle;
  } catch (const ft::Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(TextTokenizerStem, VerbFormsShareOneToken) {
  EXPECT_EQ(ft::stem_word("walks"), "walk");
  EXPECT_EQ(ft::stem_word("walking"), "walk");
  EXPECT_EQ(ft::stem_word("walked"), "walk");
  EXPECT_EQ(ft::stem_word("walk"), "walk");
  expect_same_stem({"waves", "waving", "waved", "wave"});
  expect_same_stem({"stops", "stopping", "stopped", "stop"});
  EXPECT_EQ(ft::stem_word("stopping"), "stop");
  expect_same_stem({"runs", "running", "run"});
  expect_same_stem({"dances", "dancing", "danced", "dance"});
  expect_same_stem({"carries", "carried", "carry"});
  expect_same_stem({"jumps", "jumping", "jumped"});
  expect_same_stem({"raises", "raising", "raised", "raise"});
  expect_same_stem({"falls", "falling", "fall"});
}

TEST(TextTokenizerStem, ShortAndProtectedWordsUnchanged) {
  for (const char* w : {"is", "this", "bus", "his", "was", "a", "the", "ran", "sing", "bring", "thing", "dress",
                        "need", "free", "see"})
    EXPECT_EQ(ft::stem_word(w), w);
  EXPECT_EQ(ft::stem_word("added"), "add");  // undoubling would leave a 2-letter root
  EXPECT_EQ(ft::stem_word("caf\xC3\xA9s"), "caf\xC3\xA9s");  // not plain ASCII: left alone
  EXPECT_EQ(ft::stem_word("2000s"), "2000s");
}

TEST(TextTokenizerNormalize, CasePunctuationAndSpaces) {
  EXPECT_EQ(ft::normalize_text("  A Person   WALKS, forward!!  "), "a person walks forward");
  EXPECT_EQ(ft::normalize_text("step-by-step"), "step by step");
  EXPECT_EQ(ft::normalize_text("turns 90 degrees (left)"), "turns 90 degrees left");
  EXPECT_EQ(ft::normalize_text("the person's arm"), "the persons arm");
  EXPECT_EQ(ft::normalize_text("don\xE2\x80\x99t"), "dont");  // U+2019 right quote
  EXPECT_EQ(ft::normalize_text(""), "");
  EXPECT_EQ(ft::normalize_text(" \t\n ...!? "), "");
}

TEST(TextTokenizerNormalize, ControlCharactersAndInvalidUtf8) {
  EXPECT_EQ(ft::normalize_text("wave\tboth\r\nhands\x07"), "wave both hands");
  EXPECT_EQ(ft::normalize_text(std::string("walk\0fast", 9)), "walk fast");
  EXPECT_EQ(ft::normalize_text("a\xFF" "b"), "a b");            // invalid byte
  EXPECT_EQ(ft::normalize_text("a\xC3"), "a");                  // truncated sequence
  EXPECT_EQ(ft::normalize_text("x\xC0\xAFy"), "x y");           // overlong '/'
  EXPECT_EQ(ft::normalize_text("x\xED\xA0\x80y"), "x y");       // UTF-16 surrogate
  EXPECT_EQ(ft::normalize_text("x\xC2\x85y"), "x y");           // C1 NEL
}

TEST(TextTokenizerNormalize, UnicodeLettersKeptUnicodePunctuationSplits) {
  // Only ASCII is lower-cased; É stays as its bytes.
  EXPECT_EQ(ft::normalize_text("Caf\xC3\xA9 \xC3\x89t\xC3\xA9"), "caf\xC3\xA9 \xC3\x89t\xC3\xA9");
  EXPECT_EQ(ft::normalize_text("\xE8\xB7\xB3\xE8\x88\x9E\xE3\x80\x82"), "\xE8\xB7\xB3\xE8\x88\x9E");  // 跳舞。
  EXPECT_EQ(ft::normalize_text("left\xE2\x80\x94right"), "left right");                          // em dash
  EXPECT_EQ(ft::normalize_text("\xE2\x80\x9Chi\xE2\x80\x9D\xC2\xA0there"), "hi there");          // “hi”␣there
  EXPECT_EQ(ft::normalize_text("\xEF\xBB\xBFhello"), "hello");                                   // BOM
  EXPECT_EQ(ft::normalize_text("ok \xF0\x9F\x98\x80"), "ok \xF0\x9F\x98\x80");                   // emoji kept
}

TEST(TextTokenizer, SplitsStemsAndCaps) {
  EXPECT_EQ(ft::tokenize("A person is Walking, then STOPS."), (Tokens{"a", "person", "is", "walk", "then", "stop"}));
  EXPECT_TRUE(ft::tokenize("").empty());
  EXPECT_TRUE(ft::tokenize(" ,;: ").empty());
  std::string many;
  for (int i = 0; i < 200; ++i) many += "word" + std::to_string(i) + " ";
  const Tokens t = ft::tokenize(many);
  ASSERT_EQ(t.size(), static_cast<size_t>(ft::kMaxTextTokens));
  EXPECT_EQ(t.back(), "word" + std::to_string(ft::kMaxTextTokens - 1));
}

TEST(TextTokenizer, LongWordIsCutAtCharacterBoundary) {
  std::string word;
  for (int i = 0; i < 40; ++i) word += "\xC3\xA9";  // 80 bytes of é
  const Tokens t = ft::tokenize(word);
  ASSERT_EQ(t.size(), 1u);
  EXPECT_LE(t[0].size(), static_cast<size_t>(ft::kMaxWordBytes));
  EXPECT_EQ(t[0].size() % 2, 0u);
  EXPECT_EQ(ft::normalize_text(t[0]), t[0]);  // still valid UTF-8
}

TEST(TextTokenizer, MegabytePromptIsTruncated) {
  std::string huge;
  while (huge.size() < (1u << 20)) huge += "Walking forward, waving HANDS! ";
  const Tokens t = ft::tokenize(huge);
  EXPECT_EQ(t.size(), static_cast<size_t>(ft::kMaxTextTokens));
  EXPECT_EQ(t[0], "walk");
  std::string one_word(1u << 20, 'z');
  const Tokens z = ft::tokenize(one_word);
  ASSERT_EQ(z.size(), 1u);
  EXPECT_EQ(z[0].size(), static_cast<size_t>(ft::kMaxWordBytes));
  const auto vocab = ft::TextVocabulary::build({"a person walks"});
  EXPECT_EQ(vocab.encode(huge).size(), static_cast<size_t>(ft::kMaxTextTokens));
}

TEST(TextTokenizerHash, Fnv1aPinned) {
  // Standard FNV-1a test vectors, plus one bucket id: stored models depend on these never changing.
  EXPECT_EQ(ft::fnv1a_32(""), 0x811c9dc5u);
  EXPECT_EQ(ft::fnv1a_32("a"), 0xe40c292cu);
  EXPECT_EQ(ft::fnv1a_32("foobar"), 0xbf9cf968u);
  EXPECT_EQ(ft::fnv1a_32("moonwalk"), 0x8d8face1u);
  const ft::TextVocabulary empty;
  EXPECT_EQ(empty.id("moonwalk"), 1 + 0x8d8face1u % 1024);
  EXPECT_EQ(empty.id("moonwalk"), 226);
}

TEST(TextTokenizerVocabulary, BuildIsDeterministicAndOrdered) {
  const std::vector<std::string> captions = {"A person walks forward.", "The person waves.", "a person is walking"};
  const auto v = ft::TextVocabulary::build(captions);
  // person ×3; a, walk ×2; then alphabetical singletons.
  EXPECT_EQ(v.words(), (Tokens{"person", "a", "walk", "forward", "is", "the", "wav"}));
  const std::vector<std::string> reversed(captions.rbegin(), captions.rend());
  EXPECT_EQ(ft::TextVocabulary::build(reversed).words(), v.words());
  EXPECT_EQ(ft::TextVocabulary::build(captions, 2).words(), (Tokens{"person", "a", "walk"}));
  EXPECT_EQ(v.hash_buckets(), 1024);
  EXPECT_EQ(v.size(), 1 + 7 + 1024);
  EXPECT_THROW(ft::TextVocabulary::build(captions, 0), ft::Error);
  EXPECT_THROW(ft::TextVocabulary::build(captions, 1, 0), ft::Error);
}

TEST(TextTokenizerVocabulary, IdRanges) {
  const auto v = ft::TextVocabulary::build({"a person walks forward"}, 1, 16);
  const int words = static_cast<int>(v.words().size());
  for (const auto& w : v.words()) {
    EXPECT_GE(v.id(w), 1);
    EXPECT_LT(v.id(w), 1 + words);
  }
  EXPECT_EQ(v.id(v.words()[0]), 1);
  for (const char* u : {"moonwalk", "jump", "xyz", "\xE8\xB7\xB3"}) {
    EXPECT_GE(v.id(u), 1 + words);
    EXPECT_LT(v.id(u), v.size());
  }
  EXPECT_EQ(v.size(), 1 + words + 16);
  EXPECT_EQ(v.encode("A person WALKED"), (std::vector<int>{v.id("a"), v.id("person"), v.id("walk")}));
  EXPECT_TRUE(v.encode("").empty());      // ∅
  EXPECT_TRUE(v.encode("?!  ").empty());  // punctuation only is ∅ too
}

TEST(TextTokenizerVocabulary, UnknownWords) {
  const auto v = ft::TextVocabulary::build({"a person walks forward"});
  EXPECT_EQ(v.unknown_words("A person moonwalks forward"), (Tokens{"moonwalks"}));
  EXPECT_EQ(v.unknown_words("person walking"), Tokens{});
  EXPECT_EQ(v.unknown_words("Jumps, jumps and SPINS jumps"), (Tokens{"jumps", "and", "spins"}));
  EXPECT_TRUE(v.unknown_words("").empty());
}

TEST(TextTokenizerVocabulary, JsonRoundTrip) {
  const auto v = ft::TextVocabulary::build({"a person walks forward", "caf\xC3\xA9 dancing"}, 1, 64);
  const nlohmann::json j = v.to_json();
  const auto back = ft::TextVocabulary::from_json(nlohmann::json::parse(j.dump()));
  EXPECT_EQ(back.words(), v.words());
  EXPECT_EQ(back.hash_buckets(), 64);
  for (const char* p : {"a person dances", "moonwalk now", ""}) EXPECT_EQ(back.encode(p), v.encode(p));
}

TEST(TextTokenizerVocabulary, JsonRejectsBadInput) {
  using J = nlohmann::json;
  auto load = [](const J& j) { return [j] { ft::TextVocabulary::from_json(j); }; };
  expect_error_mentioning(load(J::array()), "JSON object");
  expect_error_mentioning(load({{"hash_buckets", 8}}), "'words'");
  expect_error_mentioning(load({{"words", J::array()}}), "'hash_buckets'");
  expect_error_mentioning(load({{"words", J::array()}, {"hash_buckets", 8}, {"extra", 1}}), "'extra'");
  expect_error_mentioning(load({{"words", "walk"}, {"hash_buckets", 8}}), "'words'");
  expect_error_mentioning(load({{"words", {"walk", 3}}, {"hash_buckets", 8}}), "'words'[1]");
  expect_error_mentioning(load({{"words", {"walk", "walk"}}, {"hash_buckets", 8}}), "duplicate");
  expect_error_mentioning(load({{"words", {"two words"}}, {"hash_buckets", 8}}), "'words'[0]");
  expect_error_mentioning(load({{"words", {"Walk"}}, {"hash_buckets", 8}}), "'words'[0]");
  expect_error_mentioning(load({{"words", {""}}, {"hash_buckets", 8}}), "'words'[0]");
  expect_error_mentioning(load({{"words", {"walk"}}, {"hash_buckets", 0}}), "'hash_buckets'");
  expect_error_mentioning(load({{"words", {"walk"}}, {"hash_buckets", 1.5}}), "'hash_buckets'");
  expect_error_mentioning(load({{"words", {"walk"}}, {"hash_buckets", 1LL << 40}}), "'hash_buckets'");
}

TEST(TextTokenizerFuzz, RandomBytesNeverCrash) {
  std::mt19937 rng(1234);
  const auto v = ft::TextVocabulary::build({"a person walks forward", "someone waves"}, 1, 32);
  for (int iter = 0; iter < 2000; ++iter) {
    std::string s(rng() % 300, '\0');
    for (auto& c : s) {
      // Bias toward ASCII letters and spaces so stemming paths are exercised, not only invalid bytes.
      const unsigned r = rng() % 4;
      c = r == 0 ? static_cast<char>('a' + rng() % 26) : r == 1 ? ' ' : static_cast<char>(rng() & 0xFF);
    }
    const std::string norm = ft::normalize_text(s);
    EXPECT_EQ(ft::normalize_text(norm), norm);  // idempotent, so output is clean UTF-8 text
    const Tokens t = ft::tokenize(s);
    EXPECT_LE(t.size(), static_cast<size_t>(ft::kMaxTextTokens));
    const std::vector<int> ids = v.encode(s);
    ASSERT_EQ(ids.size(), t.size());
    for (int id : ids) {
      EXPECT_GE(id, 1);
      EXPECT_LT(id, v.size());
    }
    EXPECT_NO_THROW(nlohmann::json(v.unknown_words(s)).dump());  // reported words are valid UTF-8
  }
}

}  // namespace
