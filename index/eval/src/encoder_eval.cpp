// The encoder evaluation's measures: windows chosen and labelled, Spearman between ELS and DTW
// distances, recall and precision by action label, a window encoded (inputs: encoder_eval_inputs).
#include "posetree/eval/encoder_eval.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "posetree/encoder/codes.h"
#include "posetree/encoder/dtw.h"

namespace posetree::encoder_eval {

std::vector<Window> choose_windows(const PoseSet& set, int count, int context) {
  std::vector<Window> all;
  for (std::size_t c = 0; c < set.clips.size(); ++c) {
    const ClipRecord& clip = set.clips[c];
    for (std::int64_t t = context; t + context < clip.frame_count; ++t) {
      all.push_back({static_cast<int>(c), clip.first_frame + t, t, {}});
    }
  }
  if (count <= 0 || static_cast<std::size_t>(count) >= all.size()) return all;
  std::vector<Window> chosen;
  const double m = static_cast<double>(all.size());
  for (int i = 0; i < count; ++i) {
    chosen.push_back(all[static_cast<std::size_t>((i + 0.5) * m / count)]);
  }
  return chosen;
}

void label_windows(const PoseSet& set,
                   const std::map<std::string, std::vector<ActionRange>>& actions,
                   const std::map<std::string, std::string>& descriptions,
                   std::vector<Window>& windows) {
  for (Window& w : windows) {
    const std::string& take = set.clips[w.clip].name;
    w.labels.clear();
    if (auto it = actions.find(take); it != actions.end()) {
      for (const ActionRange& r : it->second) {
        if (w.local_centre >= r.first && w.local_centre <= r.last &&
            std::find(w.labels.begin(), w.labels.end(), r.action) == w.labels.end()) {
          w.labels.push_back(r.action);
        }
      }
    }
    if (w.labels.empty()) {
      if (auto it = descriptions.find(take); it != descriptions.end())
        w.labels.push_back(it->second);
    }
    std::sort(w.labels.begin(), w.labels.end());
  }
}

namespace {

std::vector<double> average_ranks(const std::vector<double>& x) {
  std::vector<std::size_t> order(x.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  std::vector<double> rank(x.size());
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i + 1;
    while (j < order.size() && x[order[j]] == x[order[i]]) ++j;
    const double r = 0.5 * static_cast<double>(i + j - 1) + 1.0;  // 1-based average
    for (std::size_t k = i; k < j; ++k) rank[order[k]] = r;
    i = j;
  }
  return rank;
}

}  // namespace

double spearman(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size() || a.size() < 2) return std::nan("");
  const std::vector<double> ra = average_ranks(a);
  const std::vector<double> rb = average_ranks(b);
  const double mean = 0.5 * static_cast<double>(a.size() + 1);
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (ra[i] - mean) * (rb[i] - mean);
    saa += (ra[i] - mean) * (ra[i] - mean);
    sbb += (rb[i] - mean) * (rb[i] - mean);
  }
  if (saa == 0 || sbb == 0) return std::nan("");
  return sab / std::sqrt(saa * sbb);
}

std::vector<double> upper_triangle(const std::vector<double>& matrix, int n) {
  std::vector<double> out;
  out.reserve(static_cast<std::size_t>(n) * (n - 1) / 2);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) out.push_back(matrix[static_cast<std::size_t>(i) * n + j]);
  }
  return out;
}

std::vector<double> els_matrix(const std::vector<float>& codes, int code_dim,
                               const std::vector<Window>& windows) {
  const std::size_t n = windows.size();
  std::vector<double> d(n * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const float* a = codes.data() + windows[i].centre * code_dim;
    for (std::size_t j = i + 1; j < n; ++j) {
      const float* b = codes.data() + windows[j].centre * code_dim;
      double s = 0;
      for (int k = 0; k < code_dim; ++k) {
        const double e = static_cast<double>(a[k]) - b[k];
        s += e * e;
      }
      d[i * n + j] = d[j * n + i] = std::sqrt(s);
    }
  }
  return d;
}

Result<std::vector<double>> dtw_matrix(const PoseSet& set, const std::vector<Window>& windows,
                                       int context, int threads) {
  std::vector<encoder::PoseWindow> w;
  for (const Window& x : windows) {
    w.push_back({set.poses.data() + (x.centre - context) * kPoseFloats, 2 * context + 1});
  }
  return encoder::dtw_distance_matrix(w, kPoseFloats, -1, threads);
}

namespace {

bool share_label(const Window& a, const Window& b) {
  for (const std::string& x : a.labels) {
    if (std::find(b.labels.begin(), b.labels.end(), x) != b.labels.end()) return true;
  }
  return false;
}

}  // namespace

RecallPrecision recall_precision(const std::vector<double>& distances,
                                 const std::vector<Window>& windows, bool same_clip,
                                 const std::vector<double>& levels) {
  RecallPrecision out;
  out.recall = levels;
  out.precision.assign(levels.size(), 0.0);
  const std::size_t n = windows.size();
  std::vector<std::size_t> candidates;
  std::vector<double> hit_precision;
  double ap_sum = 0;
  for (std::size_t q = 0; q < n; ++q) {
    candidates.clear();
    std::size_t relevant = 0;
    for (std::size_t j = 0; j < n; ++j) {
      if (j == q || (!same_clip && windows[j].clip == windows[q].clip)) continue;
      candidates.push_back(j);
      if (share_label(windows[q], windows[j])) ++relevant;
    }
    if (relevant == 0) continue;
    const double* row = distances.data() + q * n;
    std::sort(candidates.begin(), candidates.end(), [&](std::size_t a, std::size_t b) {
      return row[a] < row[b] || (row[a] == row[b] && a < b);
    });
    hit_precision.clear();
    for (std::size_t rank = 0; rank < candidates.size(); ++rank) {
      if (share_label(windows[q], windows[candidates[rank]])) {
        hit_precision.push_back(static_cast<double>(hit_precision.size() + 1) / (rank + 1));
      }
    }
    // Interpolated: the best precision among hits h (1-based) with h / relevant >= level.
    std::vector<double> best_from(hit_precision.size() + 1, 0.0);
    for (std::size_t h = hit_precision.size(); h-- > 0;) {
      best_from[h] = std::max(best_from[h + 1], hit_precision[h]);
    }
    for (std::size_t l = 0; l < levels.size(); ++l) {
      const double need = levels[l] * static_cast<double>(relevant);
      std::size_t h = static_cast<std::size_t>(std::ceil(need - 1e-9));  // hits needed
      h = h == 0 ? 0 : h - 1;                                            // 0-based hit index
      out.precision[l] += h < hit_precision.size() ? best_from[h] : 0.0;
    }
    ap_sum += std::accumulate(hit_precision.begin(), hit_precision.end(), 0.0) /
              static_cast<double>(relevant);
    ++out.queries;
  }
  if (out.queries > 0) {
    for (double& p : out.precision) p /= out.queries;
    out.mean_average_precision = ap_sum / out.queries;
  }
  return out;
}

Result<std::vector<float>> encode_window(const encoder::EncoderModel<float>& model,
                                         const PoseSet& set, const Window& window, int context) {
  const int frames = 2 * context + 1;
  const int c = model.config.code_dim;
  std::vector<float> codes(static_cast<std::size_t>(frames) * c);
  encoder::EncodeWorkspace tape;
  Status s =
      encoder::encode_stretch(model, set.poses.data() + (window.centre - context) * kPoseFloats,
                              frames, codes.data(), tape);
  if (!s) return s.error();
  return std::vector<float>(codes.begin() + static_cast<std::ptrdiff_t>(context) * c,
                            codes.begin() + static_cast<std::ptrdiff_t>(context + 1) * c);
}

}  // namespace posetree::encoder_eval
