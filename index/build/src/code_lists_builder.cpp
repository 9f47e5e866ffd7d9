#include "posetree/build/code_lists_builder.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Dense>

namespace posetree {
namespace {

constexpr int kDimension = 128;
using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct Segment {
  std::int64_t first = 0;
  std::int64_t count = 0;
};

std::vector<Segment> cut_segments(std::int64_t frames, const std::vector<ClipRecord>& clips,
                                  int length) {
  std::vector<Segment> out;
  for (const ClipRecord& c : clips) {
    for (std::int64_t f = c.first_frame; f < c.first_frame + c.frame_count; f += length)
      out.push_back({f, std::min<std::int64_t>(length, c.first_frame + c.frame_count - f)});
  }
  if (clips.empty()) {  // no clip table: cut the frames as one run
    for (std::int64_t f = 0; f < frames; f += length)
      out.push_back({f, std::min<std::int64_t>(length, frames - f)});
  }
  return out;
}

// The nearest centroid of every row of `points`, in blocks so the distance matrix stays small.
std::vector<int> assign(const Matrix& points, const Matrix& centroids) {
  const Eigen::VectorXf norms = centroids.rowwise().squaredNorm();
  std::vector<int> label(static_cast<std::size_t>(points.rows()));
  constexpr Eigen::Index kBlock = 2048;
  for (Eigen::Index at = 0; at < points.rows(); at += kBlock) {
    const Eigen::Index rows = std::min(kBlock, points.rows() - at);
    Matrix d = -2.0f * (points.middleRows(at, rows) * centroids.transpose());
    d.rowwise() += norms.transpose();
    for (Eigen::Index r = 0; r < rows; ++r) {
      Eigen::Index best = 0;
      d.row(r).minCoeff(&best);
      label[static_cast<std::size_t>(at + r)] = static_cast<int>(best);
    }
  }
  return label;
}

// Lloyd's k-means from `lists` distinct sample points; an emptied cell restarts at a random point.
Matrix kmeans(const Matrix& points, int lists, int iterations, std::mt19937_64& rng) {
  std::vector<Eigen::Index> order(static_cast<std::size_t>(points.rows()));
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<Eigen::Index>(i);
  std::shuffle(order.begin(), order.end(), rng);
  Matrix centroids(lists, kDimension);
  for (int l = 0; l < lists; ++l) centroids.row(l) = points.row(order[static_cast<std::size_t>(l)]);
  for (int it = 0; it < iterations; ++it) {
    const std::vector<int> label = assign(points, centroids);
    Matrix sum = Matrix::Zero(lists, kDimension);
    std::vector<int> count(static_cast<std::size_t>(lists), 0);
    for (Eigen::Index i = 0; i < points.rows(); ++i) {
      sum.row(label[static_cast<std::size_t>(i)]) += points.row(i);
      ++count[static_cast<std::size_t>(label[static_cast<std::size_t>(i)])];
    }
    for (int l = 0; l < lists; ++l) {
      const int n = count[static_cast<std::size_t>(l)];
      if (n > 0) {
        centroids.row(l) = sum.row(l) / static_cast<float>(n);
      } else {
        const auto pick = std::uniform_int_distribution<Eigen::Index>(0, points.rows() - 1)(rng);
        centroids.row(l) = points.row(pick);
      }
    }
  }
  return centroids;
}

}  // namespace

CodeLists build_code_lists(const float* codes, std::int64_t frames,
                           const std::vector<ClipRecord>& clips, const CodeListOptions& o) {
  const std::vector<Segment> segments = cut_segments(frames, clips, std::max(o.segment, 1));
  const auto s = static_cast<Eigen::Index>(segments.size());
  Matrix means = Matrix::Zero(s, kDimension);
  for (Eigen::Index i = 0; i < s; ++i) {
    const Segment& g = segments[static_cast<std::size_t>(i)];
    for (std::int64_t f = g.first; f < g.first + g.count; ++f)
      means.row(i) += Eigen::Map<const Eigen::RowVectorXf>(codes + f * kDimension, kDimension);
    means.row(i) /= static_cast<float>(g.count);
  }
  const int wanted = o.lists > 0 ? o.lists : static_cast<int>(2 * std::sqrt(double(frames)));
  const int lists = static_cast<int>(std::clamp<Eigen::Index>(wanted, 1, s));
  std::mt19937_64 rng(o.seed);
  const Eigen::Index sample = std::min<Eigen::Index>(s, Eigen::Index{64} * lists);
  Matrix drawn(sample, kDimension);
  for (Eigen::Index i = 0; i < sample; ++i) drawn.row(i) = means.row(i * s / sample);
  const Matrix centroids = kmeans(drawn, lists, o.iterations, rng);
  const std::vector<int> label = assign(means, centroids);

  // Each list's segments in frame order, adjacent ones merged into one run.
  std::vector<std::vector<std::size_t>> members(static_cast<std::size_t>(lists));
  for (std::size_t i = 0; i < segments.size(); ++i)
    members[static_cast<std::size_t>(label[i])].push_back(i);
  CodeLists out;
  out.frames = frames;
  out.nprobe = std::min<std::uint32_t>(o.nprobe, static_cast<std::uint32_t>(lists));
  out.min_candidates = static_cast<std::uint32_t>(std::min<std::int64_t>(o.min_candidates, frames));
  out.list_start.push_back(0);
  for (const std::vector<std::size_t>& list : members) {
    if (list.empty()) continue;  // an empty cell is no list
    Eigen::RowVectorXf sum = Eigen::RowVectorXf::Zero(kDimension);
    std::int64_t count = 0;
    for (const std::size_t i : list) {
      const Segment& g = segments[i];
      if (!out.runs.empty() && out.list_start.back() < out.runs.size() &&
          std::int64_t{out.runs.back().first} + out.runs.back().count == g.first) {
        out.runs.back().count += static_cast<std::uint32_t>(g.count);
      } else {
        out.runs.push_back(
            {static_cast<std::uint32_t>(g.first), static_cast<std::uint32_t>(g.count)});
      }
      for (std::int64_t f = g.first; f < g.first + g.count; ++f)
        sum += Eigen::Map<const Eigen::RowVectorXf>(codes + f * kDimension, kDimension);
      count += g.count;
    }
    sum /= static_cast<float>(count);  // the list's centroid: the mean of its frames' codes
    out.centroids.insert(out.centroids.end(), sum.data(), sum.data() + kDimension);
    out.list_start.push_back(static_cast<std::uint32_t>(out.runs.size()));
  }
  out.nprobe =
      std::min<std::uint32_t>(out.nprobe, static_cast<std::uint32_t>(out.list_start.size() - 1));
  return out;
}

}  // namespace posetree
