// Why a file cannot be read, in words a user can act on — "is a folder, not a file", "not found",
// "Permission denied" — instead of a stream's silence or a parser's complaint about an empty file.
//
//   ft::require_readable_file(path, "model file");   // throws ft::Error("talk.ftm: cannot open the model file: not found")
//   throw ft::Error(path + ": cannot write (" + ft::os_error_text(errno) + ")");
#pragma once

#include <string>

#include "freetalker/base/error.h"

namespace ft {

// An ft::Error for a file that is missing or that this process may not open. The kind lets front ends
// that have their own words for these say them (Python: FileNotFoundError, PermissionError); everything
// else about a file (a folder, damaged contents) stays a plain ft::Error.
class FileError : public Error {
 public:
  enum class Kind { not_found, permission_denied };
  FileError(const std::string& message, Kind kind) : Error(message), kind(kind) {}
  Kind kind;
};

// Throws ft::Error naming `path` and `what` unless `path` is a regular file (or a link to one) that this
// process can open for reading: a FileError when it is missing or may not be read.
void require_readable_file(const std::string& path, const std::string& what);

// strerror's text for an errno value ("No such file or directory"), thread-safe.
std::string os_error_text(int errnum);

}  // namespace ft
