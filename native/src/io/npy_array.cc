// NpyArray's accessors and constructors, plus the UTF-8 and file helpers the npy/npz code shares.
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <system_error>

#include "freetalker/base/error.h"
#include "io/npy_internal.h"

namespace ft {

std::string npy_dtype_name(NpyDType dtype) {
  static const char* const names[] = {"float32", "float64", "int8",   "int16",  "int32", "int64",
                                      "uint8",   "uint16",  "uint32", "uint64", "bool",  "unicode"};
  return names[static_cast<int>(dtype)];
}

std::string describe_shape(const std::vector<std::size_t>& shape) {
  if (shape.empty()) return "scalar";
  std::string out;
  for (std::size_t i = 0; i < shape.size(); ++i) out += (i ? "×" : "") + std::to_string(shape[i]);
  return out;
}

void append_utf8(std::uint32_t code, std::string& out) {
  if (code < 0x80) {
    out += static_cast<char>(code);
  } else if (code < 0x800) {
    out += static_cast<char>(0xC0 | (code >> 6));
    out += static_cast<char>(0x80 | (code & 0x3F));
  } else if (code < 0x10000) {
    out += static_cast<char>(0xE0 | (code >> 12));
    out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (code & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (code >> 18));
    out += static_cast<char>(0x80 | ((code >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (code & 0x3F));
  }
}

std::vector<std::uint32_t> decode_utf8(const std::string& text, const std::string& what) {
  std::vector<std::uint32_t> codes;
  for (std::size_t i = 0; i < text.size();) {
    const auto lead = static_cast<unsigned char>(text[i]);
    const std::size_t length = lead < 0x80           ? 1
                               : (lead >> 5) == 0x6  ? 2
                               : (lead >> 4) == 0xE  ? 3
                               : (lead >> 3) == 0x1E ? 4
                                                     : 0;
    if (length == 0 || i + length > text.size()) throw Error(what + ": text is not valid UTF-8");
    std::uint32_t code = length == 1 ? lead : lead & (0x7F >> length);
    for (std::size_t k = 1; k < length; ++k) {
      const auto next = static_cast<unsigned char>(text[i + k]);
      if ((next & 0xC0) != 0x80) throw Error(what + ": text is not valid UTF-8");
      code = (code << 6) | (next & 0x3F);
    }
    static const std::uint32_t smallest[] = {0, 0, 0x80, 0x800, 0x10000};
    if (code < smallest[length] || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF))
      throw Error(what + ": text is not valid UTF-8");
    codes.push_back(code);
    i += length;
  }
  return codes;
}

std::size_t NpyArray::size() const {
  std::size_t count = 1;
  for (std::size_t dim : shape) count *= dim;
  return count;
}

Matrix NpyArray::matrix() const {
  if (is_text()) throw Error("NpyArray::matrix: a unicode array has no numeric values");
  if (shape.size() > 2)
    throw Error("NpyArray::matrix: array of shape " + describe_shape(shape) + " has " +
                std::to_string(shape.size()) + " dimensions, at most 2 fit a matrix");
  if (values.size() != size())
    throw Error("NpyArray::matrix: shape " + describe_shape(shape) + " but " + std::to_string(values.size()) +
                " values");
  const auto rows = static_cast<Eigen::Index>(shape.size() == 2 ? shape[0] : 1);
  const auto cols = static_cast<Eigen::Index>(shape.empty() ? 1 : shape.back());
  Matrix m(rows, cols);
  std::copy(values.begin(), values.end(), m.data());
  return m;
}

double NpyArray::scalar() const {
  if (is_text()) throw Error("NpyArray::scalar: a unicode array has no numeric value");
  if (values.size() != 1)
    throw Error("NpyArray::scalar: expected a single value, array has shape " + describe_shape(shape));
  return values[0];
}

NpyArray NpyArray::from_matrix(const Matrix& m, NpyDType dtype) {
  return from_values({static_cast<std::size_t>(m.rows()), static_cast<std::size_t>(m.cols())},
                     std::vector<double>(m.data(), m.data() + m.size()), dtype);
}

NpyArray NpyArray::from_values(std::vector<std::size_t> shape, std::vector<double> values, NpyDType dtype) {
  if (dtype == NpyDType::unicode) throw Error("NpyArray::from_values: use from_string for unicode");
  NpyArray array;
  array.shape = std::move(shape);
  array.dtype = dtype;
  array.values = std::move(values);
  if (array.values.size() != array.size())
    throw Error("NpyArray::from_values: shape " + describe_shape(array.shape) + " needs " +
                std::to_string(array.size()) + " values, got " + std::to_string(array.values.size()));
  return array;
}

NpyArray NpyArray::from_scalar(double value, NpyDType dtype) { return from_values({}, {value}, dtype); }

NpyArray NpyArray::from_string(const std::string& utf8) {
  decode_utf8(utf8, "NpyArray::from_string");  // fail here rather than at write time
  NpyArray array;
  array.dtype = NpyDType::unicode;
  array.text = utf8;
  return array;
}

std::vector<std::uint8_t> read_file_bytes(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw Error(path + ": is a directory, not a file");
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!file) throw Error(path + ": cannot open (" + std::strerror(errno) + ")");
  // Grow with what is really read, so a lying size (pipes, /proc) cannot trigger a huge allocation.
  std::vector<std::uint8_t> bytes;
  std::uint8_t chunk[1 << 16];
  std::size_t got;
  while ((got = std::fread(chunk, 1, sizeof chunk, file.get())) > 0) bytes.insert(bytes.end(), chunk, chunk + got);
  if (std::ferror(file.get())) throw Error(path + ": read error (" + std::strerror(errno) + ")");
  return bytes;
}

void write_file_atomically(const std::string& path, const std::function<void(const std::string&)>& write) {
  static std::atomic<int> counter{0};
  const std::string temp = path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  std::error_code ec;
  try {
    write(temp);
  } catch (...) {
    std::filesystem::remove(temp, ec);
    throw;
  }
  std::filesystem::rename(temp, path, ec);
  if (ec) {
    const std::string why = std::filesystem::is_directory(path) ? "it is a folder" : ec.message();  // before remove() resets ec
    std::filesystem::remove(temp, ec);
    throw Error(path + ": cannot replace the file (" + why + ")");
  }
}

}  // namespace ft
