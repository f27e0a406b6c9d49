// NumPy .npy reading and writing (format spec: numpy/lib/format.py, versions 1.0–3.0).
//
// Every byte comes from an untrusted file, so sizes are checked with overflow-safe arithmetic
// against the bytes really present before anything is allocated. The .npz half lives in npz.cc.
#include "freetalker/io/npy.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <system_error>

#include "freetalker/base/error.h"
#include "freetalker/base/file_checks.h"
#include "io/npy_internal.h"

namespace ft {
namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr std::size_t kMagicLength = 6;
constexpr std::size_t kAlignment = 64;  // numpy aligns the data start so it can be mmapped

enum class Kind { floating, signed_int, unsigned_int, boolean, unicode, bytes };

struct Descr {
  Kind kind = Kind::floating;
  std::size_t itemsize = 8;  // bytes per element (4 per character for unicode)
  bool big_endian = false;
  NpyDType dtype = NpyDType::f64;
};

struct Header {
  Descr descr;
  bool fortran_order = false;
  std::vector<std::size_t> shape;
};

// Parses numpy's header: a Python dict literal such as
// {'descr': '<f4', 'fortran_order': False, 'shape': (170, 22, 3), }
class HeaderParser {
 public:
  HeaderParser(const std::string& text, const std::string& name) : text_(text), name_(name) {}

  Header parse() {
    Header header;
    bool seen_descr = false, seen_order = false, seen_shape = false;
    expect('{');
    while (true) {
      skip_space();
      if (peek() == '}') break;
      const std::string key = string_literal();
      expect(':');
      skip_space();
      if (key == "descr" && !seen_descr) {
        if (peek() == '[') fail("structured dtypes (record arrays) are not supported");
        header.descr = parse_descr(string_literal());
        seen_descr = true;
      } else if (key == "fortran_order" && !seen_order) {
        header.fortran_order = boolean_literal();
        seen_order = true;
      } else if (key == "shape" && !seen_shape) {
        header.shape = shape_tuple();
        seen_shape = true;
      } else {
        fail("unexpected or repeated key '" + key + "'");
      }
      skip_space();
      if (peek() == ',') ++pos_;
      else if (peek() != '}') fail("expected ',' or '}'");
    }
    ++pos_;
    // numpy pads with spaces and a newline; some writers pad with NULs.
    while (pos_ < text_.size() && (std::isspace(static_cast<unsigned char>(text_[pos_])) || text_[pos_] == '\0'))
      ++pos_;
    if (pos_ != text_.size()) fail("text after the closing '}'");
    if (!seen_descr || !seen_order || !seen_shape) fail("needs the keys 'descr', 'fortran_order' and 'shape'");
    return header;
  }

 private:
  [[noreturn]] void fail(const std::string& why) const {
    throw Error(name_ + ": bad npy header (" + why + ")");
  }
  char peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }
  void skip_space() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }
  void expect(char c) {
    skip_space();
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  std::string string_literal() {
    skip_space();
    const char quote = peek();
    if (quote != '\'' && quote != '"') fail("expected a quoted string");
    const std::size_t end = text_.find(quote, pos_ + 1);
    if (end == std::string::npos) fail("unterminated string");
    std::string value = text_.substr(pos_ + 1, end - pos_ - 1);
    if (value.find('\\') != std::string::npos) fail("escapes in strings are not supported");
    pos_ = end + 1;
    return value;
  }
  bool boolean_literal() {
    if (text_.compare(pos_, 4, "True") == 0) return pos_ += 4, true;
    if (text_.compare(pos_, 5, "False") == 0) return pos_ += 5, false;
    fail("fortran_order must be True or False");
  }
  std::vector<std::size_t> shape_tuple() {
    std::vector<std::size_t> shape;
    expect('(');
    while (true) {
      skip_space();
      if (peek() == ')') break;
      if (!std::isdigit(static_cast<unsigned char>(peek()))) fail("shape must hold non-negative integers");
      std::uint64_t dim = 0;
      while (std::isdigit(static_cast<unsigned char>(peek()))) {
        const unsigned digit = static_cast<unsigned>(peek() - '0');
        // Eigen indexes with a signed 64-bit type, so larger dimensions could never be used.
        if (dim > (static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()) - digit) / 10)
          fail("shape dimension too large");
        dim = dim * 10 + digit;
        ++pos_;
      }
      if (peek() == 'L') ++pos_;  // Python 2 long literal
      shape.push_back(static_cast<std::size_t>(dim));
      skip_space();
      if (peek() == ',') ++pos_;
      else if (peek() != ')') fail("expected ',' or ')' in shape");
    }
    ++pos_;
    return shape;
  }
  Descr parse_descr(const std::string& s) const {
    Descr d;
    if (s.size() < 2 || std::strchr("<>|=", s[0]) == nullptr) fail("dtype '" + s + "' not understood");
    d.big_endian = s[0] == '>';
    const char type = s[1];
    if (type == 'O') fail("object arrays (pickled Python objects) are not supported");
    std::size_t count = 0;
    const std::string digits = s.substr(2);
    if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos)
      fail("dtype '" + s + "' not supported");
    count = std::stoul(digits);
    const auto pick = [&](Kind kind, std::size_t size, NpyDType dtype) {
      d.kind = kind;
      d.itemsize = size;
      d.dtype = dtype;
    };
    if (type == 'f' && count == 4) pick(Kind::floating, 4, NpyDType::f32);
    else if (type == 'f' && count == 8) pick(Kind::floating, 8, NpyDType::f64);
    else if (type == 'i' && count == 1) pick(Kind::signed_int, 1, NpyDType::i8);
    else if (type == 'i' && count == 2) pick(Kind::signed_int, 2, NpyDType::i16);
    else if (type == 'i' && count == 4) pick(Kind::signed_int, 4, NpyDType::i32);
    else if (type == 'i' && count == 8) pick(Kind::signed_int, 8, NpyDType::i64);
    else if (type == 'u' && count == 1) pick(Kind::unsigned_int, 1, NpyDType::u8);
    else if (type == 'u' && count == 2) pick(Kind::unsigned_int, 2, NpyDType::u16);
    else if (type == 'u' && count == 4) pick(Kind::unsigned_int, 4, NpyDType::u32);
    else if (type == 'u' && count == 8) pick(Kind::unsigned_int, 8, NpyDType::u64);
    else if (type == 'b' && count == 1) pick(Kind::boolean, 1, NpyDType::boolean);
    else if (type == 'U' && count > 0) pick(Kind::unicode, 4 * count, NpyDType::unicode);
    // Byte strings (AMASS sometimes stores gender as b'male') are read as text too.
    else if (type == 'S' && count > 0) pick(Kind::bytes, count, NpyDType::unicode);
    else fail("dtype '" + s + "' not supported");
    return d;
  }

  const std::string& text_;
  const std::string& name_;
  std::size_t pos_ = 0;
};

std::uint64_t load_unsigned(const std::uint8_t* p, std::size_t size, bool big_endian) {
  std::uint64_t value = 0;
  for (std::size_t i = 0; i < size; ++i) {
    const std::size_t byte = big_endian ? i : size - 1 - i;
    value = (value << 8) | p[byte];
  }
  return value;
}

void store_unsigned(std::uint64_t value, std::size_t size, std::uint8_t* out) {
  for (std::size_t i = 0; i < size; ++i) out[i] = static_cast<std::uint8_t>(value >> (8 * i));
}

double decode_number(const std::uint8_t* p, const Descr& d) {
  const std::uint64_t bits = load_unsigned(p, d.itemsize, d.big_endian);
  switch (d.kind) {
    case Kind::floating:
      if (d.itemsize == 4) {
        float f;
        const auto narrow = static_cast<std::uint32_t>(bits);
        std::memcpy(&f, &narrow, 4);
        return f;
      } else {
        double f;
        std::memcpy(&f, &bits, 8);
        return f;
      }
    case Kind::signed_int: {
      const unsigned shift = static_cast<unsigned>(64 - 8 * d.itemsize);  // sign-extend from itemsize bytes
      return static_cast<double>(static_cast<std::int64_t>(bits << shift) >> shift);
    }
    case Kind::boolean: return bits != 0 ? 1.0 : 0.0;
    default: return static_cast<double>(bits);
  }
}

// One element of a text array: trailing NULs are padding, as numpy treats them.
void decode_text(const std::uint8_t* p, const Descr& d, const std::string& name, std::string& out) {
  std::string element;
  if (d.kind == Kind::bytes) {
    element.assign(reinterpret_cast<const char*>(p), d.itemsize);
  } else {
    for (std::size_t i = 0; i < d.itemsize; i += 4) {
      const auto code = static_cast<std::uint32_t>(load_unsigned(p + i, 4, d.big_endian));
      if (code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF))
        throw Error(name + ": invalid unicode code point " + std::to_string(code));
      append_utf8(code, element);
    }
  }
  element.erase(element.find_last_not_of('\0') + 1);
  out += element;
}

// Walks an array stored in Fortran order (first index fastest) in C order (last index fastest):
// offset() is the file position, in elements, of the element the walk is at. numpy writes
// np.asfortranarray data this way; C-order readers want the transpose.
class FortranWalk {
 public:
  explicit FortranWalk(const std::vector<std::size_t>& shape) : shape_(shape), index_(shape.size(), 0), stride_(shape.size(), 1) {
    for (std::size_t k = 1; k < shape.size(); ++k) stride_[k] = stride_[k - 1] * shape[k - 1];
  }
  std::size_t offset() const { return offset_; }
  void next() {
    for (std::size_t k = shape_.size(); k-- > 0;) {
      offset_ += stride_[k];
      if (++index_[k] < shape_[k]) return;
      offset_ -= stride_[k] * shape_[k];
      index_[k] = 0;
    }
  }

 private:
  std::vector<std::size_t> shape_, index_, stride_;
  std::size_t offset_ = 0;
};

std::string dtype_name(const Descr& d) {
  if (d.kind == Kind::unicode) return "unicode (" + std::to_string(d.itemsize / 4) + " characters)";
  if (d.kind == Kind::bytes) return "bytes (" + std::to_string(d.itemsize) + " characters)";
  return npy_dtype_name(d.dtype);
}

}  // namespace

NpyArray parse_npy(const std::uint8_t* data, std::size_t size, const std::string& name) {
  if (size == 0) throw Error(name + ": empty file, not an npy array");
  if (size < kMagicLength + 2 || std::memcmp(data, kMagic, kMagicLength) != 0)
    throw Error(name + ": not an npy file (wrong magic bytes)");
  const int major = data[6], minor = data[7];
  if (major < 1 || major > 3 || minor != 0)
    throw Error(name + ": unsupported npy format version " + std::to_string(major) + "." + std::to_string(minor));
  const std::size_t length_bytes = major == 1 ? 2 : 4;
  const std::size_t prefix = kMagicLength + 2 + length_bytes;
  if (size < prefix) throw Error(name + ": truncated npy header");
  const auto header_length = static_cast<std::size_t>(load_unsigned(data + 8, length_bytes, false));
  if (header_length > size - prefix)
    throw Error(name + ": truncated npy header (says " + std::to_string(header_length) + " bytes, " +
                std::to_string(size - prefix) + " follow)");
  const std::string header_text(reinterpret_cast<const char*>(data + prefix), header_length);
  const Header header = HeaderParser(header_text, name).parse();

  std::uint64_t count = 1;
  for (std::size_t dim : header.shape) {
    if (dim != 0 && count > std::numeric_limits<std::uint64_t>::max() / dim)
      throw Error(name + ": absurd shape " + describe_shape(header.shape) + " (element count overflows)");
    count *= dim;
  }
  const Descr& d = header.descr;
  const std::size_t available = size - prefix - header_length;
  const bool overflows = count != 0 && d.itemsize > std::numeric_limits<std::uint64_t>::max() / count;
  if (overflows || count * d.itemsize > available) {
    const std::string needed = overflows ? "more than 2^64" : std::to_string(count * d.itemsize);
    throw Error(name + ": truncated: header says " + describe_shape(header.shape) + " " + dtype_name(d) + " (" +
                needed + " bytes) but " + std::to_string(available) + " bytes follow");
  }

  NpyArray array;
  array.shape = header.shape;
  array.dtype = d.dtype;
  const std::uint8_t* body = data + prefix + header_length;
  // Elements are decoded in C order; a Fortran-ordered file is read transposed into it.
  FortranWalk walk(header.shape);
  const auto element = [&](std::size_t i) {
    return body + (header.fortran_order ? walk.offset() : i) * d.itemsize;
  };
  if (d.dtype == NpyDType::unicode) {
    for (std::size_t i = 0; i < count; ++i) {
      decode_text(element(i), d, name, array.text);
      if (header.fortran_order) walk.next();
    }
  } else {
    array.values.resize(static_cast<std::size_t>(count));
    for (std::size_t i = 0; i < count; ++i) {
      array.values[i] = decode_number(element(i), d);
      if (header.fortran_order) walk.next();
    }
  }
  return array;
}

namespace {

std::size_t itemsize_of(NpyDType dtype) {
  static const std::size_t sizes[] = {4, 8, 1, 2, 4, 8, 1, 2, 4, 8, 1, 4};
  return sizes[static_cast<int>(dtype)];
}

// Integers are range-checked instead of wrapped, so a bad value is an error rather than garbage.
// The largest 64-bit integers are not doubles: the double 2^63 (2^64 unsigned) that stands for
// them is accepted and clamps to the largest integer.
std::uint64_t encode_integer(double v, NpyDType dtype, std::size_t index) {
  const bool is_signed = dtype == NpyDType::i8 || dtype == NpyDType::i16 || dtype == NpyDType::i32 ||
                         dtype == NpyDType::i64;
  const int bits = static_cast<int>(8 * itemsize_of(dtype));
  const int value_bits = is_signed ? bits - 1 : bits;
  const double upper = std::ldexp(1.0, value_bits);  // first value past the range
  const double lower = is_signed ? -upper : 0.0;
  const bool fits = v >= lower && (v < upper || (bits == 64 && v == upper));
  if (!fits)
    throw Error("serialize_npy: value " + std::to_string(v) + " at index " + std::to_string(index) +
                " does not fit " + npy_dtype_name(dtype));
  const std::uint64_t top = value_bits == 64 ? std::numeric_limits<std::uint64_t>::max()
                                             : (std::uint64_t{1} << value_bits) - 1;
  if (v == upper) return top;
  return is_signed ? static_cast<std::uint64_t>(static_cast<std::int64_t>(v)) : static_cast<std::uint64_t>(v);
}

std::string descr_of(const NpyArray& array, std::size_t characters) {
  static const char* const descrs[] = {"<f4", "<f8", "|i1", "<i2", "<i4", "<i8",
                                       "|u1", "<u2", "<u4", "<u8", "|b1"};
  if (array.dtype == NpyDType::unicode) return "<U" + std::to_string(characters);
  return descrs[static_cast<int>(array.dtype)];
}

// The magic, version 1.0 and the header dict, padded so the data starts on a 64-byte boundary.
std::vector<std::uint8_t> header_bytes(const std::string& descr, const std::vector<std::size_t>& dims) {
  std::string shape = "(";
  for (std::size_t dim : dims) shape += std::to_string(dim) + ", ";
  if (dims.size() > 1) shape.erase(shape.size() - 2);  // "(5,)" but "(2, 3)"
  else if (dims.size() == 1) shape.erase(shape.size() - 1);
  shape += ")";
  std::string header = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + shape + ", }";
  const std::size_t unpadded = kMagicLength + 2 + 2 + header.size() + 1;
  header.append(kAlignment - unpadded % kAlignment, ' ');
  header += '\n';
  if (header.size() > 0xFFFF) throw Error("serialize_npy: too many dimensions for an npy 1.0 header");
  std::vector<std::uint8_t> out(kMagic, kMagic + kMagicLength);
  out.push_back(1);
  out.push_back(0);
  out.push_back(static_cast<std::uint8_t>(header.size() & 0xFF));
  out.push_back(static_cast<std::uint8_t>(header.size() >> 8));
  out.insert(out.end(), header.begin(), header.end());
  return out;
}

}  // namespace

NpyStreamWriter::NpyStreamWriter(const std::string& path, NpyDType dtype, std::vector<std::size_t> shape)
    : path_(path), dtype_(dtype), shape_(std::move(shape)), out_(path, std::ios::binary | std::ios::trunc) {
  if (dtype == NpyDType::unicode || shape_.empty()) throw Error(path + ": a streamed npy holds numbers in rows");
  if (!out_) throw Error(path + ": cannot write (" + std::error_code(errno, std::generic_category()).message() + ")");
  NpyArray probe;
  probe.dtype = dtype;
  const std::vector<std::uint8_t> header = header_bytes(descr_of(probe, 0), shape_);
  out_.write(reinterpret_cast<const char*>(header.data()), std::streamsize(header.size()));
}

void NpyStreamWriter::append(const NpyArray& rows) {
  if (rows.dtype != dtype_ || rows.shape.empty() ||
      !std::equal(rows.shape.begin() + 1, rows.shape.end(), shape_.begin() + 1, shape_.end()))
    throw Error(path_ + ": rows of shape " + describe_shape(rows.shape) + " do not fit " + describe_shape(shape_));
  if (rows_ + rows.shape[0] > shape_[0]) throw Error(path_ + ": more rows than the " + std::to_string(shape_[0]) + " declared");
  const std::vector<std::uint8_t> bytes = serialize_npy(rows);
  const std::size_t data = kMagicLength + 4 + (std::size_t(bytes[8]) | std::size_t(bytes[9]) << 8);
  out_.write(reinterpret_cast<const char*>(bytes.data() + data), std::streamsize(bytes.size() - data));
  if (!out_) throw Error(path_ + ": cannot write (" + std::error_code(errno, std::generic_category()).message() + ")");
  rows_ += rows.shape[0];
}

void NpyStreamWriter::close() {
  if (!out_.is_open()) return;  // closed already (an output written twice from one spool)
  if (rows_ != shape_[0])
    throw Error(path_ + ": " + std::to_string(rows_) + " of the " + std::to_string(shape_[0]) + " declared rows written");
  out_.close();
  if (!out_) throw Error(path_ + ": cannot write (" + std::error_code(errno, std::generic_category()).message() + ")");
}

std::vector<std::uint8_t> serialize_npy(const NpyArray& array) {
  std::vector<std::uint32_t> codes;
  std::size_t characters = 0;
  if (array.is_text()) {
    if (array.size() != 1)
      throw Error("serialize_npy: can only write a unicode scalar or 1-element array (shape " +
                  describe_shape(array.shape) + ")");
    codes = decode_utf8(array.text, "serialize_npy");
    characters = std::max<std::size_t>(codes.size(), 1);  // numpy has no zero-width '<U0'
  } else if (array.values.size() != array.size()) {
    throw Error("serialize_npy: shape " + describe_shape(array.shape) + " needs " + std::to_string(array.size()) +
                " values, got " + std::to_string(array.values.size()));
  }

  std::vector<std::uint8_t> out = header_bytes(descr_of(array, characters), array.shape);

  const std::size_t itemsize = itemsize_of(array.dtype);
  std::size_t at = out.size();
  if (array.is_text()) {
    out.resize(at + characters * 4, 0);
    for (std::uint32_t code : codes) store_unsigned(code, 4, &out[at]), at += 4;
    return out;
  }
  out.resize(at + array.values.size() * itemsize);
  for (std::size_t i = 0; i < array.values.size(); ++i, at += itemsize) {
    const double v = array.values[i];
    if (array.dtype == NpyDType::f64) {
      std::uint64_t bits;
      std::memcpy(&bits, &v, 8);
      store_unsigned(bits, 8, &out[at]);
    } else if (array.dtype == NpyDType::f32) {
      const auto f = static_cast<float>(v);  // out-of-range values become ±inf, as numpy does
      std::uint32_t bits;
      std::memcpy(&bits, &f, 4);
      store_unsigned(bits, 4, &out[at]);
    } else if (array.dtype == NpyDType::boolean) {
      out[at] = v != 0.0 ? 1 : 0;  // NaN counts as true, like numpy's astype(bool)
    } else {
      store_unsigned(encode_integer(v, array.dtype, i), itemsize, &out[at]);
    }
  }
  return out;
}

NpyArray read_npy(const std::string& path) {
  const std::vector<std::uint8_t> bytes = read_file_bytes(path);
  return parse_npy(bytes.data(), bytes.size(), path);
}

void write_npy(const std::string& path, const NpyArray& array) {
  const std::vector<std::uint8_t> bytes = serialize_npy(array);
  write_file_atomically(path, [&](const std::string& temp_path) {
    std::ofstream out(temp_path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw Error(path + ": cannot write (" + os_error_text(errno) + ")");
  });
}

}  // namespace ft
