// Internal to the bindings (both modules): file paths from Python. Every binding that takes a path takes
// one of the three types below, so all of them accept str and os.PathLike (pathlib.Path) and refuse bytes
// with the same words, and a missing or unreadable file is FileNotFoundError / PermissionError (through
// ft::FileError, error_translation.h) before the core is called.
//
//   m.def("read_bvh", [](const InputFile& file) { return ft::read_bvh(file.path); }, py::arg("path"));
#pragma once

#include <pybind11/pybind11.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <string>

#include "freetalker/base/error.h"
#include "freetalker/base/file_checks.h"

namespace ft::py_convert {

namespace py = pybind11;

// str, bytes or anything with __fspath__: what os.fspath takes. Bytes count so that they reach
// path_text's refusal instead of being read as something else (audio_features once took b"talk.wav"
// for a buffer of samples).
inline bool looks_like_path(const py::handle& value) {
  return PyUnicode_Check(value.ptr()) || PyBytes_Check(value.ptr()) || py::hasattr(value, "__fspath__");
}

// os.fspath(value) as the core's path text. Bytes are refused rather than decoded: the core's messages,
// the timeline JSON and the add-on all work in str, and a decoding guessed here could name another file.
inline std::string path_text(const py::handle& value) {
  const py::object text = py::reinterpret_steal<py::object>(PyOS_FSPath(value.ptr()));
  if (!text) throw py::error_already_set();
  if (!PyUnicode_Check(text.ptr()))
    throw py::type_error(py::repr(text).cast<std::string>() +
                         ": a path must be a str or os.PathLike (pathlib.Path), not bytes; decode it with os.fsdecode()");
  // Encoded as open() encodes it (file system encoding, surrogateescape), so a file name that is not
  // valid UTF-8, as os.listdir returns it, still names its file.
  const py::object encoded = py::reinterpret_steal<py::object>(PyUnicode_EncodeFSDefault(text.ptr()));
  if (!encoded) throw py::error_already_set();
  return std::string(PyBytes_AS_STRING(encoded.ptr()), static_cast<std::size_t>(PyBytes_GET_SIZE(encoded.ptr())));
}

// A file the call reads: checked by the core's own test, so the kind of failure travels as ft::FileError.
inline std::string input_file(const py::handle& value, const std::string& what) {
  std::string path = path_text(value);
  require_readable_file(path, what);
  return path;
}

// A file the call writes: its folder must exist and be writable, as open(path, "w") would require, so the
// error names the user's path and its kind rather than the writer's temporary file.
inline std::string output_file(const py::handle& value) {
  std::string path = path_text(value);
  std::filesystem::path folder = std::filesystem::path(path).parent_path();
  if (folder.empty()) folder = ".";
  std::error_code ec;
  const auto status = std::filesystem::status(folder, ec);
  if (status.type() == std::filesystem::file_type::not_found)
    throw FileError(path + ": cannot write: the folder " + folder.string() + " does not exist", FileError::Kind::not_found);
  if (!std::filesystem::is_directory(status))
    throw Error(path + ": cannot write: " + folder.string() + " is not a folder");
  const int why = ::access(folder.c_str(), W_OK) == 0 ? 0 : errno;
  if (why == EACCES || why == EPERM)
    throw FileError(path + ": cannot write into " + folder.string() + ": " + os_error_text(why),
                    FileError::Kind::permission_denied);
  return path;
}

// A path the core only names, or checks itself with its own words: a folder (base_dir), a model file
// that may be "" for the default one.
struct PathText {
  std::string path;
  static PathText from(const py::handle& value) { return {path_text(value)}; }
};

// A file the call reads (missing → FileNotFoundError, unreadable → PermissionError).
struct InputFile {
  std::string path;
  static InputFile from(const py::handle& value) { return {input_file(value, "file")}; }
};

// A file the call writes (no folder → FileNotFoundError, folder not writable → PermissionError).
struct OutputFile {
  std::string path;
  static OutputFile from(const py::handle& value) { return {output_file(value)}; }
};

}  // namespace ft::py_convert

namespace pybind11::detail {

// Shown in signatures and stubs as `str | os.PathLike`. Other types fail to load, so a wrong argument
// gets pybind11's usual TypeError listing the signature, like every other argument type.
template <typename Path>
struct path_caster {
  PYBIND11_TYPE_CASTER(Path, const_name("str | os.PathLike"));
  bool load(handle source, bool) {
    if (!ft::py_convert::looks_like_path(source)) return false;
    value = Path::from(source);
    return true;
  }
  static handle cast(const Path& path, return_value_policy, handle) { return pybind11::str(path.path).release(); }
};

template <>
struct type_caster<ft::py_convert::PathText> : path_caster<ft::py_convert::PathText> {};
template <>
struct type_caster<ft::py_convert::InputFile> : path_caster<ft::py_convert::InputFile> {};
template <>
struct type_caster<ft::py_convert::OutputFile> : path_caster<ft::py_convert::OutputFile> {};

}  // namespace pybind11::detail
