// libFuzzer target for the BVH parser: any bytes must give a BvhFile or an ft::Error, never a crash,
// hang or sanitizer report. What parses must also write and read back identically.
//
//   build-fuzz/fuzz/fuzz_bvh -max_len=65536 -timeout=10 corpus/ tests/fuzz_corpus/bvh/
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "freetalker/base/error.h"
#include "freetalker/io/bvh.h"

namespace {

bool same_hierarchy(const ft::BvhFile& a, const ft::BvhFile& b) {
  if (a.joints.size() != b.joints.size()) return false;
  for (size_t j = 0; j < a.joints.size(); ++j) {
    const ft::BvhJoint& x = a.joints[j];
    const ft::BvhJoint& y = b.joints[j];
    if (x.name != y.name || x.parent != y.parent || x.offset != y.offset || x.channels != y.channels ||
        x.channel_offset != y.channel_offset || x.has_end_site != y.has_end_site || x.end_site != y.end_site)
      return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  ft::BvhFile bvh;
  try {
    bvh = ft::parse_bvh(text, "fuzz.bvh");
  } catch (const ft::Error&) {
    return 0;  // rejected with a message: fine
  }
  // Anything that parsed is consistent, so none of this may throw; an escaping exception aborts.
  bvh.validate();
  for (int j = 0; j < static_cast<int>(bvh.joints.size()) && bvh.num_frames() > 0; ++j) {
    bvh.local_rotation(0, j);
    bvh.local_translation(0, j);
  }
  // Forward kinematics is O(frames × joints) by nature; keep each input's work bounded.
  if (static_cast<double>(bvh.num_frames()) * static_cast<double>(bvh.joints.size()) <= 2e5)
    ft::bvh_world_positions(bvh);

  const ft::BvhFile again = ft::parse_bvh(ft::format_bvh(bvh), "fuzz-rewritten.bvh");
  if (!same_hierarchy(bvh, again) || !(again.motion == bvh.motion) || again.frame_time != bvh.frame_time) std::abort();
  return 0;
}
