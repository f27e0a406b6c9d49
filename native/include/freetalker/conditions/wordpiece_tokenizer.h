// BERT's uncased WordPiece tokenizer, the front half of a pretrained sentence encoder such as
// all-MiniLM-L6-v2 (engine/sentence_encoder.h). Torch-free.
//
//   auto tok = ft::WordPieceTokenizer::load("assets/text_encoders/all-MiniLM-L6-v2/vocab.txt");
//   ft::WordPieceEncoding e = tok.encode("Greets the audience!", 256);
//   // e.pieces: [CLS] greet ##s the audience ! [SEP]     e.ids: 101 … 102
//
// The text is normalised as the model was trained (Hugging Face's BertNormalizer with lowercase = true):
// control characters, U+0000 and U+FFFD removed, every Unicode space (tab, newline, no-break space…)
// becomes ' ', each CJK ideograph gets spaces around it, accents are stripped (canonical decomposition,
// then non-spacing marks dropped: "Café" → "cafe") and letters lower-cased. Words are split at spaces and
// around every punctuation character (ASCII punctuation and Unicode category P*); each word becomes the
// longest vocabulary pieces from its start ("##" marks a continuation), or [UNK] when it cannot be
// spelled with the vocabulary or is longer than 100 characters. Invalid UTF-8 bytes read as U+FFFD, so
// they vanish; nothing throws after load().
#pragma once

#include <string>
#include <unordered_map>
#include <vector>

namespace ft {

struct WordPieceEncoding {
  std::vector<int> ids;             // [CLS] pieces [SEP]
  std::vector<std::string> pieces;  // the same, as text
  bool truncated = false;           // pieces beyond max_tokens were dropped
};

// The normalisation above, as UTF-8.
std::string bert_normalize(const std::string& utf8);
// Words of a normalised text: split at spaces, each punctuation character a word of its own.
std::vector<std::string> bert_words(const std::string& normalized);

class WordPieceTokenizer {
 public:
  // vocab.txt: one token per line, id = line number from 0. Throws ft::Error naming the file when it is
  // missing, or lacks [CLS], [SEP] or [UNK].
  static WordPieceTokenizer load(const std::string& vocab_path);
  // The same from tokens in id order (`label` names the vocabulary in errors).
  static WordPieceTokenizer from_tokens(std::vector<std::string> tokens, const std::string& label);

  // At most max_tokens ids, [CLS] and [SEP] included (max_tokens ≥ 2).
  WordPieceEncoding encode(const std::string& text, int max_tokens) const;
  // The pieces of one normalised word, without [CLS]/[SEP].
  std::vector<int> word_pieces(const std::string& word) const;

  int size() const { return static_cast<int>(tokens_.size()); }
  const std::string& token(int id) const { return tokens_.at(static_cast<std::size_t>(id)); }
  int cls_id() const { return cls_; }
  int sep_id() const { return sep_; }
  int unk_id() const { return unk_; }
  int pad_id() const { return pad_; }  // [PAD] when present, else 0

 private:
  std::vector<std::string> tokens_;
  std::unordered_map<std::string, int> ids_;
  int cls_ = -1, sep_ = -1, unk_ = -1, pad_ = 0;
};

}  // namespace ft
