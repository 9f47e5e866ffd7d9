// How well two clusterings of the same points agree, for sparse AP against dense.
#pragma once

#include <cstdint>
#include <vector>

namespace posetree {

// The adjusted Rand index, as scikit-learn's adjusted_rand_score (1 for identical partitions,
// about 0 for independent ones); labels are any integers naming each point's cluster.
double adjusted_rand_index(const std::vector<std::int64_t>& a, const std::vector<std::int64_t>& b);

}  // namespace posetree
