#include "served_contents.h"

#include <catch2/catch.hpp>

#include "test_support.h"

namespace posetree::test {

void add_four_exemplars(IndexContents& c) {
  const auto n = static_cast<std::int64_t>(c.codes.size() / kCodeDimension);
  c.poses.assign(static_cast<std::size_t>(n) * kPoseFloats, 0.0f);
  for (int i = 0; i < 4; ++i) c.exemplars.push_back((i * n + 3) / 4);  // in their own quarter
  for (std::int64_t f = 0; f < n; ++f)
    c.frame_cluster.push_back(static_cast<std::int32_t>(f * 4 / n));
  c.tree.leaf_count = 4;
  c.tree.node_count = 6;
  c.tree.edges = {{0, 4}, {1, 4}, {4, 5}, {2, 5}, {3, 5}};
  c.metadata_json = "{}";
}

std::shared_ptr<const daemon::ServedIndex> serve_contents(const IndexContents& contents,
                                                          const std::string& name) {
  auto sections = encode_contents(contents);
  REQUIRE(sections.ok());
  const std::string path = write_temp_file(name, "");
  REQUIRE(write_index_file(path, sections.value()).ok());
  auto loaded = daemon::ServedIndex::load(path);
  INFO((loaded.ok() ? std::string() : loaded.error().message));
  REQUIRE(loaded.ok());
  return loaded.value();
}

}  // namespace posetree::test
