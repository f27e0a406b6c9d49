// Safetensors reader: dtypes converted to float, and damaged files refused with the tensor named.
#include "freetalker/io/safetensors.h"

#include <gtest/gtest.h>

#include <cstring>

#include "test_support.h"

namespace {

// A file as the format defines it: 8-byte little-endian header length, JSON header, raw data.
std::string safetensors_bytes(const std::string& header, const std::string& data) {
  std::string out(8, '\0');
  const std::uint64_t n = header.size();
  for (int i = 0; i < 8; ++i) out[std::size_t(i)] = char((n >> (8 * i)) & 0xFF);
  return out + header + data;
}

std::string f32_bytes(std::initializer_list<float> values) {
  std::string out;
  for (float v : values) out.append(reinterpret_cast<const char*>(&v), 4);
  return out;
}

TEST(Safetensors, ReadsF32F16AndBf16AsFloats) {
  // F16 1.0 = 0x3C00, -2.0 = 0xC000; BF16 1.5 = 0x3FC0.
  const std::string data = f32_bytes({1.f, 2.f, 3.f, 4.f, 5.f, 6.f}) + std::string("\x00\x3c\x00\xc0", 4) + std::string("\xc0\x3f", 2);
  const std::string header = R"({"__metadata__":{"format":"pt"},)"
                             R"("w":{"dtype":"F32","shape":[2,3],"data_offsets":[0,24]},)"
                             R"("h":{"dtype":"F16","shape":[2],"data_offsets":[24,28]},)"
                             R"("b":{"dtype":"BF16","shape":[],"data_offsets":[28,30]}})";
  const ft::SafetensorsFile f = ft::SafetensorsFile::parse(safetensors_bytes(header, data), "t.safetensors");
  EXPECT_EQ(f.tensors().size(), 3u);
  EXPECT_EQ(f.at("w").shape, (std::vector<std::int64_t>{2, 3}));
  EXPECT_EQ(f.floats("w"), (std::vector<float>{1.f, 2.f, 3.f, 4.f, 5.f, 6.f}));
  EXPECT_EQ(f.floats("h"), (std::vector<float>{1.f, -2.f}));
  EXPECT_EQ(f.floats("b"), (std::vector<float>{1.5f}));
}

TEST(Safetensors, DamagedFilesNameTheFileAndTheTensor) {
  const std::string data = f32_bytes({1.f, 2.f});
  auto parse = [&](const std::string& header) { ft::SafetensorsFile::parse(safetensors_bytes(header, data), "bad.safetensors"); };
  ft_test::expect_error([&] { parse(R"({"w":{"dtype":"F32","shape":[3],"data_offsets":[0,8]}})"); }, "'w': shape needs 12 bytes");
  ft_test::expect_error([&] { parse(R"({"w":{"dtype":"F32","shape":[4],"data_offsets":[0,16]}})"); }, "outside");
  ft_test::expect_error([&] { parse(R"({"w":{"dtype":"Q4","shape":[2],"data_offsets":[0,8]}})"); }, "unknown dtype 'Q4'");
  ft_test::expect_error([&] { parse(R"({"w":)"); }, "not JSON");
  ft_test::expect_error([] { ft::SafetensorsFile::parse("abc", "short.safetensors"); }, "short.safetensors");
  std::string huge = safetensors_bytes("{}", "");
  huge[0] = char(0xFF);
  ft_test::expect_error([&] { ft::SafetensorsFile::parse(huge, "long.safetensors"); }, "past the end");
  const ft::SafetensorsFile ok =
      ft::SafetensorsFile::parse(safetensors_bytes(R"({"i":{"dtype":"I32","shape":[2],"data_offsets":[0,8]}})", data), "ok");
  ft_test::expect_error([&] { ok.floats("i"); }, "not a floating-point tensor");
  ft_test::expect_error([&] { ok.at("nope"); }, "no tensor 'nope'");
}

}  // namespace
