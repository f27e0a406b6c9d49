// For fuzz targets whose format comes as two files (a skeleton and a motion): one fuzz input holds
// both, the first file, a line "=====", then the second. Without that line the whole input is offered
// as each file, so a single real file works as a seed and mutations may still find a way to split it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>

namespace ft_fuzz {

inline std::pair<std::string, std::string> two_files(const std::uint8_t* data, std::size_t size) {
  static const std::string kSeparator = "\n=====\n";
  const std::string input(reinterpret_cast<const char*>(data), size);
  const std::size_t cut = input.find(kSeparator);
  if (cut == std::string::npos) return {input, input};
  return {input.substr(0, cut + 1), input.substr(cut + kSeparator.size())};
}

}  // namespace ft_fuzz
