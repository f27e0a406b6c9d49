// libFuzzer target for the .npy / .npz readers: any input may be rejected with ft::Error, but
// nothing may crash, leak or trip a sanitizer. Inputs that parse as npy must also survive
// serialize → parse unchanged, which checks the writer against the reader.
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "freetalker/base/error.h"
#include "freetalker/io/npy.h"

namespace {

bool same_values(const ft::NpyArray& a, const ft::NpyArray& b) {
  if (a.values.size() != b.values.size()) return false;
  for (std::size_t i = 0; i < a.values.size(); ++i) {
    const double x = a.values[i], y = b.values[i];
    if (!(x == y || (std::isnan(x) && std::isnan(y)))) return false;
  }
  return true;
}

void check_round_trip(const ft::NpyArray& array) {
  std::vector<std::uint8_t> bytes;
  try {
    bytes = ft::serialize_npy(array);  // may refuse, e.g. multi-element unicode or non-UTF-8 bytes
  } catch (const ft::Error&) {
    return;
  }
  const ft::NpyArray back = ft::parse_npy(bytes.data(), bytes.size(), "round-trip");
  if (back.dtype != array.dtype || back.shape != array.shape || back.text != array.text || !same_values(array, back))
    std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    check_round_trip(ft::parse_npy(data, size, "fuzz.npy"));
  } catch (const ft::Error&) {
  }
  try {
    ft::parse_npz(data, size, "fuzz.npz");
  } catch (const ft::Error&) {
  }
  return 0;
}
