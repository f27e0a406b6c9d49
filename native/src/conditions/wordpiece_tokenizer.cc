#include "freetalker/conditions/wordpiece_tokenizer.h"

#include <utf8proc.h>

#include <cstdlib>
#include <fstream>
#include <memory>

#include "freetalker/base/error.h"
#include "freetalker/base/file_checks.h"

namespace ft {
namespace {

// BERT's limit: a longer "word" (a URL, a run of letters) is one [UNK] rather than hundreds of pieces.
constexpr int kMaxWordChars = 100;

std::vector<utf8proc_int32_t> code_points(const std::string& utf8) {
  std::vector<utf8proc_int32_t> out;
  out.reserve(utf8.size());
  const auto* bytes = reinterpret_cast<const utf8proc_uint8_t*>(utf8.data());
  utf8proc_ssize_t at = 0, size = static_cast<utf8proc_ssize_t>(utf8.size());
  while (at < size) {
    utf8proc_int32_t c = -1;
    const utf8proc_ssize_t used = utf8proc_iterate(bytes + at, size - at, &c);
    if (used <= 0) {  // an invalid byte: U+FFFD, which normalisation then removes
      out.push_back(0xFFFD);
      ++at;
    } else {
      out.push_back(c);
      at += used;
    }
  }
  return out;
}

void append_utf8(std::string& out, utf8proc_int32_t c) {
  utf8proc_uint8_t buffer[4];
  const utf8proc_ssize_t n = utf8proc_encode_char(c, buffer);
  out.append(reinterpret_cast<const char*>(buffer), static_cast<std::size_t>(n));
}

bool is_other_category(utf8proc_int32_t c) {  // C*: control, format, surrogate, private use, unassigned
  const utf8proc_category_t k = utf8proc_category(c);
  return k == UTF8PROC_CATEGORY_CC || k == UTF8PROC_CATEGORY_CF || k == UTF8PROC_CATEGORY_CS ||
         k == UTF8PROC_CATEGORY_CO || k == UTF8PROC_CATEGORY_CN;
}

bool is_space(utf8proc_int32_t c) {
  if (c == '\t' || c == '\n' || c == '\r' || c == ' ') return true;
  const utf8proc_category_t k = utf8proc_category(c);
  return k == UTF8PROC_CATEGORY_ZS || k == UTF8PROC_CATEGORY_ZL || k == UTF8PROC_CATEGORY_ZP;
}

bool is_punctuation(utf8proc_int32_t c) {
  if ((c >= 33 && c <= 47) || (c >= 58 && c <= 64) || (c >= 91 && c <= 96) || (c >= 123 && c <= 126)) return true;
  const utf8proc_category_t k = utf8proc_category(c);
  return k >= UTF8PROC_CATEGORY_PC && k <= UTF8PROC_CATEGORY_PO;
}

bool is_cjk_ideograph(utf8proc_int32_t c) {  // the CJK Unified Ideographs blocks BERT spaces out
  return (c >= 0x4E00 && c <= 0x9FFF) || (c >= 0x3400 && c <= 0x4DBF) || (c >= 0x20000 && c <= 0x2A6DF) ||
         (c >= 0x2A700 && c <= 0x2B73F) || (c >= 0x2B740 && c <= 0x2B81F) || (c >= 0x2B820 && c <= 0x2CEAF) ||
         (c >= 0xF900 && c <= 0xFAFF) || (c >= 0x2F800 && c <= 0x2FA1F);
}

// Phase 1: remove controls, map spaces to ' ', space out CJK ideographs.
std::string clean_and_space_cjk(const std::string& utf8) {
  std::string out;
  for (const utf8proc_int32_t c : code_points(utf8)) {
    const bool kept_control = c == '\t' || c == '\n' || c == '\r';
    if (c == 0 || c == 0xFFFD || (!kept_control && is_other_category(c))) continue;
    if (is_space(c)) {
      out.push_back(' ');
    } else if (is_cjk_ideograph(c)) {
      out.push_back(' ');
      append_utf8(out, c);
      out.push_back(' ');
    } else {
      append_utf8(out, c);
    }
  }
  return out;
}

// Phase 2: canonical decomposition, non-spacing marks dropped, then lower case.
std::string strip_accents_and_lower(const std::string& utf8) {
  utf8proc_uint8_t* decomposed = nullptr;
  const utf8proc_ssize_t n = utf8proc_map(reinterpret_cast<const utf8proc_uint8_t*>(utf8.data()),
                                          static_cast<utf8proc_ssize_t>(utf8.size()), &decomposed, UTF8PROC_DECOMPOSE);
  if (n < 0) return utf8;  // cannot happen for the valid UTF-8 phase 1 writes; keep the text rather than lose it
  std::unique_ptr<utf8proc_uint8_t, decltype(&std::free)> owner(decomposed, &std::free);
  std::string out;
  for (const utf8proc_int32_t c : code_points(std::string(reinterpret_cast<const char*>(decomposed), std::size_t(n)))) {
    if (utf8proc_category(c) == UTF8PROC_CATEGORY_MN) continue;
    append_utf8(out, utf8proc_tolower(c));
  }
  return out;
}

}  // namespace

std::string bert_normalize(const std::string& utf8) { return strip_accents_and_lower(clean_and_space_cjk(utf8)); }

std::vector<std::string> bert_words(const std::string& normalized) {
  std::vector<std::string> words;
  std::string word;
  auto flush = [&] {
    if (!word.empty()) words.push_back(std::move(word));
    word.clear();
  };
  for (const utf8proc_int32_t c : code_points(normalized)) {
    if (is_space(c)) {
      flush();
    } else if (is_punctuation(c)) {
      flush();
      append_utf8(word, c);
      flush();
    } else {
      append_utf8(word, c);
    }
  }
  flush();
  return words;
}

WordPieceTokenizer WordPieceTokenizer::load(const std::string& vocab_path) {
  std::ifstream in(vocab_path, std::ios::binary);
  if (!in) throw Error(vocab_path + ": cannot open the WordPiece vocabulary (" + os_error_text(errno) + ")");
  std::vector<std::string> tokens;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    tokens.push_back(line);
  }
  return from_tokens(std::move(tokens), vocab_path);
}

WordPieceTokenizer WordPieceTokenizer::from_tokens(std::vector<std::string> tokens, const std::string& label) {
  WordPieceTokenizer t;
  t.tokens_ = std::move(tokens);
  for (std::size_t i = 0; i < t.tokens_.size(); ++i) t.ids_.emplace(t.tokens_[i], static_cast<int>(i));  // first wins
  auto special = [&](const char* name) {
    const auto found = t.ids_.find(name);
    if (found == t.ids_.end()) throw Error(label + ": the WordPiece vocabulary has no " + name + " token");
    return found->second;
  };
  t.cls_ = special("[CLS]");
  t.sep_ = special("[SEP]");
  t.unk_ = special("[UNK]");
  if (const auto pad = t.ids_.find("[PAD]"); pad != t.ids_.end()) t.pad_ = pad->second;
  return t;
}

std::vector<int> WordPieceTokenizer::word_pieces(const std::string& word) const {
  const std::vector<utf8proc_int32_t> chars = code_points(word);
  if (chars.empty()) return {};
  if (static_cast<int>(chars.size()) > kMaxWordChars) return {unk_};
  // Byte offset of each character, so substrings are cut at character boundaries.
  std::vector<std::size_t> offset(chars.size() + 1, 0);
  for (std::size_t i = 0; i < chars.size(); ++i) {
    std::string one;
    append_utf8(one, chars[i]);
    offset[i + 1] = offset[i] + one.size();
  }
  std::vector<int> pieces;
  for (std::size_t start = 0; start < chars.size();) {
    int found = -1;
    std::size_t end = chars.size();
    for (; end > start; --end) {  // longest match first
      const std::string piece = (start > 0 ? "##" : "") + word.substr(offset[start], offset[end] - offset[start]);
      if (const auto id = ids_.find(piece); id != ids_.end()) {
        found = id->second;
        break;
      }
    }
    if (found < 0) return {unk_};  // one unspellable part makes the whole word unknown, as in BERT
    pieces.push_back(found);
    start = end;
  }
  return pieces;
}

WordPieceEncoding WordPieceTokenizer::encode(const std::string& text, int max_tokens) const {
  if (max_tokens < 2) throw Error("WordPiece: max_tokens must be at least 2 ([CLS] and [SEP]), got " + std::to_string(max_tokens));
  WordPieceEncoding e;
  e.ids.push_back(cls_);
  const std::size_t room = static_cast<std::size_t>(max_tokens) - 1;  // [SEP] still to come
  for (const std::string& word : bert_words(bert_normalize(text))) {
    for (const int id : word_pieces(word)) {
      if (e.ids.size() >= room) {
        e.truncated = true;
        break;
      }
      e.ids.push_back(id);
    }
    if (e.truncated) break;
  }
  e.ids.push_back(sep_);
  for (const int id : e.ids) e.pieces.push_back(tokens_[static_cast<std::size_t>(id)]);
  return e;
}

}  // namespace ft
