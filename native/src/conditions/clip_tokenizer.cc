#include "freetalker/conditions/clip_tokenizer.h"

#define PCRE2_CODE_UNIT_WIDTH 8
#include <pcre2.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <functional>
#include <mutex>
#include <queue>
#include <sstream>
#include <string_view>
#include <tuple>
#include <unordered_map>

#include "freetalker/base/error.h"

namespace ft {
namespace {

constexpr const char *kSot = "<|startoftext|>", *kEot = "<|endoftext|>";
// CLIP's pre-tokeniser, verbatim; matched case-insensitively with Unicode classes like Python's `regex`.
constexpr const char* kPattern =
    R"(<\|startoftext\|>|<\|endoftext\|>|'s|'t|'re|'ve|'m|'ll|'d|[\p{L}]+|[\p{N}]|[^\s\p{L}\p{N}]+)";
// Only short words are cached, and the cache is emptied when full: unique giant words must not grow memory.
constexpr std::size_t kCacheEntries = 4096;
constexpr std::size_t kCacheWordBytes = 64;
// The real file reaches its last used line within ~400 KB; this stops a gzip bomb or a huge wrong file.
constexpr std::size_t kMaxMergesTextBytes = 64u << 20;
constexpr std::uint32_t kReplacement = 0xFFFD;
constexpr std::uint32_t kDropped = 0xFFFFFFFF;

// Windows-1252 for 0x80..0x9F; the five undefined bytes keep their Latin-1 value, as both ftfy's
// "sloppy-windows-1252" and html.unescape's table do.
constexpr std::uint16_t kCp1252[32] = {0x20AC, 0x0081, 0x201A, 0x0192, 0x201E, 0x2026, 0x2020, 0x2021,
                                       0x02C6, 0x2030, 0x0160, 0x2039, 0x0152, 0x008D, 0x017D, 0x008F,
                                       0x0090, 0x2018, 0x2019, 0x201C, 0x201D, 0x2022, 0x2013, 0x2014,
                                       0x02DC, 0x2122, 0x0161, 0x203A, 0x0153, 0x009D, 0x017E, 0x0178};

using Regex = std::unique_ptr<pcre2_code, void (*)(pcre2_code*)>;

Regex compile(const char* pattern, std::uint32_t options) {
  int err = 0;
  PCRE2_SIZE offset = 0;
  pcre2_code* code = pcre2_compile(reinterpret_cast<PCRE2_SPTR>(pattern), PCRE2_ZERO_TERMINATED,
                                   options | PCRE2_UTF | PCRE2_UCP, &err, &offset, nullptr);
  if (code == nullptr) throw Error("clip tokenizer: PCRE2 error " + std::to_string(err) + " in " + pattern);
  pcre2_jit_compile(code, PCRE2_JIT_COMPLETE);  // a speed-up only: without JIT the interpreter runs
  return Regex(code, &pcre2_code_free);
}

void append_utf8(std::uint32_t cp, std::string& out) {
  const int extra = cp < 0x80 ? 0 : cp < 0x800 ? 1 : cp < 0x10000 ? 2 : 3;
  static constexpr unsigned char kLead[4] = {0x00, 0xC0, 0xE0, 0xF0};
  out.push_back(static_cast<char>(kLead[extra] | (cp >> (6 * extra))));
  for (int k = extra - 1; k >= 0; --k) out.push_back(static_cast<char>(0x80 | ((cp >> (6 * k)) & 0x3F)));
}

// The code point at s[i], advancing i. An invalid, truncated, overlong or surrogate sequence gives U+FFFD
// and consumes one byte, so every later byte gets its own chance to start a character.
std::uint32_t next_cp(std::string_view s, std::size_t& i) {
  const auto b0 = static_cast<unsigned char>(s[i++]);
  if (b0 < 0x80) return b0;
  const std::size_t len = b0 >= 0xF0 ? (b0 <= 0xF4 ? 4 : 0) : b0 >= 0xE0 ? 3 : b0 >= 0xC2 ? 2 : 0;
  if (len == 0 || s.size() - i < len - 1) return kReplacement;
  std::uint32_t cp = b0 & (0x7F >> len);
  for (std::size_t k = 0; k + 1 < len; ++k) {
    const auto b = static_cast<unsigned char>(s[i + k]);
    if ((b & 0xC0) != 0x80) return kReplacement;
    cp = (cp << 6) | (b & 0x3F);
  }
  static constexpr std::uint32_t kMin[5] = {0, 0, 0x80, 0x800, 0x10000};
  if (cp < kMin[len] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return kReplacement;
  return i += len - 1, cp;
}

// The subset of ftfy.fix_text listed in the header, in ftfy's order: C1 → cp1252, uncurl, drop controls.
std::string fix_text_lite(std::string_view s) {
  std::string out;
  for (std::size_t i = 0; i < s.size();) {
    std::uint32_t c = next_cp(s, i);
    if (c >= 0x80 && c <= 0x9F) c = kCp1252[c - 0x80];
    if (c == 0x02BC || (c >= 0x2018 && c <= 0x201B)) c = '\'';
    if (c >= 0x201C && c <= 0x201F) c = '"';
    if (c <= 0x08 || c == 0x0B || (c >= 0x0E && c <= 0x1F) || c == 0x7F || (c >= 0x206A && c <= 0x206F) ||
        c == 0xFEFF || (c >= 0xFFF9 && c <= 0xFFFC))
      continue;
    append_utf8(c, out);
  }
  return out;
}

// html.unescape's rules for a numeric character reference.
std::uint32_t charref(std::uint32_t n) {
  if (n == 0 || (n >= 0xD800 && n <= 0xDFFF) || n > 0x10FFFF) return kReplacement;
  if (n >= 0x80 && n <= 0x9F) return kCp1252[n - 0x80];
  if (n <= 0x08 || n == 0x0B || (n >= 0x0E && n <= 0x1F) || n == 0x7F || (n >= 0xFDD0 && n <= 0xFDEF) ||
      (n & 0xFFFE) == 0xFFFE)
    return kDropped;
  return n;
}

// One pass, like html.unescape: a replacement is not rescanned, so "&amp;lt;" → "&lt;".
std::string html_unescape(const std::string& s) {
  static const std::pair<std::string_view, std::string_view> kNamed[] = {
      {"amp;", "&"}, {"lt;", "<"}, {"gt;", ">"}, {"quot;", "\""}, {"apos;", "'"}, {"nbsp;", "\xC2\xA0"}};
  auto digit = [](char c, bool hex) {  // -1 for a non-digit
    const int l = c | 0x20;
    return c >= '0' && c <= '9' ? c - '0' : hex && l >= 'a' && l <= 'f' ? l - 'a' + 10 : -1;
  };
  std::string out;
  for (std::size_t i = 0; i < s.size();) {
    const std::string_view rest = std::string_view(s).substr(i + 1);
    std::size_t used = 0;  // bytes after '&' that form an entity
    if (s[i] == '&' && !rest.empty() && rest[0] == '#') {
      const bool hex = rest.size() > 1 && (rest[1] == 'x' || rest[1] == 'X');
      std::size_t k = hex ? 2 : 1;
      std::uint32_t n = 0;  // saturated: every number past U+10FFFF means the same
      for (int d; k < rest.size() && (d = digit(rest[k], hex)) >= 0; ++k)
        n = std::min<std::uint32_t>(n * (hex ? 16 : 10) + static_cast<std::uint32_t>(d), 0x110000);
      if (k > (hex ? 2u : 1u)) {
        used = k < rest.size() && rest[k] == ';' ? k + 1 : k;
        if (const std::uint32_t cp = charref(n); cp != kDropped) append_utf8(cp, out);
      }
    } else if (s[i] == '&') {
      for (const auto& [name, value] : kNamed)
        if (used == 0 && rest.substr(0, name.size()) == name) out.append(value), used = name.size();
    }
    if (used == 0) out.push_back(s[i]);
    i += 1 + used;
  }
  return out;
}

// Every match of `re` replaced; PCRE2_SUBSTITUTE_EXTENDED makes \L lower-case through PCRE2's Unicode case
// tables. A simple lower-case mapping grows UTF-8 by at most 3/2 (Ⱥ → ⱥ), and spaces never grow it.
std::string substitute(const Regex& re, const std::string& s, const char* replacement) {
  std::string out(s.size() + s.size() / 2 + 16, '\0');
  PCRE2_SIZE len = out.size();
  const int rc = pcre2_substitute(re.get(), reinterpret_cast<PCRE2_SPTR>(s.data()), s.size(), 0,
                                  PCRE2_SUBSTITUTE_GLOBAL | PCRE2_SUBSTITUTE_EXTENDED, nullptr, nullptr,
                                  reinterpret_cast<PCRE2_SPTR>(replacement), PCRE2_ZERO_TERMINATED,
                                  reinterpret_cast<PCRE2_UCHAR*>(out.data()), &len);
  if (rc < 0) throw Error("clip tokenizer: PCRE2 substitution failed with error " + std::to_string(rc));
  return out.resize(len), out;
}

// CLIP's whitespace_clean, with Python's str.isspace characters (what its re \s matches), then .lower().
std::string collapse_and_lower(const std::string& s) {
  static const Regex space =
      compile(R"([\t-\r\x1C- \x85\xA0\x{1680}\x{2000}-\x{200A}\x{2028}\x{2029}\x{202F}\x{205F}\x{3000}]+)", 0);
  static const Regex upper = compile(R"([\p{Lu}\p{Lt}]+)", 0);
  std::string out = substitute(space, s, " ");
  const std::size_t first = out.find_first_not_of(' ');
  out = first == std::string::npos ? std::string() : out.substr(first, out.find_last_not_of(' ') + 1 - first);
  bool ascii = true;
  for (char& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    ascii = ascii && static_cast<unsigned char>(c) < 0x80;
  }
  return ascii ? out : substitute(upper, out, "\\L$0");
}

bool is_printable_byte(int b) { return (b >= '!' && b <= '~') || (b >= 0xA1 && b <= 0xAC) || (b >= 0xAE && b <= 0xFF); }

std::uint64_t pair_key(int a, int b) { return static_cast<std::uint64_t>(a) << 32 | static_cast<std::uint32_t>(b); }

// Decompresses (or, for a plain file, copies: gzread is transparent) just the lines CLIP uses.
std::string read_merges_text(const std::string& path) {
  if (std::error_code ec; !std::filesystem::is_regular_file(path, ec))
    throw Error(path + (std::filesystem::exists(path, ec) ? ": not a file" : ": CLIP BPE merges file not found"));
  gzFile f = gzopen(path.c_str(), "rb");
  if (f == nullptr) throw Error(path + ": cannot open CLIP BPE merges file: " + std::strerror(errno));
  const std::unique_ptr<gzFile_s, int (*)(gzFile)> close(f, &gzclose);
  std::string text;
  std::vector<char> buf(1 << 16);
  for (std::size_t newlines = 0; newlines < static_cast<std::size_t>(kClipMaxMerges) + 1;) {
    const int n = gzread(f, buf.data(), static_cast<unsigned>(buf.size()));
    int err = Z_OK;
    const char* why = gzerror(f, &err);
    // Z_BUF_ERROR at the end: the stream stops mid-way (a cut download); never load that as a short vocabulary.
    if (n < 0 || (n == 0 && err == Z_BUF_ERROR)) throw Error(path + ": broken or truncated gzip data (" + why + ")");
    if (n == 0) break;
    newlines += static_cast<std::size_t>(std::count(buf.data(), buf.data() + n, '\n'));
    text.append(buf.data(), static_cast<std::size_t>(n));
    if (text.size() > kMaxMergesTextBytes) throw Error(path + ": over 64 MiB of text; not a CLIP BPE merges file");
  }
  return text;
}

}  // namespace

// The 68 others in byte order: 0x00..0x20 → U+0100..U+0120, 0x7F..0xA0 → U+0121..U+0142, 0xAD → U+0143.
std::uint32_t clip_byte_to_unicode(std::uint8_t b) {
  return is_printable_byte(b) ? b : b <= 0x20 ? 256u + b : b <= 0xA0 ? b + 162u : 323u;
}

std::string clip_clean_text(const std::string& text) {
  std::size_t n = std::min(text.size(), kClipMaxInputBytes);
  for (int k = 0; k < 3 && n > 0 && n < text.size() && (static_cast<unsigned char>(text[n]) & 0xC0) == 0x80; ++k)
    --n;  // cut before a character, not inside one
  return collapse_and_lower(html_unescape(html_unescape(fix_text_lite(std::string_view(text.data(), n)))));
}

struct ClipTokenizer::Impl {
  std::string path;
  std::vector<std::string> vocab;
  std::unordered_map<std::string, int> encoder;                    // later duplicates win, as in CLIP's dict
  std::unordered_map<std::uint64_t, std::pair<int, int>> merges;  // (left, right) → (rank, merged id)
  std::array<int, 256> byte_id{}, byte_end_id{};                   // a byte's symbol, and with "</w>"
  std::unordered_map<std::uint32_t, char> byte_of;               // bytes_to_unicode inverted, for decode
  int sot = 0, eot = 0;
  Regex pretoken{nullptr, &pcre2_code_free};
  std::mutex cache_mutex;
  std::unordered_map<std::string, std::vector<int>> cache;

  int rank(int left_id, int right_id) const {
    const auto it = merges.find(pair_key(left_id, right_id));
    return it == merges.end() ? -1 : it->second.first;
  }
  std::vector<int> bpe(const std::string& token);
  std::vector<int> encode(const std::string& text, std::size_t enough);
};

// CLIP's loop: while some adjacent pair has a rank, merge every occurrence of the lowest-ranked pair,
// left to right. Done here with a heap in rounds (all entries of one rank, leftmost first), which gives
// the same result in O(n log n) rather than O(n²) for a 64 KiB word. A merge cannot recreate the pair
// just merged (the result is longer than either half), so one round per rank is exact.
std::vector<int> ClipTokenizer::Impl::bpe(const std::string& token) {
  if (token == kSot || token == kEot) return {token == kSot ? sot : eot};
  if (token.empty()) return {};
  const bool cacheable = token.size() <= kCacheWordBytes;
  if (cacheable) {
    const std::lock_guard<std::mutex> lock(cache_mutex);
    if (const auto it = cache.find(token); it != cache.end()) return it->second;
  }
  const int n = static_cast<int>(token.size());
  std::vector<int> sym(n), next(n), prev(n);
  for (int i = 0; i < n; ++i) {
    sym[i] = (i + 1 < n ? byte_id : byte_end_id)[static_cast<unsigned char>(token[i])];
    prev[i] = i - 1;
    next[i] = i + 1 < n ? i + 1 : -1;
  }
  using Entry = std::tuple<int, int, int>;  // rank, left position, right position
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> heap;
  auto push = [&](int left) {
    if (left < 0 || next[left] < 0) return;
    if (const int r = rank(sym[left], sym[next[left]]); r >= 0) heap.emplace(r, left, next[left]);
  };
  for (int i = 0; i + 1 < n; ++i) push(i);
  std::vector<Entry> round;
  while (!heap.empty()) {
    round.clear();
    for (const int r = std::get<0>(heap.top()); !heap.empty() && std::get<0>(heap.top()) == r; heap.pop())
      round.push_back(heap.top());
    for (const auto& [r, left, right] : round) {
      // Stale entries: the left symbol was absorbed, has a new neighbour, or was itself merged.
      if (sym[left] < 0 || next[left] != right || rank(sym[left], sym[right]) != r) continue;
      sym[left] = merges.at(pair_key(sym[left], sym[right])).second;
      sym[right] = -1;
      next[left] = next[right];
      if (next[right] >= 0) prev[next[right]] = left;
      push(prev[left]);
      push(left);
    }
  }
  std::vector<int> ids;
  for (int i = 0; i >= 0; i = next[i]) ids.push_back(sym[i]);
  if (cacheable) {
    const std::lock_guard<std::mutex> lock(cache_mutex);
    if (cache.size() >= kCacheEntries) cache.clear();
    cache.emplace(token, ids);
  }
  return ids;
}

// Pre-tokenises the cleaned text, stopping once `enough` ids exist (tokenize needs only max_tokens + 1).
std::vector<int> ClipTokenizer::Impl::encode(const std::string& text, std::size_t enough) {
  const std::string clean = clip_clean_text(text);
  const auto* subject = reinterpret_cast<PCRE2_SPTR>(clean.data());
  const std::unique_ptr<pcre2_match_data, void (*)(pcre2_match_data*)> md(
      pcre2_match_data_create_from_pattern(pretoken.get(), nullptr), &pcre2_match_data_free);
  std::vector<int> ids;
  for (PCRE2_SIZE offset = 0; offset < clean.size() && ids.size() < enough;) {
    // The cleaned text is valid UTF-8; checking it once, not on every call, keeps the loop linear.
    const int rc = pcre2_match(pretoken.get(), subject, clean.size(), offset, offset == 0 ? 0 : PCRE2_NO_UTF_CHECK,
                               md.get(), nullptr);
    if (rc == PCRE2_ERROR_NOMATCH) break;  // only whitespace is left
    if (rc < 0) throw Error("clip tokenizer: PCRE2 match failed with error " + std::to_string(rc));
    const PCRE2_SIZE* ov = pcre2_get_ovector_pointer(md.get());
    if (ov[1] <= ov[0]) break;  // the pattern has no empty match; this only guards the loop
    const std::vector<int> word = bpe(clean.substr(ov[0], ov[1] - ov[0]));
    ids.insert(ids.end(), word.begin(), word.end());
    offset = ov[1];
  }
  return ids;
}

ClipTokenizer ClipTokenizer::load(const std::string& path) {
  const std::string text = read_merges_text(path);
  std::istringstream lines(text);
  std::string line;
  std::getline(lines, line);  // line 1 is the "#version" header
  std::vector<std::pair<std::string, std::string>> pairs;
  for (int line_no = 2; static_cast<int>(pairs.size()) < kClipMaxMerges && std::getline(lines, line); ++line_no) {
    std::istringstream in(line);  // like Python's str.split(): any ASCII whitespace separates
    std::vector<std::string> fields;
    for (std::string f; in >> f;) fields.push_back(f);
    if (fields.size() != 2)
      throw Error(path + ": line " + std::to_string(line_no) + ": expected two space-separated symbols, found " +
                  std::to_string(fields.size()));
    pairs.emplace_back(fields[0], fields[1]);
  }
  if (pairs.empty())
    throw Error(path + (text.empty() ? ": empty file" : ": no merges after the header line") + "; not CLIP merges");
  auto m = std::make_shared<Impl>();
  m->path = path;
  m->pretoken = compile(kPattern, PCRE2_CASELESS);
  std::vector<std::string> byte_symbol(256);
  for (int b = 0; b < 256; ++b) append_utf8(clip_byte_to_unicode(static_cast<std::uint8_t>(b)), byte_symbol[b]);
  m->vocab = byte_symbol;  // UTF-8 sorts in code-point order, which is bytes_to_unicode's order
  std::sort(m->vocab.begin(), m->vocab.end());
  for (int i = 0; i < 256; ++i) m->vocab.push_back(m->vocab[i] + "</w>");
  for (const auto& [a, b] : pairs) m->vocab.push_back(a + b);
  m->vocab.emplace_back(kSot);
  m->vocab.emplace_back(kEot);
  for (std::size_t i = 0; i < m->vocab.size(); ++i) m->encoder[m->vocab[i]] = static_cast<int>(i);
  for (int b = 0; b < 256; ++b) {
    m->byte_id[b] = m->encoder.at(byte_symbol[b]);
    m->byte_end_id[b] = m->encoder.at(byte_symbol[b] + "</w>");
    m->byte_of[clip_byte_to_unicode(static_cast<std::uint8_t>(b))] = static_cast<char>(b);
  }
  m->sot = m->encoder.at(kSot);
  m->eot = m->encoder.at(kEot);
  // A merge whose halves are not vocabulary strings can never apply: every symbol of a word is one.
  for (int r = 0; r < static_cast<int>(pairs.size()); ++r) {
    const auto a = m->encoder.find(pairs[r].first), b = m->encoder.find(pairs[r].second);
    if (a != m->encoder.end() && b != m->encoder.end())
      m->merges[pair_key(a->second, b->second)] = {r, m->encoder.at(pairs[r].first + pairs[r].second)};
  }
  return ClipTokenizer(std::move(m));
}

int ClipTokenizer::vocab_size() const { return static_cast<int>(impl_->vocab.size()); }
int ClipTokenizer::sot() const { return impl_->sot; }
int ClipTokenizer::eot() const { return impl_->eot; }

const std::string& ClipTokenizer::symbol(int id) const {
  if (id < 0 || id >= vocab_size())
    throw Error("clip tokenizer: id " + std::to_string(id) + " outside the vocabulary [0, " +
                std::to_string(vocab_size()) + ") of " + impl_->path);
  return impl_->vocab[static_cast<std::size_t>(id)];
}

int ClipTokenizer::symbol_id(const std::string& symbol) const {
  const auto it = impl_->encoder.find(symbol);
  return it == impl_->encoder.end() ? -1 : it->second;
}

std::vector<int> ClipTokenizer::encode(const std::string& text) const { return impl_->encode(text, SIZE_MAX); }

ClipTokens ClipTokenizer::tokenize_report(const std::string& text, int max_tokens, int context_length) const {
  if (context_length < 2 || context_length > 4096 || max_tokens < 0 || max_tokens > context_length - 2)
    throw Error("clip tokenizer: max_tokens = " + std::to_string(max_tokens) + ", context_length = " +
                std::to_string(context_length) + ": need 0 <= max_tokens <= context_length - 2 <= 4094");
  const std::vector<int> ids = impl_->encode(text, static_cast<std::size_t>(max_tokens) + 1);
  const std::size_t kept = std::min(ids.size(), static_cast<std::size_t>(max_tokens));
  ClipTokens out{std::vector<std::int64_t>(static_cast<std::size_t>(context_length), 0), ids.size() > kept};
  std::copy(ids.begin(), ids.begin() + static_cast<std::ptrdiff_t>(kept), out.ids.begin() + 1);
  out.ids[0] = impl_->sot, out.ids[kept + 1] = impl_->eot;
  return out;
}

std::vector<std::int64_t> ClipTokenizer::tokenize(const std::string& text, int max_tokens, int context_length) const {
  return tokenize_report(text, max_tokens, context_length).ids;
}

std::string ClipTokenizer::decode(const std::vector<int>& ids) const {
  std::string joined, bytes, text;
  for (int id : ids) joined += symbol(id);
  for (std::size_t i = 0, start = 0; i < joined.size(); start = i) {
    if (const auto it = impl_->byte_of.find(next_cp(joined, i)); it != impl_->byte_of.end())
      bytes.push_back(it->second);
    else  // not a byte symbol (only in hand-made files): kept as text
      bytes.append(joined, start, i - start);
  }
  for (std::size_t i = 0; i < bytes.size();) append_utf8(next_cp(bytes, i), text);
  for (std::size_t at = 0; (at = text.find("</w>", at)) != std::string::npos; ++at) text.replace(at, 4, " ");
  return text;
}

}  // namespace ft
