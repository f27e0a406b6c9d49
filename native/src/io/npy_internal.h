// Helpers shared by npy.cc, npy_array.cc and npz.cc (not part of the public API).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "freetalker/io/npy.h"

namespace ft {

void append_utf8(std::uint32_t code, std::string& out);
// Strict decoding (no overlong forms, surrogates or code points past U+10FFFF); `what` labels errors.
std::vector<std::uint32_t> decode_utf8(const std::string& text, const std::string& what);

std::vector<std::uint8_t> read_file_bytes(const std::string& path);
// Calls write(temp_path) for a temporary file beside `path`, then renames it over `path`, so readers
// see either the old file or the complete new one. The temporary is removed if anything throws.
void write_file_atomically(const std::string& path, const std::function<void(const std::string&)>& write);

}  // namespace ft
