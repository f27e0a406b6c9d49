// NumPy .npy and .npz files (float32/float64, signed/unsigned ints, bool, unicode; either byte order;
// C order, and Fortran order read transposed into C order; files are written little-endian, C order).
//
//   ft::NpyArray a = ft::read_npy("feats.npy");            // shape {T, 659}, values as double
//   ft::Matrix m = a.matrix();                             // 2-D view (1-D becomes 1×N)
//   ft::write_npy("out.npy", ft::NpyArray::from_matrix(m, ft::NpyDType::f32));
//
//   ft::NpzFile z = ft::read_npz("clip.npz");              // every member, by key without ".npy"
//   const ft::NpyArray& poses = z.at("poses");             // throws ft::Error naming file and key
//   ft::write_npz("out.npz", {{"poses", poses}, {"gender", ft::NpyArray::from_string("neutral")}});
//
// Hostile input (wrong magic, absurd shapes, truncated data, bad zip, pickled objects)
// fails with an ft::Error naming the file; nothing is allocated beyond what the file really holds.
#pragma once

#include <cstdint>
#include <fstream>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "freetalker/base/types.h"

namespace ft {

enum class NpyDType { f32, f64, i8, i16, i32, i64, u8, u16, u32, u64, boolean, unicode };

struct NpyArray {
  std::vector<std::size_t> shape;  // {} for a 0-d scalar
  NpyDType dtype = NpyDType::f64;  // what the file holds (values below are converted)
  std::vector<double> values;      // numeric data in C order (empty for unicode)
  std::string text;                // unicode scalar or the concatenation of a unicode array

  std::size_t size() const;        // product of shape (1 for a scalar)
  Matrix matrix() const;           // 2-D → rows×cols; 1-D → 1×N; 0-d → 1×1; more dims → error
  double scalar() const;           // the single value of a 0-d or 1-element array
  bool is_text() const { return dtype == NpyDType::unicode; }

  static NpyArray from_matrix(const Matrix& m, NpyDType dtype = NpyDType::f64);
  static NpyArray from_values(std::vector<std::size_t> shape, std::vector<double> values,
                              NpyDType dtype = NpyDType::f64);
  static NpyArray from_scalar(double value, NpyDType dtype = NpyDType::f64);
  static NpyArray from_string(const std::string& utf8);  // 0-d '<U' array
};

using NpzFile = std::map<std::string, NpyArray>;

NpyArray read_npy(const std::string& path);
void write_npy(const std::string& path, const NpyArray& array);
// In-memory forms (used by the npz code and the fuzzers); `name` labels error messages.
NpyArray parse_npy(const std::uint8_t* data, std::size_t size, const std::string& name);
std::vector<std::uint8_t> serialize_npy(const NpyArray& array);

NpzFile read_npz(const std::string& path);
NpzFile parse_npz(const std::uint8_t* data, std::size_t size, const std::string& name);
void write_npz(const std::string& path, const NpzFile& members, bool compress = true);

// Outputs too long to hold in memory: an .npy written a block of rows at a time (the shape declared up
// front; close() checks that exactly shape[0] rows came), and an .npz made from .npy files on disk
// (libzip reads each while it writes the archive, so memory stays at one buffer).
//
//   ft::NpyStreamWriter joints("joints.npy", ft::NpyDType::f32, {frames, 55, 3});
//   joints.append(ft::NpyArray::from_values({n, 55, 3}, values, ft::NpyDType::f32));  // … in order
//   joints.close();
//   ft::write_npz_from_files("out.npz", {{"joints", "joints.npy"}, …});
class NpyStreamWriter {
 public:
  NpyStreamWriter(const std::string& path, NpyDType dtype, std::vector<std::size_t> shape);
  void append(const NpyArray& rows);  // rows.shape = {n, shape[1..]}, same dtype
  void close();

 private:
  std::string path_;
  NpyDType dtype_;
  std::vector<std::size_t> shape_;
  std::size_t rows_ = 0;
  std::ofstream out_;
};
void write_npz_from_files(const std::string& path, const std::vector<std::pair<std::string, std::string>>& key_and_npy,
                          bool compress = true);

std::string npy_dtype_name(NpyDType dtype);                       // numpy's names: "float32", "uint8", "bool"; "unicode"
std::string describe_shape(const std::vector<std::size_t>& shape);  // "170×22×3", "scalar"

// Lookup with a clear message: "<file>: key 'poses' missing (has: betas, trans)".
const NpyArray& npz_member(const NpzFile& file, const std::string& key, const std::string& file_label);

}  // namespace ft
