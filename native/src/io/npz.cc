// NumPy .npz archives: a zip of "<key>.npy" members (np.savez stores them, np.savez_compressed deflates).
//
// Archives are opened from memory so that files and fuzz inputs take the same path. Members are
// inflated in bounded chunks and stop at their declared size, so a zip bomb costs at most what the
// archive claims — and claims over 4 GiB are refused outright.
#include <zip.h>

#include <cstdio>
#include <functional>
#include <memory>

#include "freetalker/base/error.h"
#include "freetalker/base/file_checks.h"
#include "io/npy_internal.h"

namespace ft {
namespace {

constexpr std::uint64_t kMaxMemberBytes = std::uint64_t{4} << 30;
constexpr std::size_t kChunkBytes = 1 << 16;

using ArchivePtr = std::unique_ptr<zip_t, void (*)(zip_t*)>;
using MemberPtr = std::unique_ptr<zip_file_t, int (*)(zip_file_t*)>;

std::string strip_npy_suffix(const std::string& member) {
  const std::string suffix = ".npy";
  if (member.size() >= suffix.size() && member.compare(member.size() - suffix.size(), suffix.size(), suffix) == 0)
    return member.substr(0, member.size() - suffix.size());
  return member;  // numpy also keys such members by their full name
}

std::vector<std::uint8_t> inflate_member(zip_t* archive, zip_uint64_t index, const zip_stat_t& stat,
                                         const std::string& label) {
  if (stat.size > kMaxMemberBytes)
    throw Error(label + ": member claims " + std::to_string(stat.size) + " bytes uncompressed (over 4 GiB), refusing");
  MemberPtr member(zip_fopen_index(archive, index, 0), &zip_fclose);
  if (!member) throw Error(label + ": cannot open member (" + zip_strerror(archive) + ")");
  std::vector<std::uint8_t> bytes;
  std::vector<std::uint8_t> chunk(kChunkBytes);
  while (true) {
    const zip_int64_t got = zip_fread(member.get(), chunk.data(), chunk.size());
    if (got < 0) throw Error(label + ": corrupt member (" + zip_file_strerror(member.get()) + ")");
    if (got == 0) break;
    if (bytes.size() + static_cast<std::uint64_t>(got) > stat.size)
      throw Error(label + ": member inflates past its declared " + std::to_string(stat.size) + " bytes");
    bytes.insert(bytes.end(), chunk.begin(), chunk.begin() + got);
  }
  if (bytes.size() != stat.size)
    throw Error(label + ": member holds " + std::to_string(bytes.size()) + " bytes, declared " +
                std::to_string(stat.size));
  return bytes;
}

// libzip writes nothing at all for an archive without members; numpy writes this end record.
void write_empty_zip(const std::string& temp_path) {
  static const std::uint8_t end_of_central_directory[22] = {0x50, 0x4B, 0x05, 0x06};
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(temp_path.c_str(), "wb"), &std::fclose);
  if (!file || std::fwrite(end_of_central_directory, 1, sizeof end_of_central_directory, file.get()) != 22)
    throw Error(temp_path + ": cannot write (" + os_error_text(errno) + ")");
  if (std::fclose(file.release()) != 0) throw Error(temp_path + ": cannot write (" + os_error_text(errno) + ")");
}

}  // namespace

NpzFile parse_npz(const std::uint8_t* data, std::size_t size, const std::string& name) {
  if (size == 0) throw Error(name + ": empty file, not an npz archive");
  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* source = zip_source_buffer_create(data, size, 0, &error);
  if (!source) {
    const std::string why = zip_error_strerror(&error);
    zip_error_fini(&error);
    throw Error(name + ": cannot read npz (" + why + ")");
  }
  zip_t* opened = zip_open_from_source(source, ZIP_RDONLY | ZIP_CHECKCONS, &error);
  if (!opened) {
    zip_source_free(source);  // on failure the source still belongs to us
    const std::string why = zip_error_strerror(&error);
    zip_error_fini(&error);
    throw Error(name + ": not a valid npz (zip) archive (" + why + ")");
  }
  zip_error_fini(&error);
  ArchivePtr archive(opened, &zip_discard);

  NpzFile members;
  const zip_int64_t count = zip_get_num_entries(archive.get(), 0);
  for (zip_int64_t i = 0; i < count; ++i) {
    const auto index = static_cast<zip_uint64_t>(i);
    zip_stat_t stat;
    zip_stat_init(&stat);
    if (zip_stat_index(archive.get(), index, 0, &stat) != 0 || !(stat.valid & ZIP_STAT_NAME) ||
        !(stat.valid & ZIP_STAT_SIZE))
      throw Error(name + ": cannot read member " + std::to_string(i) + " (" + zip_strerror(archive.get()) + ")");
    const std::string member_name = stat.name;
    const std::string label = name + ": " + member_name;
    const std::vector<std::uint8_t> bytes = inflate_member(archive.get(), index, stat, label);
    const std::string key = strip_npy_suffix(member_name);
    if (members.count(key)) throw Error(label + ": key '" + key + "' appears twice");
    members.emplace(key, parse_npy(bytes.data(), bytes.size(), label));
  }
  return members;
}

NpzFile read_npz(const std::string& path) {
  const std::vector<std::uint8_t> bytes = read_file_bytes(path);
  return parse_npz(bytes.data(), bytes.size(), path);
}

namespace {

// Every member is stamped 1980-01-01 00:00, the first instant a zip can name (DOS date: day 1, month 1,
// year 0 counted from 1980; the hour field is 0), whatever the time zone.
constexpr zip_uint16_t kMemberDosDate = (1 << 5) | 1;
constexpr zip_uint16_t kMemberDosTime = 0;
constexpr zip_uint32_t kMemberUnixMode = 0100644;  // a regular file, rw-r--r--, whatever the umask

// A zip archive at temp_path whose members come from `source_of(archive, i)`, written by zip_close
// (which reads the sources then); `path` labels errors.
using MemberSource = std::function<zip_source_t*(zip_t*, std::size_t)>;
void write_zip(const std::string& path, const std::string& temp_path, const std::vector<std::string>& member_names,
               const MemberSource& source_of, bool compress) {
  if (member_names.empty()) return write_empty_zip(temp_path);
  int code = 0;
  zip_t* raw = zip_open(temp_path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &code);
  if (!raw) {
    zip_error_t error;
    zip_error_init_with_code(&error, code);
    const std::string why = zip_error_strerror(&error);
    zip_error_fini(&error);
    throw Error(path + ": cannot create npz (" + why + ")");
  }
  ArchivePtr archive(raw, &zip_discard);
  for (std::size_t i = 0; i < member_names.size(); ++i) {
    zip_source_t* source = source_of(archive.get(), i);
    const zip_int64_t index = source ? zip_file_add(archive.get(), member_names[i].c_str(), source, ZIP_FL_ENC_UTF_8) : -1;
    if (index < 0) {
      if (source) zip_source_free(source);
      throw Error(path + ": cannot add '" + member_names[i] + "' (" + zip_strerror(archive.get()) + ")");
    }
    const auto member = static_cast<zip_uint64_t>(index);
    if (zip_set_file_compression(archive.get(), member, compress ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 0) != 0)
      throw Error(path + ": cannot set compression (" + zip_strerror(archive.get()) + ")");
    // Same arrays, same bytes: left alone, each member carries the clock (or a spool file's mtime and
    // mode), so two writes of one motion differ whenever a second ticks between them.
    if (zip_file_set_dostime(archive.get(), member, kMemberDosTime, kMemberDosDate, 0) != 0 ||
        zip_file_set_external_attributes(archive.get(), member, 0, ZIP_OPSYS_UNIX, kMemberUnixMode << 16) != 0)
      throw Error(path + ": cannot stamp '" + member_names[i] + "' (" + zip_strerror(archive.get()) + ")");
  }
  if (zip_close(archive.get()) != 0) throw Error(path + ": cannot write npz (" + zip_strerror(archive.get()) + ")");
  archive.release();
}

}  // namespace

void write_npz(const std::string& path, const NpzFile& members, bool compress) {
  // Serialize everything first: a value that cannot be written must fail before the disk is touched.
  std::vector<std::string> names;
  std::vector<std::vector<std::uint8_t>> blobs;
  for (const auto& [key, array] : members) {
    if (key.find('\0') != std::string::npos) throw Error(path + ": npz keys cannot contain NUL characters");
    try {
      blobs.push_back(serialize_npy(array));
    } catch (const Error& e) {
      throw Error(path + ": key '" + key + "': " + e.what());
    }
    names.push_back(key + ".npy");
  }
  write_file_atomically(path, [&](const std::string& temp_path) {
    write_zip(path, temp_path, names, [&](zip_t* archive, std::size_t i) {
      return zip_source_buffer(archive, blobs[i].data(), blobs[i].size(), 0);  // read by zip_close, still alive
    }, compress);
  });
}

void write_npz_from_files(const std::string& path, const std::vector<std::pair<std::string, std::string>>& key_and_npy,
                          bool compress) {
  std::vector<std::string> names;
  for (const auto& member : key_and_npy) names.push_back(member.first + ".npy");
  write_file_atomically(path, [&](const std::string& temp_path) {
    write_zip(path, temp_path, names, [&](zip_t* archive, std::size_t i) {
      return zip_source_file(archive, key_and_npy[i].second.c_str(), 0, -1);  // -1: to the end
    }, compress);
  });
}

const NpyArray& npz_member(const NpzFile& file, const std::string& key, const std::string& file_label) {
  const auto found = file.find(key);
  if (found != file.end()) return found->second;
  std::string keys;
  for (const auto& entry : file) keys += (keys.empty() ? "" : ", ") + entry.first;
  throw Error(file_label + ": key '" + key + "' missing (has: " + (keys.empty() ? "nothing" : keys) + ")");
}

}  // namespace ft
