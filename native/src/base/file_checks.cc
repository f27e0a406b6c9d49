#include "freetalker/base/file_checks.h"

#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <system_error>

#include "freetalker/base/error.h"

namespace ft {

std::string os_error_text(int errnum) { return std::error_code(errnum, std::generic_category()).message(); }

void require_readable_file(const std::string& path, const std::string& what) {
  const std::string head = path + ": cannot open the " + what + ": ";
  if (path.empty()) throw Error("(empty path): cannot open the " + what + ": no file was named");
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (status.type() == std::filesystem::file_type::not_found) throw FileError(head + "not found", FileError::Kind::not_found);
  if (ec == std::errc::permission_denied) throw FileError(head + ec.message(), FileError::Kind::permission_denied);
  if (ec) throw Error(head + ec.message());
  if (std::filesystem::is_directory(status)) throw Error(head + "it is a folder, not a file");
  if (::access(path.c_str(), R_OK) != 0) {
    const int why = errno;
    if (why == EACCES || why == EPERM) throw FileError(head + os_error_text(why), FileError::Kind::permission_denied);
    throw Error(head + os_error_text(why));
  }
}

}  // namespace ft
