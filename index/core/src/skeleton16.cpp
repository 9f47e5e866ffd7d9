#include "posetree/core/skeleton16.h"

namespace posetree {

int joint_index(std::string_view name) {
  for (int j = 0; j < kJointCount; ++j) {
    if (kJointNames[j] == name) return j;
  }
  return -1;
}

}  // namespace posetree
