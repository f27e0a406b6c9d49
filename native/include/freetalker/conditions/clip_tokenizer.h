// The torch-free front of the optional `clip` text encoder (DESIGN §6 "Text"): OpenAI CLIP's byte-level
// BPE tokenizer (`simple_tokenizer.py` + `clip.tokenize`), re-implemented so the exported TorchScript
// text tower (tools/export_clip.py) gets exactly the ids it was trained on.
//
//   auto clip = ft::ClipTokenizer::load("bpe_simple_vocab_16e6.txt.gz");   // gzip or plain text
//   clip.encode("a photo of a cat");         // {320, 1125, 539, 320, 2368}: BPE ids, no sot/eot
//   clip.tokenize("a photo of a cat");       // {49406, 320, …, 2368, 49407, 0, …}: 77 int64 for the tower
//   auto t = clip.tokenize_report(long_caption);
//   if (t.truncated) warn("only the first 20 tokens are used");
//   clip.tokenize("");                       // {49406, 49407, 0, …}: the caller maps empty text to ∅
//   clip.decode(clip.encode("Hello  World")); // "hello world " (each word ends in a space)
//
// As in the FreeTalker paper and code (`clip.tokenize(caption, context_length=22, truncate=True)`, then
// zero-padded to 77): [sot] + at most 20 BPE ids + [eot], zeros after. Empty text is NOT turned into a
// zero vector here: deciding that empty text is the null condition ∅ belongs to the text encoder.
//
// Text cleaning. CLIP runs ftfy.fix_text, html.unescape twice, collapses whitespace and lower-cases. We
// cannot ship ftfy, so clip_clean_text does only the parts that change ids for text people type:
//  - ftfy-like: C1 controls U+0080..U+009F read as Windows-1252 (ftfy's fix_c1_controls), curly quotes
//    ‘ ’ ‚ ‛ ʼ “ ” „ ‟ made straight (uncurl_quotes, so "person’s" gives 's), and ftfy's control characters
//    removed (U+0000..0008, 000B, 000E..001F, 007F, 206A..206F, FEFF, FFF9..FFFC). NOT done: mojibake
//    repair, NFC normalisation, full-width and ligature folding, terminal escapes.
//  - html.unescape, twice: the named entities &amp; &lt; &gt; &quot; &apos; &nbsp; (semicolon required)
//    and numeric &#NNN; / &#xHH; (semicolon optional) with html.unescape's rules for 0, surrogates,
//    C1 numbers and non-characters. Other named entities are kept as typed.
//  - whitespace: the characters Python's str.isspace accepts, collapsed to one space and stripped.
//  - lower-case: ASCII, then every upper- or title-case Unicode letter through PCRE2's one-to-one case
//    tables (Python's str.lower differs only in its few one-to-many and final-sigma rules: "ΣΑΣ" gives
//    "σασ" here, "σας" in Python).
// Letter and number classes (and case) come from the system PCRE2's Unicode tables (10.42: Unicode 14);
// characters assigned in later Unicode versions may split differently from Python's `regex` module.
// Invalid UTF-8 never reaches the regex: each invalid byte becomes U+FFFD (as Python's
// decode(errors="replace") would give for a lone bad byte). Only the first kClipMaxInputBytes of the
// input are read (cut at a character boundary), so a pasted book costs bounded time and memory.
//
// Thread safety: a loaded tokenizer is immutable except for its word cache, which a mutex guards, so one
// tokenizer can serve several threads. Copies share the vocabulary and the cache.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace ft {

// CLIP reads merges lines [1, 49152 - 256 - 2 + 1) of its file: 48894 merges after the header line.
constexpr int kClipMaxMerges = 49152 - 256 - 2;
constexpr int kClipContextLength = 77;
constexpr int kClipMaxTokens = 20;  // the paper's 22-token context minus sot and eot
// Input beyond this is ignored; 64 KiB is thousands of words, far past the 20 tokens the model sees.
constexpr std::size_t kClipMaxInputBytes = 64 * 1024;

// CLIP's bytes_to_unicode: printable bytes '!'..'~', '¡'..'¬', '®'..'ÿ' map to themselves, the other 68
// bytes to U+0100, U+0101, … in byte order (so ' ' → U+0120 'Ġ', 0x00 → U+0100).
std::uint32_t clip_byte_to_unicode(std::uint8_t byte);

// The cleaning described above (ftfy subset, html unescape ×2, whitespace, lower-case); never throws,
// always returns valid UTF-8.
std::string clip_clean_text(const std::string& utf8);

struct ClipTokens {
  std::vector<std::int64_t> ids;  // context_length entries: sot, BPE ids, eot, zeros
  bool truncated = false;         // the text had more than max_tokens BPE ids; the rest were dropped
};

class ClipTokenizer {
 public:
  // Reads CLIP's merges file (bpe_simple_vocab_16e6.txt.gz, or the same text uncompressed): a header
  // line, then one "left right" merge per line, at most kClipMaxMerges of them (later lines are not
  // read). Throws ft::Error naming the file for a missing file, a broken gzip stream, a line without
  // exactly two symbols (with its line number; garbage that is not a merges file fails here), or a file
  // with no merges.
  static ClipTokenizer load(const std::string& path);

  // Vocabulary, as CLIP builds it: 256 byte symbols in bytes_to_unicode order, the same with "</w>",
  // one concatenated symbol per merge in file order, then <|startoftext|> and <|endoftext|>.
  int vocab_size() const;
  int sot() const;  // 49406 with the full file
  int eot() const;  // 49407 with the full file
  const std::string& symbol(int id) const;         // the vocabulary string; ft::Error if out of range
  int symbol_id(const std::string& symbol) const;  // -1 if absent

  // BPE ids of the cleaned text, without sot/eot. "<|startoftext|>" / "<|endoftext|>" typed in the
  // text encode to sot / eot, as in CLIP.
  std::vector<int> encode(const std::string& text) const;

  // [sot] + the first max_tokens BPE ids + [eot], zero-padded to context_length (CLIP's truncate=True:
  // eot always ends the sequence). Requires 2 ≤ context_length ≤ 4096 and 0 ≤ max_tokens ≤
  // context_length − 2, else ft::Error.
  ClipTokens tokenize_report(const std::string& text, int max_tokens = kClipMaxTokens,
                             int context_length = kClipContextLength) const;
  std::vector<std::int64_t> tokenize(const std::string& text, int max_tokens = kClipMaxTokens,
                                     int context_length = kClipContextLength) const;

  // For tests and debugging: ids → symbols → bytes (invalid UTF-8 → U+FFFD), "</w>" → " ". Padding
  // zeros decode as "!" (id 0), exactly as CLIP's decode; strip them first. ft::Error for a bad id.
  std::string decode(const std::vector<int>& ids) const;

 private:
  struct Impl;
  explicit ClipTokenizer(std::shared_ptr<Impl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<Impl> impl_;
};

}  // namespace ft
