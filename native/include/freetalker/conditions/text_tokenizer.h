// The torch-free front half of the `builtin` text encoder (DESIGN §6 "Text"): normaliser, tokeniser
// with light English stemming, and a vocabulary learned from training captions plus hashed buckets
// so unseen words still get a stable id.
//
//   auto vocab = ft::TextVocabulary::build({"A person walks forward.", "Someone waves both hands"});
//   std::vector<int> ids = vocab.encode("The person is WALKING!");   // ≤ kMaxTextTokens ids, no padding
//   vocab.unknown_words("a man moonwalks");     // {"man", "moonwalks"}: shown to the user as unseen
//   nlohmann::json state = vocab.to_json();      // stored in the model file with the encoder weights
//   auto same = ft::TextVocabulary::from_json(state);
//   vocab.encode("");                            // {} — the null condition ∅
//
// Id layout: 0 = padding, [1, 1 + words) = learned words, [1 + words, size()) = hash buckets.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

namespace ft {

// Longer prompts are truncated rather than rejected: a user pasting a paragraph should still get motion.
constexpr int kMaxTextTokens = 64;
// A word longer than this is cut (at a UTF-8 character boundary) so one giant "word" cannot bloat the
// vocabulary or the hash input.
constexpr int kMaxWordBytes = 48;

// Lower-cases ASCII letters only (Unicode case folding needs tables we do not ship; non-ASCII letters are
// kept as their UTF-8 bytes). Digits are kept. ASCII punctuation, control characters, invalid UTF-8,
// C1 controls and the common Unicode punctuation/space blocks become spaces; apostrophes (' and U+2019)
// are dropped so "person's" stays one word. Whitespace is collapsed and trimmed. Never throws.
std::string normalize_text(const std::string& utf8);

// Light English suffix stemmer for one normalised word: -s/-es/-ies, -ing, -ed, doubled consonants and a
// final silent e, so walks/walking/walked → "walk", waves/waving/waved → "wav", stops/stopping/stopped →
// "stop". Words of ≤ 3 bytes and words that are not plain ASCII letters are returned unchanged.
std::string stem_word(const std::string& word);

// normalize_text, split on spaces, stem; at most kMaxTextTokens tokens.
std::vector<std::string> tokenize(const std::string& text);

// 32-bit FNV-1a: stable across platforms and runs, so bucket ids stored in a model file stay valid.
std::uint32_t fnv1a_32(const std::string& bytes);

class TextVocabulary {
 public:
  TextVocabulary() = default;  // no words, 1024 buckets: every token hashes
  // Validates: hash_buckets ≥ 1; words unique, non-empty, already normalised single words.
  TextVocabulary(std::vector<std::string> words, int hash_buckets);

  // Stems seen in ≥ min_count captions' tokens (counted per occurrence), sorted by descending count then
  // alphabetically so the same captions always give the same ids.
  static TextVocabulary build(const std::vector<std::string>& captions, int min_count = 1, int hash_buckets = 1024);

  const std::vector<std::string>& words() const { return words_; }
  int hash_buckets() const { return hash_buckets_; }
  int size() const;                              // number of ids, padding included
  bool contains(const std::string& token) const { return index_.count(token) != 0; }
  int id(const std::string& token) const;        // token = a stem as tokenize gives it
  std::vector<int> encode(const std::string& prompt) const;
  // The prompt's words as typed (after normalisation) whose stem is not learned; unique, in order.
  std::vector<std::string> unknown_words(const std::string& prompt) const;

  // {"words": [...], "hash_buckets": n}; from_json rejects other keys and bad values with ft::Error.
  nlohmann::json to_json() const;
  static TextVocabulary from_json(const nlohmann::json& j);

 private:
  std::vector<std::string> words_;
  int hash_buckets_ = 1024;
  std::unordered_map<std::string, int> index_;  // word → position in words_
};

}  // namespace ft
