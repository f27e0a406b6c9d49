// libFuzzer target for the Acclaim readers: an ASF skeleton, an AMC motion read against it, then
// asf_amc_bvh when both parse. Any input must give results or an ft::Error, never a crash, hang, huge
// allocation, escaping std exception (std::stoi's out_of_range, say) or sanitizer report; what
// asf_amc_bvh makes must have one joint per bone plus the root, the motion's frames, and only finite
// numbers (BvhFile::validate).
//
//   build-fuzz/fuzz/fuzz_asf_amc -max_len=65536 -timeout=10 corpus/ tests/fuzz_corpus/asf_amc/
//
// An input is the ASF, a line "=====", then the AMC (two_files.h).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <string>

#include "freetalker/base/error.h"
#include "freetalker/io/asf_amc.h"
#include "freetalker/io/bvh.h"
#include "two_files.h"

namespace {

// In ASF file order a parent may follow its child, but every bone hangs from a bone or the root.
void check_skeleton(const ft::AsfSkeleton& asf) {
  if (asf.bones.empty() || !(asf.length > 0)) std::abort();
  for (const ft::AsfBone& bone : asf.bones)
    if (bone.parent < -1 || bone.parent >= static_cast<int>(asf.bones.size()) || bone.name.empty()) std::abort();
}

void check_motion(const ft::AsfSkeleton& asf, const ft::AmcMotion& amc) {
  const long T = amc.num_frames();
  if (T < 1 || static_cast<long>(amc.frame_numbers.size()) != T || amc.bones.size() != asf.bones.size()) std::abort();
  if (amc.root.cols() != static_cast<long>(asf.root_order.size()) || !amc.root.allFinite()) std::abort();
  for (std::size_t b = 0; b < asf.bones.size(); ++b)
    if (amc.bones[b].rows() != T || amc.bones[b].cols() != static_cast<long>(asf.bones[b].dof.size()) ||
        !amc.bones[b].allFinite())
      std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto [asf_text, amc_text] = ft_fuzz::two_files(data, size);
  std::optional<ft::AsfSkeleton> asf;
  try {
    asf = ft::parse_asf(asf_text, "fuzz.asf");
  } catch (const ft::Error&) {
    return 0;
  }
  check_skeleton(*asf);
  ft::AmcMotion amc;
  try {
    amc = ft::parse_amc(amc_text, "fuzz.amc", *asf);
  } catch (const ft::Error&) {
    return 0;
  }
  check_motion(*asf, amc);
  ft::BvhFile bvh;
  try {
    bvh = ft::asf_amc_bvh(*asf, amc, 120.0);
  } catch (const ft::Error&) {
    return 0;  // e.g. lengths that overflow once turned into metres
  }
  if (bvh.joints.size() != asf->bones.size() + 1 || bvh.num_frames() != amc.num_frames()) std::abort();
  bvh.validate();
  if (static_cast<double>(bvh.num_frames()) * static_cast<double>(bvh.joints.size()) <= 2e5) ft::bvh_world_positions(bvh);
  return 0;
}
