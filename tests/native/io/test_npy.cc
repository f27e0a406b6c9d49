// .npy / .npz reading and writing: round trips, real numpy-written files, and hostile input.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "freetalker/base/error.h"
#include "freetalker/io/npy.h"
#include "test_support.h"

namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), {});
}

// An npy 1.0 file with the given header dict text, padded like numpy, followed by `payload` bytes.
Bytes npy_with_header(const std::string& dict, std::size_t payload_bytes = 0) {
  std::string header = dict;
  header.append(63 - (10 + header.size()) % 64, ' ');
  header += '\n';
  std::string file = std::string("\x93NUMPY\x01\x00", 8) + static_cast<char>(header.size() & 0xFF) +
                     static_cast<char>(header.size() >> 8) + header + std::string(payload_bytes, '\0');
  return Bytes(file.begin(), file.end());
}

// Runs `parse` and checks it throws ft::Error whose message names the input and says `why`.
template <typename Parse>
void expect_error(Parse parse, const std::string& label, const std::string& why) {
  try {
    parse();
    ADD_FAILURE() << "no ft::Error thrown; expected one mentioning '" << why << "'";
  } catch (const ft::Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(label), std::string::npos) << message;
    EXPECT_NE(message.find(why), std::string::npos) << message;
  }
}

void expect_npy_error(const Bytes& bytes, const std::string& why) {
  expect_error([&] { ft::parse_npy(bytes.data(), bytes.size(), "bad.npy"); }, "bad.npy", why);
}

TEST(NpyRoundTrip, EveryNumericDtypeKeepsShapeAndValues) {
  using ft::NpyDType;
  const double i64_max = std::ldexp(1.0, 63), u64_max = std::ldexp(1.0, 64);  // clamp to the largest integer
  const std::vector<std::pair<NpyDType, std::vector<double>>> cases = {
      {NpyDType::f32, {0.1f, -3.5f, std::numeric_limits<float>::infinity(), 1e-40f, -0.0f, 65504.f}},
      {NpyDType::f64, {0.1, -1e300, 5e-324, std::numeric_limits<double>::infinity(), -0.0, 1.0 / 3}},
      {NpyDType::i8, {-128, 127, 0, -1, 5, 100}},
      {NpyDType::i16, {-32768, 32767, 0, -1, 300, -300}},
      {NpyDType::i32, {-2147483648.0, 2147483647.0, 0, -1, 70000, -70000}},
      {NpyDType::i64, {-i64_max, 9007199254740992.0, 0, -1, 1e15, -1e15}},
      {NpyDType::u8, {0, 255, 1, 128, 7, 200}},
      {NpyDType::u16, {0, 65535, 1, 256, 7, 40000}},
      {NpyDType::u32, {0, 4294967295.0, 1, 65536, 7, 3e9}},
      {NpyDType::u64, {0, 18446744073709549568.0, 1, 4294967296.0, 7, 1e19}},
      {NpyDType::boolean, {1, 0, 0, 1, 1, 0}},
  };
  const auto dir = ft_test::scratch_dir();
  for (const auto& [dtype, values] : cases) {
    SCOPED_TRACE(static_cast<int>(dtype));
    const ft::NpyArray original = ft::NpyArray::from_values({2, 3}, values, dtype);
    const std::string path = (dir / "a.npy").string();
    ft::write_npy(path, original);
    const ft::NpyArray back = ft::read_npy(path);
    EXPECT_EQ(back.dtype, dtype);
    EXPECT_EQ(back.shape, (std::vector<std::size_t>{2, 3}));
    ASSERT_EQ(back.values.size(), 6u);
    for (std::size_t i = 0; i < 6; ++i) {
      EXPECT_EQ(back.values[i], values[i]) << "index " << i;
      EXPECT_EQ(std::signbit(back.values[i]), std::signbit(values[i])) << "index " << i;
    }
  }
  // 2^63 and 2^64 are not representable in (u)int64; they clamp to the largest value, not wrap.
  const Bytes top = ft::serialize_npy(ft::NpyArray::from_values({2}, {i64_max, u64_max}, ft::NpyDType::u64));
  EXPECT_EQ(ft::parse_npy(top.data(), top.size(), "top").values[1], u64_max);
  const Bytes top_signed = ft::serialize_npy(ft::NpyArray::from_scalar(i64_max, ft::NpyDType::i64));
  EXPECT_EQ(Bytes(top_signed.end() - 8, top_signed.end()), (Bytes{0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x7F}));
}

TEST(NpyRoundTrip, ShapesScalarsAndText) {
  for (const auto& shape : std::vector<std::vector<std::size_t>>{{}, {4}, {0}, {2, 0}, {1, 2, 2}}) {
    std::size_t count = 1;
    for (std::size_t d : shape) count *= d;
    std::vector<double> values(count);
    for (std::size_t i = 0; i < count; ++i) values[i] = 0.5 * static_cast<double>(i);
    const Bytes bytes = ft::serialize_npy(ft::NpyArray::from_values(shape, values));
    EXPECT_EQ((bytes.size() - count * 8) % 64, 0u) << "data must start 64-byte aligned, like numpy";
    const ft::NpyArray back = ft::parse_npy(bytes.data(), bytes.size(), "shape");
    EXPECT_EQ(back.shape, shape);
    EXPECT_EQ(back.values, values);
  }
  for (const std::string& text : std::vector<std::string>{"neutral", "", "日本 ✓ 🎉", std::string("a\0b", 3)}) {
    const Bytes bytes = ft::serialize_npy(ft::NpyArray::from_string(text));
    const ft::NpyArray back = ft::parse_npy(bytes.data(), bytes.size(), "text");
    EXPECT_TRUE(back.is_text());
    EXPECT_TRUE(back.shape.empty());
    EXPECT_EQ(back.text, text);
  }
  EXPECT_THROW(ft::NpyArray::from_string("\xff\xfe"), ft::Error);  // not UTF-8
  EXPECT_THROW(ft::NpyArray::from_values({2, 2}, {1, 2, 3}), ft::Error);
  ft::NpyArray too_big = ft::NpyArray::from_values({1}, {300}, ft::NpyDType::u8);
  EXPECT_THROW(ft::serialize_npy(too_big), ft::Error);
  too_big.values = {std::nan("")};
  EXPECT_THROW(ft::serialize_npy(too_big), ft::Error);
  EXPECT_THROW(ft::serialize_npy(ft::NpyArray::from_scalar(128, ft::NpyDType::i8)), ft::Error);
  EXPECT_THROW(ft::serialize_npy(ft::NpyArray::from_scalar(-129, ft::NpyDType::i8)), ft::Error);
  EXPECT_THROW(ft::serialize_npy(ft::NpyArray::from_scalar(65536, ft::NpyDType::u16)), ft::Error);
  EXPECT_THROW(ft::serialize_npy(ft::NpyArray::from_scalar(-1, ft::NpyDType::u64)), ft::Error);
  EXPECT_THROW(ft::serialize_npy(ft::NpyArray::from_scalar(std::ldexp(1.0, 65), ft::NpyDType::u64)), ft::Error);
}

TEST(NpyArrayAccess, MatrixAndScalar) {
  const ft::NpyArray a = ft::NpyArray::from_values({2, 3}, {1, 2, 3, 4, 5, 6});
  const ft::Matrix m = a.matrix();
  ASSERT_EQ(m.rows(), 2);
  ASSERT_EQ(m.cols(), 3);
  EXPECT_EQ(m(1, 0), 4.0);
  EXPECT_EQ(ft::NpyArray::from_values({3}, {1, 2, 3}).matrix().rows(), 1);
  EXPECT_EQ(ft::NpyArray::from_scalar(2.5).matrix()(0, 0), 2.5);
  EXPECT_EQ(ft::NpyArray::from_scalar(2.5).scalar(), 2.5);
  EXPECT_EQ(ft::NpyArray::from_values({1, 1}, {7}).scalar(), 7.0);
  EXPECT_THROW(a.scalar(), ft::Error);
  EXPECT_THROW(ft::NpyArray::from_string("x").matrix(), ft::Error);
  EXPECT_EQ(ft::NpyArray::from_matrix(m, ft::NpyDType::f32).dtype, ft::NpyDType::f32);
  EXPECT_EQ(ft::NpyArray::from_matrix(m).values, a.values);
}

TEST(NpyRealFiles, HumanMl3dJointsAre3d) {
  const std::string path = ft_test::shared_path("data/humanml3d/new_joints/012314.npy");
  const ft::NpyArray joints = ft::read_npy(path);
  EXPECT_EQ(joints.dtype, ft::NpyDType::f32);
  EXPECT_EQ(joints.shape, (std::vector<std::size_t>{170, 22, 3}));
  ASSERT_EQ(joints.values.size(), 170u * 22 * 3);
  // Expected values printed by numpy 1.24: a = np.load(path); repr(a[0, 0]), a[57, 10, 1], a[169, 21]
  EXPECT_EQ(joints.values[0], 0.0);
  EXPECT_EQ(joints.values[1], static_cast<double>(0.8369993f));
  EXPECT_EQ(joints.values[(57 * 22 + 10) * 3 + 1], static_cast<double>(0.042997345f));
  EXPECT_EQ(joints.values[(169 * 22 + 21) * 3 + 2], static_cast<double>(0.32637995f));
  expect_error([&] { joints.matrix(); }, "170×22×3", "dimensions");
  // Our writer produces numpy's exact bytes for this file (same header padding, same data).
  EXPECT_EQ(ft::serialize_npy(joints), file_bytes(path));
}

TEST(NpyRealFiles, HumanMl3dFeatureVectors) {
  const ft::NpyArray vecs = ft::read_npy(ft_test::shared_path("data/humanml3d/new_joint_vecs/012314.npy"));
  const ft::Matrix m = vecs.matrix();
  ASSERT_EQ(m.rows(), 170);
  ASSERT_EQ(m.cols(), 263);
  // numpy 1.24: b = np.load(path); repr(b[0, :3]), b[100, 50], b[169, 262]
  EXPECT_EQ(m(0, 0), static_cast<double>(0.10637326f));
  EXPECT_EQ(m(0, 1), static_cast<double>(-0.0020943035f));
  EXPECT_EQ(m(0, 2), static_cast<double>(0.0016202817f));
  EXPECT_EQ(m(100, 50), static_cast<double>(1.3045062f));
  EXPECT_EQ(m(169, 262), 1.0);
}

TEST(NpzRealFiles, Beat2ClipMembers) {
  const ft::NpzFile z = ft::read_npz(ft_test::shared_path("data/beat2/2_scott_0_1_1.npz"));
  ASSERT_EQ(z.size(), 7u);
  const ft::NpyArray& betas = z.at("betas");
  EXPECT_EQ(betas.dtype, ft::NpyDType::f32);
  EXPECT_EQ(betas.shape, std::vector<std::size_t>{300});
  EXPECT_EQ(z.at("poses").shape, (std::vector<std::size_t>{1906, 165}));
  EXPECT_EQ(z.at("poses").dtype, ft::NpyDType::f32);
  EXPECT_EQ(z.at("expressions").shape, (std::vector<std::size_t>{1906, 100}));
  EXPECT_EQ(z.at("expressions").dtype, ft::NpyDType::f64);
  EXPECT_EQ(z.at("trans").shape, (std::vector<std::size_t>{1906, 3}));
  EXPECT_EQ(z.at("trans").dtype, ft::NpyDType::f64);
  EXPECT_EQ(z.at("model").text, "smplx2020");
  EXPECT_EQ(z.at("gender").text, "neutral");
  EXPECT_TRUE(z.at("gender").shape.empty());
  EXPECT_EQ(z.at("mocap_frame_rate").dtype, ft::NpyDType::i32);
  EXPECT_EQ(z.at("mocap_frame_rate").scalar(), 30.0);
  // numpy 1.24: z = np.load(path); repr(z['betas'][:3]), z['poses'][0, :2], z['poses'][1905, 164],
  // z['expressions'][10, :2], z['trans'][0], z['trans'][1905]
  EXPECT_EQ(betas.values[0], static_cast<double>(0.43769306f));
  EXPECT_EQ(betas.values[2], static_cast<double>(-0.33017907f));
  EXPECT_EQ(z.at("poses").values[0], static_cast<double>(-0.17998864f));
  EXPECT_EQ(z.at("poses").values[1], static_cast<double>(-0.046341117f));
  EXPECT_EQ(z.at("poses").values[1905 * 165 + 164], static_cast<double>(0.3928035f));
  EXPECT_EQ(z.at("expressions").values[10 * 100 + 1], 0.4532898574675556);
  EXPECT_EQ(z.at("trans").matrix().row(0), (ft::Matrix(1, 3) << 0.20079492032527924, 1.2881491985172033,
                                             -0.37112810276448704).finished());
  EXPECT_EQ(z.at("trans").values[1905 * 3 + 2], -0.23427232168614842);
}

TEST(NpyNumpyFixtures, ByteOrdersVersionsAndText) {
  const auto fixture = [](const std::string& name) { return ft::read_npy(ft_test::test_data_path("npy/" + name)); };
  // Values as written by tests/data/npy/make_fixtures.py.
  EXPECT_EQ(fixture("big_endian_f8.npy").values, (std::vector<double>{1.5, -2.25, 1e300}));
  EXPECT_EQ(fixture("big_endian_i4.npy").values, (std::vector<double>{-1, 2, 2147483647, -2147483648.0}));
  EXPECT_EQ(fixture("big_endian_u2.npy").values, (std::vector<double>{1, 65535, 258}));
  EXPECT_EQ(fixture("big_endian_unicode.npy").text, "héllo");
  EXPECT_EQ(fixture("version2.npy").values, (std::vector<double>{0, 1, 2, 3, 4, 5}));
  const ft::NpyArray v3 = fixture("version3.npy");
  EXPECT_EQ(v3.dtype, ft::NpyDType::i64);
  EXPECT_EQ(v3.shape, (std::vector<std::size_t>{3, 2}));
  EXPECT_EQ(fixture("unicode_array.npy").text, "abcde");  // elements 'ab', 'cde', concatenated
  EXPECT_EQ(fixture("unicode_array.npy").shape, std::vector<std::size_t>{2});
  EXPECT_EQ(fixture("unicode_symbols.npy").text, "日本 ✓ 🎉");
  EXPECT_EQ(fixture("bytes_gender.npy").text, "female");
  EXPECT_EQ(fixture("bool.npy").values, (std::vector<double>{1, 0, 1}));
  EXPECT_EQ(fixture("bool.npy").dtype, ft::NpyDType::boolean);
  EXPECT_EQ(fixture("scalar_f8.npy").scalar(), 0.125);
}

TEST(NpzNumpyFixtures, StoredAndDeflatedIntegerLimits) {
  for (const std::string name : {"dtypes_stored.npz", "dtypes_deflated.npz"}) {
    SCOPED_TRACE(name);
    const ft::NpzFile z = ft::read_npz(ft_test::test_data_path("npy/" + name));
    ASSERT_EQ(z.size(), 9u);
    EXPECT_EQ(npz_member(z, "i1", name).values, (std::vector<double>{-128, 0, 7, 127}));
    EXPECT_EQ(npz_member(z, "i8", name).dtype, ft::NpyDType::i64);
    EXPECT_EQ(npz_member(z, "i8", name).values[0], -std::ldexp(1.0, 63));
    EXPECT_EQ(npz_member(z, "u2", name).values, (std::vector<double>{0, 0, 7, 65535}));
    EXPECT_EQ(npz_member(z, "u4", name).values[3], 4294967295.0);
    EXPECT_EQ(npz_member(z, "u8", name).values[3], 18446744073709551615.0);
    EXPECT_EQ(npz_member(z, "f4", name).values,
              (std::vector<double>{0.1f, -3.5, std::numeric_limits<double>::infinity()}));
  }
}

TEST(NpzRoundTrip, CompressedAndStoredArchives) {
  const auto dir = ft_test::scratch_dir();
  const ft::NpzFile original = {
      {"poses", ft::NpyArray::from_values({2, 3}, {1, 2, 3, 4, 5, 6}, ft::NpyDType::f32)},
      {"gender", ft::NpyArray::from_string("neutral")},
      {"rate", ft::NpyArray::from_scalar(30, ft::NpyDType::i32)},
  };
  for (bool compress : {true, false}) {
    const std::string path = (dir / (compress ? "c.npz" : "s.npz")).string();
    ft::write_npz(path, original, compress);
    const ft::NpzFile back = ft::read_npz(path);
    ASSERT_EQ(back.size(), 3u);
    EXPECT_EQ(back.at("poses").values, original.at("poses").values);
    EXPECT_EQ(back.at("poses").dtype, ft::NpyDType::f32);
    EXPECT_EQ(back.at("gender").text, "neutral");
    EXPECT_EQ(back.at("rate").scalar(), 30.0);
  }
  // Six small arrays compress well; the stored archive must be the larger one.
  EXPECT_LT(std::filesystem::file_size(dir / "c.npz"), std::filesystem::file_size(dir / "s.npz"));
  const std::string empty = (dir / "empty.npz").string();
  ft::write_npz(empty, {});
  EXPECT_TRUE(ft::read_npz(empty).empty());
}

TEST(NpzRoundTrip, SameArraysGiveSameBytesWhateverTheClockOrSpoolTime) {
  const auto dir = ft_test::scratch_dir();
  const ft::NpyArray poses = ft::NpyArray::from_values({2, 2}, {1, 2, 3, 4}, ft::NpyDType::f32);
  const std::string spool = (dir / "poses.npy").string();
  ft::write_npy(spool, poses);
  // A spool written long ago: its mtime must not leak into the archive.
  std::filesystem::last_write_time(spool, std::filesystem::last_write_time(spool) - std::chrono::hours(24 * 400));
  const std::string from_memory = (dir / "memory.npz").string(), from_spool = (dir / "spool.npz").string();
  ft::write_npz(from_memory, {{"poses", poses}});
  ft::write_npz_from_files(from_spool, {{"poses", spool}});
  EXPECT_EQ(file_bytes(from_memory), file_bytes(from_spool));
}

TEST(NpzRoundTrip, FailedWriteLeavesOldFileAndNoTemporary) {
  const auto dir = ft_test::scratch_dir();
  const std::string path = (dir / "keep.npz").string();
  ft::write_npz(path, {{"a", ft::NpyArray::from_scalar(1)}});
  ft::NpyArray bad = ft::NpyArray::from_scalar(-1, ft::NpyDType::u8);  // does not fit uint8
  EXPECT_THROW(ft::write_npz(path, {{"a", bad}}), ft::Error);
  EXPECT_THROW(ft::write_npy((dir / "x.npy").string(), bad), ft::Error);
  EXPECT_THROW(ft::write_npz(path, {{std::string("a\0b", 3), ft::NpyArray::from_scalar(1)}}), ft::Error);
  EXPECT_EQ(ft::read_npz(path).at("a").scalar(), 1.0);
  std::size_t entries = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) ++entries, (void)entry;
  EXPECT_EQ(entries, 1u);
  EXPECT_THROW(ft::write_npy((dir / "missing-dir" / "x.npy").string(), ft::NpyArray::from_scalar(1)), ft::Error);
}

TEST(NpzMember, MissingKeyListsKeysPresent) {
  const ft::NpzFile z = {{"betas", ft::NpyArray::from_scalar(1)}, {"trans", ft::NpyArray::from_scalar(2)}};
  EXPECT_EQ(ft::npz_member(z, "trans", "clip.npz").scalar(), 2.0);
  try {
    ft::npz_member(z, "poses", "clip.npz");
    ADD_FAILURE() << "no error";
  } catch (const ft::Error& e) {
    EXPECT_STREQ(e.what(), "clip.npz: key 'poses' missing (has: betas, trans)");
  }
}

TEST(NpyMalformed, EveryBrokenInputThrowsNamingTheFile) {
  expect_npy_error({}, "empty");
  expect_npy_error({'P', 'K', 3, 4, 0, 0, 0, 0, 0, 0}, "magic");
  Bytes good = ft::serialize_npy(ft::NpyArray::from_values({4}, {1, 2, 3, 4}));
  expect_npy_error(Bytes(good.begin(), good.begin() + 9), "truncated npy header");
  expect_npy_error(Bytes(good.begin(), good.begin() + 40), "truncated npy header");
  expect_npy_error(Bytes(good.begin(), good.end() - 1), "truncated");
  Bytes version = good;
  version[6] = 4;
  expect_npy_error(version, "version 4.0");
  expect_npy_error(npy_with_header("{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000000, 1000000000000), }", 16),
                   "overflows");
  expect_npy_error(npy_with_header("{'descr': '<f8', 'fortran_order': False, 'shape': (4611686018427387904,), }", 16),
                   "truncated");
  expect_npy_error(npy_with_header("{'descr': '<f8', 'fortran_order': False, 'shape': (99999999999999999999,), }"),
                   "too large");
  expect_npy_error(npy_with_header("{'descr': '<f8', 'fortran_order': True, 'shape': (2, 2), }", 31), "truncated");
  expect_npy_error(npy_with_header("{'descr': '|O', 'fortran_order': False, 'shape': (1,), }", 8), "object");
  expect_npy_error(npy_with_header("{'descr': [('a', '<f4')], 'fortran_order': False, 'shape': (1,), }", 8),
                   "structured");
  expect_npy_error(npy_with_header("{'descr': '<c16', 'fortran_order': False, 'shape': (1,), }", 16), "'<c16'");
  expect_npy_error(npy_with_header("{'descr': '<U0', 'fortran_order': False, 'shape': (9,), }"), "'<U0'");
  expect_npy_error(npy_with_header("{'descr': '<f8', 'shape': (1,), }", 8), "keys");
  expect_npy_error(npy_with_header("{'descr': '<f8', 'fortran_order': False, 'shape': (-1,), }", 8), "non-negative");
  expect_npy_error(npy_with_header("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), 'x': 1}", 8), "'x'");
  expect_npy_error(npy_with_header("{'descr': '<U1', 'fortran_order': False, 'shape': (), }"), "truncated");
  Bytes bad_code_point = npy_with_header("{'descr': '<U1', 'fortran_order': False, 'shape': (), }", 4);
  bad_code_point.back() = 0x7F;  // 0x7F000000 is past U+10FFFF
  expect_npy_error(bad_code_point, "code point");
  expect_error([] { ft::read_npy("/nonexistent/x.npy"); }, "/nonexistent/x.npy", "cannot open");
}

TEST(NpyMalformed, TruncationMessageStatesSizes) {
  const Bytes bytes = npy_with_header("{'descr': '<f4', 'fortran_order': False, 'shape': (1000, 659), }", 12);
  try {
    ft::parse_npy(bytes.data(), bytes.size(), "x.npy");
    ADD_FAILURE() << "no error";
  } catch (const ft::Error& e) {
    EXPECT_STREQ(e.what(), "x.npy: truncated: header says 1000×659 float32 (2636000 bytes) but 12 bytes follow");
  }
}

TEST(NpyNumpyFixtures, FortranOrderIsReadTransposedIntoCOrder) {
  const auto fixture = [](const std::string& name) { return ft::read_npy(ft_test::test_data_path("npy/" + name)); };
  // np.asfortranarray(np.arange(6.0).reshape(2, 3)): the file holds 0 3 1 4 2 5; C order is 0..5.
  const ft::NpyArray two_d = fixture("fortran_order.npy");
  EXPECT_EQ(two_d.shape, (std::vector<std::size_t>{2, 3}));
  EXPECT_EQ(two_d.values, (std::vector<double>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(two_d.matrix()(1, 0), 3.0);
  // Three dimensions and big-endian float32: np.arange(24, dtype=">f4").reshape(2, 3, 4).
  const ft::NpyArray three_d = fixture("fortran_3d_be_f4.npy");
  EXPECT_EQ(three_d.dtype, ft::NpyDType::f32);
  EXPECT_EQ(three_d.shape, (std::vector<std::size_t>{2, 3, 4}));
  std::vector<double> arange(24);
  for (int i = 0; i < 24; ++i) arange[i] = i;
  EXPECT_EQ(three_d.values, arange);
  // Text elements come back in C order too: [["a", "bc"], ["def", "g"]].
  EXPECT_EQ(fixture("fortran_unicode.npy").text, "abcdefg");
}

TEST(NpyMalformed, NumpyWrittenObjectFiles) {
  const std::string object = ft_test::test_data_path("npy/object.npy");
  expect_error([&] { ft::read_npy(object); }, object, "pickled");
}

TEST(NpzMalformed, BadArchivesThrowNamingTheFile) {
  const auto parse = [](const Bytes& bytes) { return [bytes] { ft::parse_npz(bytes.data(), bytes.size(), "bad.npz"); }; };
  expect_error(parse({}), "bad.npz", "empty");
  expect_error(parse({'n', 'o', 't', ' ', 'a', ' ', 'z', 'i', 'p'}), "bad.npz", "not a valid npz");
  const std::string not_npy = ft_test::test_data_path("npy/not_npy_member.npz");
  expect_error([&] { ft::read_npz(not_npy); }, not_npy + ": poses.npy", "magic");

  // Zip-bomb guards (archives built by make_fixtures.py with hand-written zip64 size fields).
  const std::string claims_5gib = ft_test::test_data_path("npy/zip64_claims_5gib.npz");
  expect_error([&] { ft::read_npz(claims_5gib); }, claims_5gib + ": a.npy", "over 4 GiB");
  const std::string understated = ft_test::test_data_path("npy/understated_size.npz");
  expect_error([&] { ft::read_npz(understated); }, understated + ": a.npy", "past its declared 100 bytes");

  // A real archive, cut short, and one with its stored data corrupted (caught by the CRC).
  const Bytes archive = file_bytes(ft_test::test_data_path("npy/dtypes_stored.npz"));
  expect_error(parse(Bytes(archive.begin(), archive.begin() + archive.size() / 2)), "bad.npz", "not a valid npz");
  Bytes corrupt = archive;
  corrupt[200] ^= 0xFF;
  expect_error(parse(corrupt), "bad.npz", "");
}

}  // namespace
