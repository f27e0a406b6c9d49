// libFuzzer target for the SmartBody readers: a .sk skeleton (or a BVH one, as PNGestures ships) and
// a .skm motion, then smartbody_bvh when both parse. Any input must give results or an ft::Error, never
// a crash, hang, huge allocation, escaping std exception or sanitizer report; what smartbody_bvh makes
// must have the skeleton's joints, the motion's frames, and only finite numbers (BvhFile::validate).
//
//   build-fuzz/fuzz/fuzz_smartbody -max_len=65536 -timeout=10 corpus/ tests/fuzz_corpus/smartbody/
//
// An input is the skeleton, a line "=====", then the motion (two_files.h).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include "freetalker/base/error.h"
#include "freetalker/io/bvh.h"
#include "freetalker/io/smartbody.h"
#include "two_files.h"

namespace {

// A skeleton text starting with HIERARCHY is a BVH skeleton (read_smartbody_skeleton picks by extension).
std::optional<ft::SmartBodySkeleton> skeleton_of(const std::string& text) {
  try {
    const std::size_t first = text.find_first_not_of(" \t\r\n");
    if (first != std::string::npos && text.compare(first, 9, "HIERARCHY") == 0)
      return ft::smartbody_skeleton_from_bvh(ft::parse_bvh(text, "fuzz.bvh"), "fuzz");
    return ft::parse_smartbody_skeleton(text, "fuzz.sk");
  } catch (const ft::Error&) {
    return std::nullopt;
  }
}

std::optional<ft::SmartBodyMotion> motion_of(const std::string& text) {
  try {
    ft::SmartBodyMotion motion = ft::parse_smartbody_motion(text, "fuzz.skm");
    // What parsed is consistent: one row per kt, strictly increasing times, columns as the channels say.
    int columns = 0;
    for (const auto& c : motion.channels) {
      if (c.column != columns) std::abort();
      columns += c.type == ft::SkChannel::Quat ? 3 : 1;
    }
    if (motion.values.rows() != static_cast<long>(motion.times.size()) || motion.values.cols() != columns) std::abort();
    if (!std::is_sorted(motion.times.begin(), motion.times.end()) || !motion.values.allFinite()) std::abort();
    return motion;
  } catch (const ft::Error&) {
    return std::nullopt;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto [skeleton_text, motion_text] = ft_fuzz::two_files(data, size);
  const std::optional<ft::SmartBodySkeleton> skeleton = skeleton_of(skeleton_text);
  const std::optional<ft::SmartBodyMotion> motion = motion_of(motion_text);
  if (!skeleton || !motion) return 0;
  ft::BvhFile bvh;
  std::vector<std::string> ignored;
  try {
    bvh = ft::smartbody_bvh(*skeleton, *motion, &ignored);
  } catch (const ft::Error&) {
    return 0;  // e.g. a motion whose numbers overflow once baked
  }
  if (bvh.joints.size() != skeleton->joints.size() || bvh.num_frames() != static_cast<int>(motion->times.size()))
    std::abort();
  for (std::size_t j = 0; j < bvh.joints.size(); ++j)
    if (bvh.joints[j].name != skeleton->joints[j].name || bvh.joints[j].parent != skeleton->joints[j].parent) std::abort();
  for (const std::string& name : ignored)
    if (skeleton->index_of(name) >= 0) std::abort();
  bvh.validate();
  // Forward kinematics is O(frames × joints) by nature; keep each input's work bounded.
  if (static_cast<double>(bvh.num_frames()) * static_cast<double>(bvh.joints.size()) <= 2e5) ft::bvh_world_positions(bvh);
  return 0;
}
