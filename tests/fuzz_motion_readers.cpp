// libFuzzer target: the BVH, ASF and AMC parsers on arbitrary bytes must return, never crash.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "posetree/import/asf_amc_reader.h"
#include "posetree/import/bvh_reader.h"
#include "posetree/import/joint_map.h"
#include "posetree/import/pose_normalizer.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  posetree::Result<posetree::BvhFile> bvh = posetree::parse_bvh(text, "fuzz.bvh");
  if (bvh.ok() && bvh.value().frame_count * bvh.value().joints.size() < (1u << 20)) {
    const posetree::RawClip clip = posetree::bvh_to_raw_clip(bvh.value(), "fuzz.bvh");
    posetree::Result<posetree::JointMap> map = posetree::resolve_joint_map(clip, std::nullopt);
    if (map.ok()) (void)posetree::check_rest_bones(clip, map.value());
  }
  // The first half as a skeleton, the second as its motion.
  const std::string_view asf_text = text.substr(0, size / 2);
  posetree::Result<posetree::AsfSkeleton> asf = posetree::parse_asf(asf_text, "fuzz.asf");
  if (asf.ok()) (void)posetree::parse_amc(text.substr(size / 2), "fuzz.amc", asf.value(), 120);
  return 0;
}
