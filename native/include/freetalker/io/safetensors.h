// Safetensors files (the weights format of pretrained encoders such as all-MiniLM-L6-v2): an 8-byte
// little-endian header length, a JSON header naming each tensor's dtype, shape and byte range, then the
// raw little-endian data. Torch-free: the engine turns the floats into tensors.
//
//   ft::SafetensorsFile w = ft::SafetensorsFile::read("model.safetensors");
//   const ft::SafetensorsTensor& t = w.at("embeddings.word_embeddings.weight");   // shape {30522, 384}
//   std::vector<float> values = w.floats("embeddings.word_embeddings.weight");   // F32, F16, BF16 or F64
//
// A damaged file (header past the end, byte ranges outside the data or overlapping, a shape that does
// not match its byte count, an unknown dtype) fails with an ft::Error naming the file and the tensor.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace ft {

struct SafetensorsTensor {
  std::string dtype;                 // "F32", "F16", "BF16", "F64", "I64", ...
  std::vector<std::int64_t> shape;
  std::size_t begin = 0, end = 0;    // byte range inside the data section
  std::int64_t elements() const;     // product of shape (1 for a scalar)
};

class SafetensorsFile {
 public:
  static SafetensorsFile read(const std::string& path);
  static SafetensorsFile parse(std::string bytes, const std::string& label);  // `label` names errors

  const std::map<std::string, SafetensorsTensor>& tensors() const { return tensors_; }
  bool contains(const std::string& name) const { return tensors_.count(name) != 0; }
  const SafetensorsTensor& at(const std::string& name) const;  // throws naming the file and the tensor
  // A floating-point tensor's values as float32, in C order.
  std::vector<float> floats(const std::string& name) const;

 private:
  std::string label_;
  std::string bytes_;        // the whole file
  std::size_t data_start_ = 0;
  std::map<std::string, SafetensorsTensor> tensors_;
};

}  // namespace ft
