#include "posetree/import/raw_clip.h"

namespace posetree {

int RawClip::find_joint(const std::string& joint_name) const {
  for (std::size_t j = 0; j < joint_names.size(); ++j) {
    if (joint_names[j] == joint_name) return static_cast<int>(j);
  }
  return -1;
}

}  // namespace posetree
