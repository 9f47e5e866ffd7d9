#include "posetree/eval/cluster_agreement.h"

#include <map>
#include <utility>

namespace posetree {
namespace {

double pairs(double count) {
  return count * (count - 1) / 2;
}

}  // namespace

double adjusted_rand_index(const std::vector<std::int64_t>& a, const std::vector<std::int64_t>& b) {
  std::map<std::pair<std::int64_t, std::int64_t>, double> both;
  std::map<std::int64_t, double> in_a, in_b;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ++both[{a[i], b[i]}];
    ++in_a[a[i]];
    ++in_b[b[i]];
  }
  double same_both = 0, same_a = 0, same_b = 0;
  for (const auto& [key, c] : both) same_both += pairs(c);
  for (const auto& [key, c] : in_a) same_a += pairs(c);
  for (const auto& [key, c] : in_b) same_b += pairs(c);
  // scikit-learn's pair-confusion form: tp, fp, fn, tn over all unordered pairs.
  const double tp = same_both, fn = same_a - same_both, fp = same_b - same_both;
  const double tn = pairs(static_cast<double>(a.size())) - tp - fn - fp;
  if (fn == 0 && fp == 0) return 1.0;
  return 2.0 * (tp * tn - fn * fp) / ((tp + fn) * (fn + tn) + (tp + fp) * (fp + tn));
}

}  // namespace posetree
