// WordPiece tokenizer: BERT's normalisation, punctuation splitting, greedy longest-match pieces, and the
// ids Hugging Face's tokenizer gives for the golden prompts (tests/golden/make_minilm_golden.py).
#include "freetalker/conditions/wordpiece_tokenizer.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.h"

namespace {

using ft::WordPieceTokenizer;

WordPieceTokenizer tiny_vocabulary() {
  return WordPieceTokenizer::from_tokens({"[PAD]", "[UNK]", "[CLS]", "[SEP]", "un", "##aff", "##able", "a", "!", "##a", "cafe"},
                                         "tiny");
}

std::string minilm_dir() { return std::string(FT_ASSETS_DIR) + "/text_encoders/all-MiniLM-L6-v2"; }

TEST(WordPiece, NormalisationStripsAccentsLowercasesAndSpacesCjk) {
  EXPECT_EQ(ft::bert_normalize("Café NAÏVE"), "cafe naive");
  EXPECT_EQ(ft::bert_normalize("tab\tnew\nline\u00a0nbsp"), "tab new line nbsp");  // every Unicode space → ' '
  EXPECT_EQ(ft::bert_normalize(std::string("a\x01" "b\x7f" "c", 6)), "abc");        // controls vanish
  EXPECT_EQ(ft::bert_normalize("日本"), " 日  本 ");
  EXPECT_EQ(ft::bert_normalize("bad \xff\xfe bytes"), "bad  bytes");                // invalid UTF-8 is dropped
}

TEST(WordPiece, WordsSplitAtSpacesAndAroundEachPunctuationMark) {
  EXPECT_EQ(ft::bert_words("isn't it -- great?!"),
            (std::vector<std::string>{"isn", "'", "t", "it", "-", "-", "great", "?", "!"}));
  EXPECT_EQ(ft::bert_words("«quoted»"), (std::vector<std::string>{"«", "quoted", "»"}));  // Unicode P* too
  EXPECT_TRUE(ft::bert_words("   ").empty());
}

TEST(WordPiece, PiecesAreTheLongestVocabularyMatchesAndUnspellableWordsAreUnknown) {
  const WordPieceTokenizer tok = tiny_vocabulary();
  EXPECT_EQ(tok.word_pieces("unaffable"), (std::vector<int>{4, 5, 6}));
  EXPECT_EQ(tok.word_pieces("unaffablex"), (std::vector<int>{tok.unk_id()}));  // one bad tail → whole word [UNK]
  EXPECT_EQ(tok.word_pieces(std::string(101, 'a')), (std::vector<int>{tok.unk_id()}));  // BERT's 100-character limit
  const ft::WordPieceEncoding e = tok.encode("Café, UNAFFABLE!", 16);
  EXPECT_EQ(e.pieces, (std::vector<std::string>{"[CLS]", "cafe", "[UNK]", "un", "##aff", "##able", "!", "[SEP]"}));
  EXPECT_FALSE(e.truncated);
  EXPECT_EQ(tok.encode("", 16).pieces, (std::vector<std::string>{"[CLS]", "[SEP]"}));
}

TEST(WordPiece, LongTextsAreTruncatedToTheTokenLimitWithSepKept) {
  const ft::WordPieceEncoding e = tiny_vocabulary().encode("a a a a a a a a", 5);
  EXPECT_EQ(e.pieces, (std::vector<std::string>{"[CLS]", "a", "a", "a", "[SEP]"}));
  EXPECT_TRUE(e.truncated);
  ft_test::expect_error([] { tiny_vocabulary().encode("a", 1); }, "max_tokens");
}

TEST(WordPiece, AVocabularyWithoutSpecialTokensIsRefusedByName) {
  ft_test::expect_error([] { WordPieceTokenizer::from_tokens({"[PAD]", "a"}, "broken-vocab"); }, "broken-vocab");
  ft_test::expect_error([] { WordPieceTokenizer::load("/no/such/vocab.txt"); }, "/no/such/vocab.txt");
}

// Token ids equal to Hugging Face's for punctuation, accents, CJK, emoji, odd spaces and a 256-token prompt.
TEST(WordPiece, MiniLmIdsMatchTheReferenceTokenizer) {
  ASSERT_TRUE(std::filesystem::exists(minilm_dir() + "/vocab.txt")) << minilm_dir() << " missing: run ./setup.sh";
  const WordPieceTokenizer tok = WordPieceTokenizer::load(minilm_dir() + "/vocab.txt");
  std::ifstream in(std::string(FT_TEST_DATA_DIR) + "/../golden/minilm_golden.json");
  const nlohmann::json golden = nlohmann::json::parse(in);
  const int max_tokens = golden.at("max_tokens").get<int>();
  ASSERT_GE(golden.at("cases").size(), 10u);
  for (const auto& c : golden.at("cases")) {
    const ft::WordPieceEncoding e = tok.encode(c.at("prompt").get<std::string>(), max_tokens);
    EXPECT_EQ(e.ids, c.at("ids").get<std::vector<int>>()) << c.at("prompt");
    EXPECT_EQ(e.pieces, c.at("tokens").get<std::vector<std::string>>()) << c.at("prompt");
  }
}

}  // namespace
