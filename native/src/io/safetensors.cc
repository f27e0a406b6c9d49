#include "freetalker/io/safetensors.h"

#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "freetalker/base/error.h"
#include "freetalker/base/file_checks.h"

namespace ft {
namespace {

std::size_t dtype_bytes(const std::string& dtype) {
  if (dtype == "F64" || dtype == "I64" || dtype == "U64") return 8;
  if (dtype == "F32" || dtype == "I32" || dtype == "U32") return 4;
  if (dtype == "F16" || dtype == "BF16" || dtype == "I16" || dtype == "U16") return 2;
  if (dtype == "I8" || dtype == "U8" || dtype == "BOOL" || dtype == "F8_E4M3" || dtype == "F8_E5M2") return 1;
  return 0;
}

std::uint64_t read_le64(const std::string& bytes) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(bytes[std::size_t(i)]);
  return v;
}

float half_to_float(std::uint16_t h) {
  const std::uint32_t sign = std::uint32_t(h & 0x8000u) << 16;
  std::uint32_t exponent = (h >> 10) & 0x1Fu, mantissa = h & 0x3FFu, bits;
  if (exponent == 0x1F) {
    bits = sign | 0x7F800000u | (mantissa << 13);  // inf / NaN
  } else if (exponent == 0) {
    if (mantissa == 0) {
      bits = sign;
    } else {  // subnormal: normalise
      int e = -1;
      do { ++e; mantissa <<= 1; } while ((mantissa & 0x400u) == 0);
      bits = sign | (std::uint32_t(127 - 15 - e) << 23) | ((mantissa & 0x3FFu) << 13);
    }
  } else {
    bits = sign | ((exponent + 127 - 15) << 23) | (mantissa << 13);
  }
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

SafetensorsTensor parse_entry(const std::string& name, const nlohmann::json& j, std::size_t data_size, const std::string& where) {
  const std::string at = where + ": tensor '" + name + "'";
  if (!j.is_object() || !j.contains("dtype") || !j.contains("shape") || !j.contains("data_offsets"))
    throw Error(at + " needs dtype, shape and data_offsets");
  SafetensorsTensor t;
  t.dtype = j.at("dtype").is_string() ? j.at("dtype").get<std::string>() : "";
  if (dtype_bytes(t.dtype) == 0) throw Error(at + ": unknown dtype '" + t.dtype + "'");
  const auto& shape = j.at("shape");
  const auto& offsets = j.at("data_offsets");
  if (!shape.is_array() || !offsets.is_array() || offsets.size() != 2) throw Error(at + ": bad shape or data_offsets");
  for (const auto& d : shape) {
    if (!d.is_number_unsigned()) throw Error(at + ": shape entries must be non-negative integers");
    t.shape.push_back(d.get<std::int64_t>());
  }
  if (!offsets[0].is_number_unsigned() || !offsets[1].is_number_unsigned()) throw Error(at + ": data_offsets must be integers");
  t.begin = offsets[0].get<std::size_t>();
  t.end = offsets[1].get<std::size_t>();
  if (t.begin > t.end || t.end > data_size) throw Error(at + ": bytes [" + std::to_string(t.begin) + ", " + std::to_string(t.end) +
                                                        ") lie outside the " + std::to_string(data_size) + "-byte data");
  const long double expected = static_cast<long double>(t.elements()) * dtype_bytes(t.dtype);
  if (expected != static_cast<long double>(t.end - t.begin))
    throw Error(at + ": shape needs " + std::to_string(static_cast<unsigned long long>(expected)) + " bytes, data_offsets give " +
                std::to_string(t.end - t.begin));
  return t;
}

}  // namespace

std::int64_t SafetensorsTensor::elements() const {
  std::int64_t n = 1;
  for (const std::int64_t d : shape) n *= d;
  return n;
}

SafetensorsFile SafetensorsFile::read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open the safetensors file (" + os_error_text(errno) + ")");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return parse(std::move(buffer).str(), path);
}

SafetensorsFile SafetensorsFile::parse(std::string bytes, const std::string& label) {
  SafetensorsFile f;
  f.label_ = label;
  if (bytes.size() < 8) throw Error(label + ": not a safetensors file (shorter than its 8-byte header length)");
  const std::uint64_t header_size = read_le64(bytes);
  if (header_size > bytes.size() - 8) throw Error(label + ": safetensors header length runs past the end of the file");
  f.data_start_ = 8 + std::size_t(header_size);
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(bytes.begin() + 8, bytes.begin() + std::ptrdiff_t(f.data_start_));
  } catch (const nlohmann::json::exception& e) {
    throw Error(label + ": safetensors header is not JSON: " + e.what());
  }
  if (!header.is_object()) throw Error(label + ": safetensors header must be a JSON object");
  const std::size_t data_size = bytes.size() - f.data_start_;
  for (const auto& [name, entry] : header.items())
    if (name != "__metadata__") f.tensors_.emplace(name, parse_entry(name, entry, data_size, label));
  f.bytes_ = std::move(bytes);
  return f;
}

const SafetensorsTensor& SafetensorsFile::at(const std::string& name) const {
  const auto found = tensors_.find(name);
  if (found == tensors_.end()) throw Error(label_ + ": no tensor '" + name + "'");
  return found->second;
}

std::vector<float> SafetensorsFile::floats(const std::string& name) const {
  const SafetensorsTensor& t = at(name);
  const char* data = bytes_.data() + data_start_ + t.begin;
  std::vector<float> out(static_cast<std::size_t>(t.elements()));
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (t.dtype == "F32") {
      std::memcpy(&out[i], data + 4 * i, 4);
    } else if (t.dtype == "F64") {
      double d;
      std::memcpy(&d, data + 8 * i, 8);
      out[i] = static_cast<float>(d);
    } else if (t.dtype == "F16" || t.dtype == "BF16") {
      std::uint16_t h;
      std::memcpy(&h, data + 2 * i, 2);
      if (t.dtype == "F16") {
        out[i] = half_to_float(h);
      } else {
        const std::uint32_t bits = std::uint32_t(h) << 16;
        std::memcpy(&out[i], &bits, 4);
      }
    } else {
      throw Error(label_ + ": tensor '" + name + "' is " + t.dtype + ", not a floating-point tensor");
    }
  }
  return out;
}

}  // namespace ft
