#include "stage_cache.h"

#include <cstdio>

#include "posetree/core/atomic_file.h"
#include "posetree/core/npy.h"

namespace posetree::build_detail {

namespace {

constexpr std::size_t kLargestEntry = std::size_t{1} << 32;

std::string checksum_text(const std::string& bytes) {
  char text[16];
  std::snprintf(text, sizeof text, "%08x\n", crc32(bytes.data(), bytes.size()));
  return text;
}

}  // namespace

bool cache_entry_intact(const std::string& path) {
  const Result<std::string> bytes = read_binary_file(path, kLargestEntry);
  const Result<std::string> sidecar = read_binary_file(path + ".crc32", 64);
  return bytes && sidecar && sidecar.value() == checksum_text(bytes.value());
}

Status seal_cache_entry(const std::string& path) {
  const Result<std::string> bytes = read_binary_file(path, kLargestEntry);
  if (!bytes) return bytes.error();
  return write_file_atomically(path + ".crc32", checksum_text(bytes.value()));
}

std::string build_identity(const IndexContents& c, const std::string& parameters) {
  const auto crc_of = [](const auto& values) {
    return crc32(values.data(), values.size() * sizeof(values[0]));
  };
  const std::string tags = c.clip_tags.empty() ? std::string() : encode_clip_tags(c.clip_tags);
  const std::string mirrors =
      c.clip_mirrors.empty() ? std::string() : encode_clip_mirrors(c.clip_mirrors);
  char text[64];
  std::snprintf(text, sizeof text, "%08x%08x%08x%08x%08x%08x", crc_of(c.poses), crc_of(c.codes),
                crc_of(c.exemplars), crc_of(tags), crc_of(mirrors), crc_of(parameters));
  return text;
}

std::vector<float> exemplar_poses(const IndexContents& c) {
  std::vector<float> poses;
  poses.reserve(c.exemplars.size() * kPoseFloats);
  for (std::int64_t f : c.exemplars)
    poses.insert(poses.end(), &c.poses[f * kPoseFloats], &c.poses[f * kPoseFloats] + kPoseFloats);
  return poses;
}

QuartetOptions quartet_options(const BuildOptions& a) {
  QuartetOptions o;
  o.neighbours = a.neighbours;
  o.ratio = a.ratio;
  o.decay = a.decay;
  o.max_per_type = a.max_quartets / kFeatureTypeCount;
  o.seed = a.seed;
  return o;
}

std::optional<UnrootedTree> read_cached_tree(const std::string& path, int leaves) {
  Result<NpyArray<std::int64_t>> hit = read_npy_i64(path);
  if (!hit || hit.value().shape.size() != 2 || hit.value().shape[1] != 2) return std::nullopt;
  UnrootedTree tree;
  tree.leaf_count = leaves;
  tree.node_count = leaves == 2 ? 2 : 2 * leaves - 2;
  const std::vector<std::int64_t>& e = hit.value().data;
  for (std::size_t i = 0; i + 1 < e.size(); i += 2) {
    if (e[i] < 0 || e[i] >= tree.node_count || e[i + 1] < 0 || e[i + 1] >= tree.node_count)
      return std::nullopt;
    tree.edges.push_back({static_cast<int>(e[i]), static_cast<int>(e[i + 1])});
  }
  if (!validate_tree(tree)) return std::nullopt;
  return tree;
}

Status write_cached_tree(const std::string& path, const UnrootedTree& tree) {
  std::vector<std::int64_t> edges;
  for (const auto& e : tree.edges) edges.insert(edges.end(), {e[0], e[1]});
  return write_npy_i64(path, {static_cast<std::int64_t>(tree.edges.size()), 2}, edges.data());
}

}  // namespace posetree::build_detail
