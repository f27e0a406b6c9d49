#include <gtest/gtest.h>
#include <zlib.h>

#include <chrono>
#include <climits>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "freetalker/conditions/clip_tokenizer.h"
#include "test_support.h"

namespace {

using Ids = std::vector<int>;
using Ids64 = std::vector<std::int64_t>;

// Ranks 0..13, so merge r has id 512 + r: th, the</w>, an, and</w>, wa, wav, wave</w>, ha, han, hand,
// hands</w>, in, ing</w>, aa. "a n" outranks "h a", so "hands" stops at h|an|d|s</w> (CLIP merges by rank,
// not left to right), and "a a" exercises overlapping pairs.
const char* kMerges =
    "#version: 0.2 (test)\n"
    "t h\nth e</w>\na n\nan d</w>\nw a\nwa v\nwav e</w>\nh a\nha n\nhan d\nhand s</w>\ni n\nin g</w>\na a\n";
constexpr int kMergeCount = 14;

std::string write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
  return p.string();
}

std::string write_gzip(const std::filesystem::path& p, const std::string& text) {
  gzFile f = gzopen(p.string().c_str(), "wb");
  EXPECT_NE(f, nullptr);
  EXPECT_EQ(gzwrite(f, text.data(), static_cast<unsigned>(text.size())), static_cast<int>(text.size()));
  gzclose(f);
  return p.string();
}

ft::ClipTokenizer small_tokenizer() {
  return ft::ClipTokenizer::load(write_gzip(ft_test::scratch_dir() / "bpe_test.txt.gz", kMerges));
}

// The byte symbol ids: printable bytes come first in bytes_to_unicode order.
int byte_id(const ft::ClipTokenizer& t, unsigned char b, bool end_of_word) {
  std::string s;
  const std::uint32_t cp = ft::clip_byte_to_unicode(b);
  if (cp < 0x80) s.push_back(static_cast<char>(cp));
  else s = {static_cast<char>(0xC0 | (cp >> 6)), static_cast<char>(0x80 | (cp & 0x3F))};
  return t.symbol_id(end_of_word ? s + "</w>" : s);
}

TEST(ClipTokenizerVocab, BytesToUnicode) {
  EXPECT_EQ(ft::clip_byte_to_unicode(' '), 0x120u);  // 'Ġ'
  EXPECT_EQ(ft::clip_byte_to_unicode(0), 0x100u);
  EXPECT_EQ(ft::clip_byte_to_unicode('\n'), 0x10Au);
  EXPECT_EQ(ft::clip_byte_to_unicode('!'), static_cast<std::uint32_t>('!'));
  EXPECT_EQ(ft::clip_byte_to_unicode('a'), static_cast<std::uint32_t>('a'));
  EXPECT_EQ(ft::clip_byte_to_unicode(0x7F), 0x121u);
  EXPECT_EQ(ft::clip_byte_to_unicode(0xA0), 0x142u);
  EXPECT_EQ(ft::clip_byte_to_unicode(0xA1), 0xA1u);
  EXPECT_EQ(ft::clip_byte_to_unicode(0xAD), 0x143u);
  EXPECT_EQ(ft::clip_byte_to_unicode(0xFF), 0xFFu);
  std::map<std::uint32_t, int> seen;
  for (int b = 0; b < 256; ++b) ++seen[ft::clip_byte_to_unicode(static_cast<std::uint8_t>(b))];
  EXPECT_EQ(seen.size(), 256u);  // a bijection onto 256 code points
  EXPECT_EQ(seen.rbegin()->first, 0x143u);
}

TEST(ClipTokenizerVocab, LayoutAndSpecialIds) {
  const auto t = small_tokenizer();
  EXPECT_EQ(t.vocab_size(), 512 + kMergeCount + 2);
  EXPECT_EQ(t.sot(), 512 + kMergeCount);
  EXPECT_EQ(t.eot(), 512 + kMergeCount + 1);
  EXPECT_EQ(t.symbol(t.sot()), "<|startoftext|>");
  EXPECT_EQ(t.symbol(t.eot()), "<|endoftext|>");
  EXPECT_EQ(t.symbol(0), "!");
  EXPECT_EQ(t.symbol(256), "!</w>");
  EXPECT_EQ(t.symbol('a' - '!'), "a");
  EXPECT_EQ(t.symbol(188), "\xC4\x80");  // byte 0 follows the 188 printable bytes
  EXPECT_EQ(t.symbol_id("\xC4\xA0"), 188 + 32);  // 'Ġ'
  EXPECT_EQ(t.symbol(512), "th");
  EXPECT_EQ(t.symbol(513), "the</w>");
  EXPECT_EQ(t.symbol_id("the</w>"), 513);
  EXPECT_EQ(t.symbol_id("nope"), -1);
  ft_test::expect_error([&] { t.symbol(t.vocab_size()); }, "bpe_test.txt.gz");
  ft_test::expect_error([&] { t.symbol(-1); }, "outside the vocabulary");
}

TEST(ClipTokenizerLoad, PlainTextGivesTheSameVocabulary) {
  const auto dir = ft_test::scratch_dir();
  const auto plain = ft::ClipTokenizer::load(write_text(dir / "bpe.txt", kMerges));
  const auto packed = ft::ClipTokenizer::load(write_gzip(dir / "bpe.txt.gz", kMerges));
  ASSERT_EQ(plain.vocab_size(), packed.vocab_size());
  for (int i = 0; i < plain.vocab_size(); ++i) EXPECT_EQ(plain.symbol(i), packed.symbol(i));
  // No final newline, CRLF line ends and tabs all parse (Python's str.split).
  const auto crlf = ft::ClipTokenizer::load(write_text(dir / "crlf.txt", "#v\r\nt h\r\nth\te</w>"));
  EXPECT_EQ(crlf.vocab_size(), 512 + 2 + 2);
  EXPECT_EQ(crlf.encode("the"), Ids{513});
}

TEST(ClipTokenizerLoad, ErrorsNameTheFile) {
  const auto dir = ft_test::scratch_dir();
  ft_test::expect_error([&] { ft::ClipTokenizer::load((dir / "missing.txt.gz").string()); }, "missing.txt.gz");
  ft_test::expect_error([&] { ft::ClipTokenizer::load(dir.string()); }, "not a file");
  const auto header_only = write_gzip(dir / "header.txt.gz", "#version: 0.2\n");
  ft_test::expect_error([&] { ft::ClipTokenizer::load(header_only); }, "header.txt.gz: no merges");
  const auto empty = write_text(dir / "empty.txt", "");
  ft_test::expect_error([&] { ft::ClipTokenizer::load(empty); }, "empty.txt: empty file");
  const auto bad = write_gzip(dir / "bad.txt.gz", "#version\nt h\nthe\n");
  ft_test::expect_error([&] { ft::ClipTokenizer::load(bad); }, "bad.txt.gz: line 3: expected two");
  const auto three = write_text(dir / "three.txt", "#version\nt h\na b c\n");
  ft_test::expect_error([&] { ft::ClipTokenizer::load(three); }, "line 3");
  const auto blank = write_text(dir / "blank.txt", "#version\nt h\n\na n\n");
  ft_test::expect_error([&] { ft::ClipTokenizer::load(blank); }, "line 3");
  // gzip magic, then garbage: zlib reports the broken stream.
  std::string garbled = "\x1f\x8b\x08\x00\x00\x00\x00\x00\x00\x03";
  for (int i = 0; i < 200; ++i) garbled.push_back(static_cast<char>((i * 37 + 11) & 0xFF));
  const auto broken = write_text(dir / "broken.txt.gz", garbled);
  ft_test::expect_error([&] { ft::ClipTokenizer::load(broken); }, "broken.txt.gz");
  std::string binary;
  for (int i = 0; i < 4096; ++i) binary.push_back(static_cast<char>((i * 131 + 7) & 0xFF));
  const auto junk = write_text(dir / "junk.bin", binary);
  ft_test::expect_error([&] { ft::ClipTokenizer::load(junk); }, "junk.bin");
  // A cut download must fail, not load as a shorter vocabulary.
  std::string many = "#version\n";
  for (int i = 0; i < 20000; ++i) many += std::to_string(i) + " " + std::to_string(i * 7) + "</w>\n";
  write_gzip(dir / "whole.txt.gz", many);
  std::ifstream in(dir / "whole.txt.gz", std::ios::binary);
  const std::string packed((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto cut = write_text(dir / "cut.txt.gz", packed.substr(0, packed.size() / 2));
  ft_test::expect_error([&] { ft::ClipTokenizer::load(cut); }, "cut.txt.gz: broken or truncated gzip");
}

TEST(ClipTokenizerLoad, StopsAtClipsMergeCount) {
  std::string text = "#version: 0.2\n";
  for (int i = 0; i < ft::kClipMaxMerges; ++i) text += i % 2 ? "a b\n" : "c d</w>\n";
  text += "this line is past the cap and never parsed\n";
  const auto t = ft::ClipTokenizer::load(write_gzip(ft_test::scratch_dir() / "full.txt.gz", text));
  EXPECT_EQ(t.vocab_size(), 49408);
  EXPECT_EQ(t.sot(), 49406);
  EXPECT_EQ(t.eot(), 49407);
}

TEST(ClipTokenizerEncode, MergesByRank) {
  const auto t = small_tokenizer();
  EXPECT_EQ(t.encode("the"), Ids{513});
  EXPECT_EQ(t.encode("and"), Ids{515});
  EXPECT_EQ(t.encode("wave"), Ids{518});
  EXPECT_EQ(t.encode("waving"), (Ids{517, 524}));
  EXPECT_EQ(t.encode("hands"), (Ids{byte_id(t, 'h', false), 514, byte_id(t, 'd', false), byte_id(t, 's', true)}));
  EXPECT_EQ(t.encode("banana"), (Ids{byte_id(t, 'b', false), 514, 514, byte_id(t, 'a', true)}));
  // Overlapping "a a": merged left to right, never twice in one round.
  EXPECT_EQ(t.encode("aaaa"), (Ids{525, byte_id(t, 'a', false), byte_id(t, 'a', true)}));
  EXPECT_EQ(t.encode("aaaaa"), (Ids{525, 525, byte_id(t, 'a', true)}));
  // No merge applies: byte symbols, "</w>" on the last one only.
  EXPECT_EQ(t.encode("xyz"), (Ids{byte_id(t, 'x', false), byte_id(t, 'y', false), byte_id(t, 'z', true)}));
  EXPECT_EQ(t.encode("q"), Ids{byte_id(t, 'q', true)});
  EXPECT_EQ(t.encode("the the"), (Ids{513, 513}));  // second one from the cache
  EXPECT_TRUE(t.encode("").empty());
  EXPECT_TRUE(t.encode(" \t\n ").empty());
}

TEST(ClipTokenizerEncode, SplitsLikeClip) {
  const auto t = small_tokenizer();
  const int comma = byte_id(t, ',', true), bang = byte_id(t, '!', false), bang_end = byte_id(t, '!', true);
  EXPECT_EQ(t.encode("the, and!!"), (Ids{513, comma, 515, bang, bang_end}));
  // Contractions are their own pre-tokens; a digit is always alone.
  const Ids s = {byte_id(t, '\'', false), byte_id(t, 's', true)};
  Ids expected = {513};
  expected.insert(expected.end(), s.begin(), s.end());
  EXPECT_EQ(t.encode("the's"), expected);
  EXPECT_EQ(t.encode("THE'S"), expected);             // lower-cased first
  EXPECT_EQ(t.encode("the\xE2\x80\x99s"), expected);  // ’ made straight, as ftfy does
  EXPECT_EQ(t.encode("12"), (Ids{byte_id(t, '1', true), byte_id(t, '2', true)}));
  EXPECT_EQ(t.encode("The  AND\tWave"), (Ids{513, 515, 518}));
  EXPECT_EQ(t.encode("<|endoftext|>"), Ids{t.eot()});
  EXPECT_EQ(t.encode("the<|startoftext|>"), (Ids{513, t.sot()}));
}

TEST(ClipTokenizerClean, HtmlWhitespaceCase) {
  EXPECT_EQ(ft::clip_clean_text("  Tom &amp; Jerry\t\n"), "tom & jerry");
  EXPECT_EQ(ft::clip_clean_text("&amp;lt;b&amp;gt;"), "<b>");  // unescaped twice, as CLIP does
  EXPECT_EQ(ft::clip_clean_text("&amp;amp;lt;"), "&lt;");
  EXPECT_EQ(ft::clip_clean_text("it&#39;s &quot;ok&quot;"), "it's \"ok\"");
  EXPECT_EQ(ft::clip_clean_text("&#65;&#x42;&#X43;&#68"), "abcd");
  EXPECT_EQ(ft::clip_clean_text("&#128;&#0;&#1;|"), "\xE2\x82\xAC\xEF\xBF\xBD|");  // €, U+FFFD, dropped
  EXPECT_EQ(ft::clip_clean_text("&#99999999999999;"), "\xEF\xBF\xBD");
  EXPECT_EQ(ft::clip_clean_text("&foo; &# &#x; &amp"), "&foo; &# &#x; &amp");
  EXPECT_EQ(ft::clip_clean_text("a&nbsp;b\xE3\x80\x80" "c\xC2\xA0 d"), "a b c d");
  // ÉTÉ ΣΑ → été σα (Python would also give σα; only a word-final Σ differs: Python writes ς, we write σ)
  EXPECT_EQ(ft::clip_clean_text("\xC3\x89T\xC3\x89 \xCE\xA3\xCE\x91"), "\xC3\xA9t\xC3\xA9 \xCF\x83\xCE\xB1");
  EXPECT_EQ(ft::clip_clean_text("\xE1\xBA\x9E\xC8\xBA"), "\xC3\x9F\xE2\xB1\xA5");  // ẞȺ → ßⱥ, lengths change
  EXPECT_EQ(ft::clip_clean_text("\xE2\x80\x9Chi\xE2\x80\x9D"), "\"hi\"");
  EXPECT_EQ(ft::clip_clean_text("a\xC2\x85" "b"), "a\xE2\x80\xA6" "b");  // C1 NEL read as cp1252 "…"
}

TEST(ClipTokenizerClean, ControlCharactersAndInvalidUtf8) {
  const auto t = small_tokenizer();
  EXPECT_EQ(ft::clip_clean_text("wave\x07hands\x1b"), "wavehands");  // ftfy drops control characters
  EXPECT_EQ(ft::clip_clean_text(std::string("a\0b", 3)), "ab");
  EXPECT_EQ(ft::clip_clean_text("a\xFF" "b"), "a\xEF\xBF\xBD" "b");
  EXPECT_EQ(ft::clip_clean_text("x\xC0\xAFy"), "x\xEF\xBF\xBD\xEF\xBF\xBDy");  // overlong: one U+FFFD a byte
  EXPECT_EQ(ft::clip_clean_text("x\xED\xA0\x80"), "x\xEF\xBF\xBD\xEF\xBF\xBD\xEF\xBF\xBD");  // surrogate
  EXPECT_EQ(ft::clip_clean_text("end\xE2\x82"), "end\xEF\xBF\xBD\xEF\xBF\xBD");             // truncated
  const Ids bad = t.encode("the\xFF\xFE" "and\xC3");
  ASSERT_GE(bad.size(), 3u);
  EXPECT_EQ(bad.front(), 513);
  for (int id : bad) EXPECT_LT(id, t.vocab_size());
  EXPECT_EQ(t.decode(t.encode("wave\x01\x02\x03 the")), "wave the ");
}

TEST(ClipTokenizerEncode, EmojiAndCjkFallBackToBytes) {
  const auto t = small_tokenizer();
  const std::string wave = "\xF0\x9F\x91\x8B";  // 👋: not a letter, so its own pre-token
  const Ids e = t.encode("the" + wave + "wave");
  ASSERT_EQ(e.size(), 1u + 4u + 1u);
  EXPECT_EQ(e.front(), 513);
  EXPECT_EQ(e[4], byte_id(t, 0x8B, true));
  EXPECT_EQ(e.back(), 518);
  EXPECT_EQ(t.decode(e), "the " + wave + " wave ");
  const std::string cjk = "\xE8\xB7\xB3\xE8\x88\x9E";  // 跳舞: letters, one pre-token of 6 bytes
  EXPECT_EQ(t.encode(cjk).size(), 6u);
  EXPECT_EQ(t.decode(t.encode(cjk)), cjk + " ");
}

TEST(ClipTokenizerTokenize, PadsTruncatesAndReports) {
  const auto t = small_tokenizer();
  const Ids64 one = t.tokenize("The");
  ASSERT_EQ(one.size(), 77u);
  EXPECT_EQ(one[0], t.sot());
  EXPECT_EQ(one[1], 513);
  EXPECT_EQ(one[2], t.eot());
  for (std::size_t i = 3; i < one.size(); ++i) EXPECT_EQ(one[i], 0);
  const Ids64 empty = t.tokenize("");
  EXPECT_EQ(empty[0], t.sot());
  EXPECT_EQ(empty[1], t.eot());
  EXPECT_EQ(empty[2], 0);
  EXPECT_FALSE(t.tokenize_report("  ").truncated);

  std::string twenty, thirty;
  for (int i = 0; i < 20; ++i) twenty += "the ";
  for (int i = 0; i < 30; ++i) thirty += i < 20 ? "the " : "and ";
  const auto exact = t.tokenize_report(twenty);
  EXPECT_FALSE(exact.truncated);
  EXPECT_EQ(exact.ids[21], t.eot());
  const auto over = t.tokenize_report(thirty);
  EXPECT_TRUE(over.truncated);
  ASSERT_EQ(over.ids.size(), 77u);
  for (int i = 1; i <= 20; ++i) EXPECT_EQ(over.ids[i], 513);
  EXPECT_EQ(over.ids[21], t.eot());  // eot still ends the sequence, as truncate=True does
  EXPECT_EQ(over.ids[22], 0);
  // The paper's own call: context 22.
  const Ids64 paper = t.tokenize(thirty, 20, 22);
  ASSERT_EQ(paper.size(), 22u);
  EXPECT_EQ(paper.back(), t.eot());
  EXPECT_EQ(t.tokenize("the and", 0, 2), (Ids64{t.sot(), t.eot()}));
  ft_test::expect_error([&] { t.tokenize("x", 76, 77); }, "max_tokens = 76");
  ft_test::expect_error([&] { t.tokenize("x", -1); }, "max_tokens");
  ft_test::expect_error([&] { t.tokenize("x", 0, 1); }, "context_length = 1");
}

TEST(ClipTokenizerDecode, RoundTripsAsciiText) {
  const auto t = small_tokenizer();
  EXPECT_EQ(t.decode(t.encode("The quick brown fox waves both hands")), "the quick brown fox waves both hands ");
  EXPECT_EQ(t.decode(t.encode("hello, world!")), "hello , world ! ");
  EXPECT_EQ(t.decode({t.sot(), 513, t.eot()}), "<|startoftext|>the <|endoftext|>");
  EXPECT_EQ(t.decode({byte_id(t, 0xC3, false)}), "\xEF\xBF\xBD");  // half a character
  EXPECT_EQ(t.decode({}), "");
  ft_test::expect_error([&] { t.decode({1, 99999}); }, "99999");
}

// CLIP's own loop on strings: merge all occurrences of the lowest-ranked pair, repeat.
using Ranks = std::map<std::pair<std::string, std::string>, int>;

std::vector<std::string> naive_bpe(const std::string& word, const Ranks& ranks) {
  std::vector<std::string> w;
  for (char c : word) w.emplace_back(1, c);
  w.back() += "</w>";
  while (w.size() > 1) {
    int best = INT_MAX;
    std::pair<std::string, std::string> pair;
    for (std::size_t i = 0; i + 1 < w.size(); ++i)
      if (const auto it = ranks.find({w[i], w[i + 1]}); it != ranks.end() && it->second < best)
        best = it->second, pair = it->first;
    if (best == INT_MAX) break;
    std::vector<std::string> merged;
    for (std::size_t i = 0; i < w.size();)
      if (i + 1 < w.size() && w[i] == pair.first && w[i + 1] == pair.second) merged.push_back(w[i] + w[i + 1]), i += 2;
      else merged.push_back(w[i++]);
    w = merged;
  }
  return w;
}

TEST(ClipTokenizerBpe, HeapMatchesClipsLoopOnRandomMerges) {
  std::mt19937 rng(7);
  auto piece = [&](std::size_t max_len) {
    std::string s(1 + rng() % max_len, 'a');
    for (auto& c : s) c = "abc"[rng() % 3];
    return s;
  };
  for (int file = 0; file < 20; ++file) {
    std::string text = "#version: random\n";
    Ranks ranks;
    for (int r = 0; r < 60; ++r) {
      const std::string a = piece(3), b = piece(3) + (rng() % 3 == 0 ? "</w>" : "");
      text += a + " " + b + "\n";
      ranks[{a, b}] = r;  // a repeated pair keeps its last rank, as CLIP's dict does
    }
    const auto t = ft::ClipTokenizer::load(write_text(ft_test::scratch_dir() / "random.txt", text));
    for (int k = 0; k < 200; ++k) {
      const std::string word = piece(40);
      std::vector<std::string> got;
      for (int id : t.encode(word)) got.push_back(t.symbol(id));
      ASSERT_EQ(got, naive_bpe(word, ranks)) << "file " << file << " word " << word;
    }
  }
}

TEST(ClipTokenizerRobust, HugePromptsAndRandomBytes) {
  const auto t = small_tokenizer();
  std::string huge;
  while (huge.size() < (1u << 20)) huge += "The person waves both HANDS, then walks 3 steps! \xF0\x9F\x98\x80 ";
  const auto start = std::chrono::steady_clock::now();
  const auto r = t.tokenize_report(huge);
  EXPECT_TRUE(r.truncated);
  EXPECT_EQ(r.ids[1], 513);
  EXPECT_EQ(r.ids[21], t.eot());
  const Ids all = t.encode(huge);  // only the first kClipMaxInputBytes are read
  EXPECT_GT(all.size(), 1000u);
  EXPECT_LT(all.size(), ft::kClipMaxInputBytes);
  const std::string one_word(1u << 20, 'a');  // one 64 KiB pre-token of overlapping "a a" merges
  const Ids a = t.encode(one_word);
  EXPECT_EQ(a.size(), ft::kClipMaxInputBytes / 2 + 1);  // aa × 32767, then a, a</w>
  EXPECT_EQ(t.encode(std::string(1u << 20, '\xFF')).size(), 3 * ft::kClipMaxInputBytes);  // U+FFFD: 3 bytes each
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 60.0);

  std::mt19937 rng(99);
  for (int iter = 0; iter < 500; ++iter) {
    std::string s(rng() % 200, '\0');
    for (auto& c : s) c = rng() % 3 ? static_cast<char>(rng() & 0xFF) : "th an&#;<|>'"[rng() % 12];
    const std::string clean = ft::clip_clean_text(s);
    EXPECT_EQ(clean.find("  "), std::string::npos);
    EXPECT_TRUE(clean.empty() || (clean.front() != ' ' && clean.back() != ' '));
    for (int id : t.encode(s)) ASSERT_TRUE(id >= 0 && id < t.vocab_size());
    EXPECT_EQ(t.tokenize(s).size(), 77u);
  }
}

TEST(ClipTokenizerRobust, ThreadsShareOneTokenizer) {
  const auto t = small_tokenizer();
  std::vector<std::string> texts;
  for (int i = 0; i < 300; ++i) texts.push_back("the wave" + std::to_string(i) + " hands x" + std::string(i % 70, 'a'));
  std::vector<Ids> want;
  for (const auto& s : texts) want.push_back(t.encode(s));
  std::vector<std::thread> threads;
  std::vector<int> wrong(4, 0);
  for (int k = 0; k < 4; ++k)
    threads.emplace_back([&, k] {
      const auto copy = t;  // copies share the cache, so this also races on it
      for (int rep = 0; rep < 5; ++rep)
        for (std::size_t i = 0; i < texts.size(); ++i) wrong[k] += copy.encode(texts[i]) != want[i];
    });
  for (auto& th : threads) th.join();
  EXPECT_EQ(wrong, std::vector<int>(4, 0));
}

// The real vocabulary is not shipped (licence and size); point FREETALKER_CLIP_VOCAB at it, or place it in
// shared/models/clip/, to check the ids OpenAI's tokenizer gives.
TEST(ClipTokenizerReal, PhotoOfACat) {
  std::string path;
  if (const char* env = std::getenv("FREETALKER_CLIP_VOCAB")) path = env;
  if (path.empty()) path = ft_test::shared_path("models/clip/bpe_simple_vocab_16e6.txt.gz");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no bpe_simple_vocab_16e6.txt.gz at " << path;
  const auto t = ft::ClipTokenizer::load(path);
  EXPECT_EQ(t.vocab_size(), 49408);
  EXPECT_EQ(t.sot(), 49406);
  EXPECT_EQ(t.eot(), 49407);
  const Ids64 ids = t.tokenize("a photo of a cat");
  EXPECT_EQ(Ids64(ids.begin(), ids.begin() + 7), (Ids64{49406, 320, 1125, 539, 320, 2368, 49407}));
  EXPECT_EQ(ids[7], 0);
  EXPECT_EQ(t.decode(t.encode("A photo of a cat.")), "a photo of a cat . ");
}

}  // namespace
