#include "freetalker/conditions/text_tokenizer.h"

#include <algorithm>
#include <limits>
#include <map>
#include <string_view>
#include <unordered_set>
#include <utility>

#include "freetalker/base/error.h"

namespace ft {
namespace {

// Bounds that keep size() well inside int even with a full vocabulary and bucket table.
constexpr int kMaxHashBuckets = 1 << 24;
constexpr std::size_t kMaxWords = 1u << 24;

bool is_continuation(unsigned char b) { return (b & 0xC0) == 0x80; }

// Decodes one UTF-8 sequence at s[i]; returns its length, or 0 if it is invalid (truncated,
// overlong, surrogate or beyond U+10FFFF) so the caller can treat that single byte as a separator.
std::size_t decode_utf8(const std::string& s, std::size_t i, std::uint32_t* cp) {
  const auto b0 = static_cast<unsigned char>(s[i]);
  std::size_t len;
  std::uint32_t min_cp;
  if (b0 >= 0xC0 && b0 <= 0xDF) {
    len = 2, min_cp = 0x80, *cp = b0 & 0x1F;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    len = 3, min_cp = 0x800, *cp = b0 & 0x0F;
  } else if (b0 >= 0xF0 && b0 <= 0xF7) {
    len = 4, min_cp = 0x10000, *cp = b0 & 0x07;
  } else {
    return 0;
  }
  if (s.size() - i < len) return 0;
  for (std::size_t k = 1; k < len; ++k) {
    const auto b = static_cast<unsigned char>(s[i + k]);
    if (!is_continuation(b)) return 0;
    *cp = (*cp << 6) | (b & 0x3F);
  }
  if (*cp < min_cp || *cp > 0x10FFFF || (*cp >= 0xD800 && *cp <= 0xDFFF)) return 0;
  return len;
}

// Non-ASCII code points that act like spaces or punctuation in prompts people actually type (pasted
// quotes, dashes, NBSP, CJK full stops). Without Unicode tables the rest is kept as letters.
bool is_unicode_separator(std::uint32_t cp) {
  return (cp >= 0x80 && cp <= 0xBF) ||      // C1 controls, NBSP, Latin-1 punctuation and symbols
         cp == 0xD7 || cp == 0xF7 ||        // × ÷
         cp == 0x1680 || cp == 0x180E ||    // ogham space, Mongolian vowel separator
         (cp >= 0x2000 && cp <= 0x206F) ||  // general punctuation: spaces, dashes, quotes, zero-widths
         (cp >= 0x2E00 && cp <= 0x2E7F) ||  // supplemental punctuation
         (cp >= 0x3000 && cp <= 0x303F) ||  // CJK symbols and punctuation, ideographic space
         cp == 0xFEFF ||                    // byte-order mark pasted mid-text
         (cp >= 0xFFF0 && cp <= 0xFFFF);    // specials, including U+FFFD from earlier bad decoding
}

bool is_apostrophe(std::uint32_t cp) { return cp == '\'' || cp == 0x2019; }

bool ends_with(const std::string& s, const char* suffix) {
  const std::string_view suf(suffix);
  return s.size() >= suf.size() && s.compare(s.size() - suf.size(), suf.size(), suf) == 0;
}

bool is_vowel(char c) { return c == 'a' || c == 'e' || c == 'i' || c == 'o' || c == 'u'; }

// A stem must keep a vowel, else "sing" → "s" and "bring" → "br" would collide with unrelated words.
bool has_vowel(const std::string& s) {
  for (std::size_t i = 0; i < s.size(); ++i)
    if (is_vowel(s[i]) || (s[i] == 'y' && i > 0)) return true;
  return false;
}

// stopp → stop, runn → run; l/s/z doubles are part of the root (fall, pass, buzz), and the result
// keeps 3 letters so "added" stays "add".
void undouble(std::string& s) {
  const std::size_t n = s.size();
  if (n >= 4 && s[n - 1] == s[n - 2] && !is_vowel(s[n - 1]) && s[n - 1] != 'l' && s[n - 1] != 's' &&
      s[n - 1] != 'z')
    s.pop_back();
}

// Normalised words, already capped in count and length, shared by tokenize and unknown_words so the
// words reported as unseen are exactly those that were encoded.
std::vector<std::string> split_words(const std::string& text) {
  const std::string norm = normalize_text(text);
  std::vector<std::string> words;
  std::size_t pos = 0;
  while (pos < norm.size() && words.size() < static_cast<std::size_t>(kMaxTextTokens)) {
    std::size_t end = norm.find(' ', pos);
    if (end == std::string::npos) end = norm.size();
    std::size_t len = end - pos;
    if (len > static_cast<std::size_t>(kMaxWordBytes)) {
      len = kMaxWordBytes;
      while (len > 0 && is_continuation(static_cast<unsigned char>(norm[pos + len]))) --len;
    }
    if (len > 0) words.push_back(norm.substr(pos, len));
    pos = end + 1;
  }
  return words;
}

}  // namespace

std::string normalize_text(const std::string& utf8) {
  std::string out;
  out.reserve(utf8.size());
  bool pending_space = false;
  auto separator = [&] { pending_space = !out.empty(); };
  auto emit = [&](const char* bytes, std::size_t n) {
    if (pending_space) out.push_back(' ');
    pending_space = false;
    out.append(bytes, n);
  };
  std::size_t i = 0;
  while (i < utf8.size()) {
    const char c = utf8[i];
    const auto b = static_cast<unsigned char>(c);
    if (b < 0x80) {
      ++i;
      if (c >= 'A' && c <= 'Z') {
        const char lower = static_cast<char>(c - 'A' + 'a');
        emit(&lower, 1);
      } else if ((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9')) {
        emit(&c, 1);
      } else if (!is_apostrophe(b)) {
        separator();
      }
      continue;
    }
    std::uint32_t cp = 0;
    const std::size_t len = decode_utf8(utf8, i, &cp);
    if (len == 0) {
      separator();
      ++i;
      continue;
    }
    if (is_unicode_separator(cp) && !is_apostrophe(cp))
      separator();
    else if (!is_apostrophe(cp))
      emit(utf8.data() + i, len);
    i += len;
  }
  return out;
}

std::string stem_word(const std::string& word) {
  if (word.size() <= 3) return word;
  for (char c : word)
    if (c < 'a' || c > 'z') return word;
  std::string s = word;
  if (ends_with(s, "sses")) {
    s.resize(s.size() - 2);
  } else if (ends_with(s, "ies") || ends_with(s, "ied")) {
    // carries → carry, but ties/tied → tie (a 1-letter root is too short to be a y-word)
    if (s.size() > 4)
      s.replace(s.size() - 3, 3, "y");
    else
      s.pop_back();
  } else if (ends_with(s, "ss") || ends_with(s, "us") || ends_with(s, "is")) {
    return s;  // dress, bonus, this: the s is part of the word
  } else if (ends_with(s, "s")) {
    s.pop_back();
  } else if (ends_with(s, "eed")) {
    if (s.size() >= 6) s.pop_back();  // agreed → agree, but need/speed keep their root
    return s;
  } else if (ends_with(s, "ing") && s.size() >= 5 && has_vowel(s.substr(0, s.size() - 3))) {
    s.resize(s.size() - 3);
    undouble(s);
  } else if (ends_with(s, "ed") && has_vowel(s.substr(0, s.size() - 2))) {
    s.resize(s.size() - 2);
    undouble(s);
  }
  // Drop a silent final e so wave/waves/waving/waved meet at "wav"; "ee" endings (free, see) keep it.
  const std::size_t n = s.size();
  if (n >= 4 && s[n - 1] == 'e' && s[n - 2] != 'e') s.pop_back();
  return s;
}

std::vector<std::string> tokenize(const std::string& text) {
  std::vector<std::string> tokens = split_words(text);
  for (auto& t : tokens) t = stem_word(t);
  return tokens;
}

std::uint32_t fnv1a_32(const std::string& bytes) {
  std::uint32_t h = 2166136261u;
  for (char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 16777619u;
  }
  return h;
}

TextVocabulary::TextVocabulary(std::vector<std::string> words, int hash_buckets)
    : words_(std::move(words)), hash_buckets_(hash_buckets) {
  if (hash_buckets_ < 1 || hash_buckets_ > kMaxHashBuckets)
    throw Error("text vocabulary: 'hash_buckets' = " + std::to_string(hash_buckets_) + " must be in [1, " +
                std::to_string(kMaxHashBuckets) + "]");
  if (words_.size() > kMaxWords)
    throw Error("text vocabulary: 'words' has " + std::to_string(words_.size()) + " entries, more than " +
                std::to_string(kMaxWords));
  index_.reserve(words_.size());
  for (std::size_t i = 0; i < words_.size(); ++i) {
    const std::string& w = words_[i];
    const std::string where = "text vocabulary: 'words'[" + std::to_string(i) + "]";
    // Checking against the normaliser keeps every stored word valid UTF-8 and reachable by some prompt.
    if (w.empty() || w.size() > static_cast<std::size_t>(kMaxWordBytes) || normalize_text(w) != w ||
        w.find(' ') != std::string::npos)
      throw Error(where + " is not a normalised single word of 1.." + std::to_string(kMaxWordBytes) + " bytes");
    if (!index_.emplace(w, static_cast<int>(i)).second) throw Error(where + " '" + w + "' is a duplicate");
  }
}

TextVocabulary TextVocabulary::build(const std::vector<std::string>& captions, int min_count, int hash_buckets) {
  if (min_count < 1) throw Error("text vocabulary: min_count = " + std::to_string(min_count) + " must be ≥ 1");
  std::map<std::string, long long> counts;
  for (const auto& caption : captions)
    for (const auto& token : tokenize(caption)) ++counts[token];
  std::vector<std::pair<std::string, long long>> kept;
  for (auto& [word, count] : counts)
    if (count >= min_count) kept.emplace_back(word, count);
  std::sort(kept.begin(), kept.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second > b.second : a.first < b.first;
  });
  std::vector<std::string> words;
  words.reserve(kept.size());
  for (auto& entry : kept) words.push_back(std::move(entry.first));
  return TextVocabulary(std::move(words), hash_buckets);
}

int TextVocabulary::size() const { return 1 + static_cast<int>(words_.size()) + hash_buckets_; }

int TextVocabulary::id(const std::string& token) const {
  const auto it = index_.find(token);
  if (it != index_.end()) return 1 + it->second;
  return 1 + static_cast<int>(words_.size()) + static_cast<int>(fnv1a_32(token) % static_cast<std::uint32_t>(hash_buckets_));
}

std::vector<int> TextVocabulary::encode(const std::string& prompt) const {
  std::vector<int> ids;
  for (const auto& token : tokenize(prompt)) ids.push_back(id(token));
  return ids;
}

std::vector<std::string> TextVocabulary::unknown_words(const std::string& prompt) const {
  std::vector<std::string> unknown;
  std::unordered_set<std::string> seen;
  for (const auto& word : split_words(prompt))
    if (!contains(stem_word(word)) && seen.insert(word).second) unknown.push_back(word);
  return unknown;
}

nlohmann::json TextVocabulary::to_json() const {
  return {{"words", words_}, {"hash_buckets", hash_buckets_}};
}

TextVocabulary TextVocabulary::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw Error("text vocabulary: expected a JSON object, got " + std::string(j.type_name()));
  for (const auto& [key, value] : j.items())
    if (key != "words" && key != "hash_buckets") throw Error("text vocabulary: unknown key '" + key + "'");
  if (!j.contains("words")) throw Error("text vocabulary: missing 'words'");
  if (!j.contains("hash_buckets")) throw Error("text vocabulary: missing 'hash_buckets'");
  const auto& jw = j.at("words");
  if (!jw.is_array()) throw Error("text vocabulary: 'words' must be an array of strings");
  std::vector<std::string> words;
  words.reserve(jw.size());
  for (std::size_t i = 0; i < jw.size(); ++i) {
    if (!jw[i].is_string())
      throw Error("text vocabulary: 'words'[" + std::to_string(i) + "] must be a string, got " + jw[i].type_name());
    words.push_back(jw[i].get<std::string>());
  }
  const auto& jb = j.at("hash_buckets");
  if (!jb.is_number_integer()) throw Error("text vocabulary: 'hash_buckets' must be an integer");
  const auto buckets = jb.get<long long>();
  if (buckets < 1 || buckets > kMaxHashBuckets)
    throw Error("text vocabulary: 'hash_buckets' = " + std::to_string(buckets) + " must be in [1, " +
                std::to_string(kMaxHashBuckets) + "]");
  return TextVocabulary(std::move(words), static_cast<int>(buckets));
}

}  // namespace ft
