// bench-knn-index: an index for bench-knn from poses, clips and codes made outside the pipeline
// (make_knn_library.py and `posetree-build encode`), without AP or the tree: four exemplars
// (the first frames of four equal stretches) under a four-leaf tree, which KNN never reads.
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "posetree/build/code_lists_builder.h"
#include "posetree/build/code_quantizer.h"
#include "posetree/core/npy.h"
#include "posetree/core/pose_set.h"
#include "posetree/format/index_contents.h"

namespace {

using namespace posetree;

Status make_index(const std::string& poses_path, const std::string& clips_path,
                  const std::string& codes_path, const std::string& model_path,
                  const CodeListOptions& lists, const std::string& out) {
  Result<PoseSet> set = read_pose_set(poses_path, clips_path);
  if (!set) return set.error();
  Result<NpyArray<float>> codes = read_npy_f32(codes_path);
  if (!codes) return codes.error();
  IndexContents c;
  c.clips = set.value().clips;
  c.poses = std::move(set.value().poses);
  const std::int64_t n = static_cast<std::int64_t>(c.poses.size() / kPoseFloats);
  if (codes.value().data.size() != static_cast<std::size_t>(n) * kCodeDimension)
    return Error{codes_path + ": not " + std::to_string(n) + " x 128 codes"};
  c.codes = std::move(codes.value().data);
  constexpr int kLeaves = 4;
  for (int i = 0; i < kLeaves; ++i) c.exemplars.push_back(i * n / kLeaves);
  c.frame_cluster.resize(static_cast<std::size_t>(n));
  for (std::int64_t f = 0; f < n; ++f)
    c.frame_cluster[static_cast<std::size_t>(f)] = static_cast<std::int32_t>(f * kLeaves / n);
  c.tree.leaf_count = kLeaves;
  c.tree.node_count = 2 * kLeaves - 2;
  c.tree.edges = {{0, 4}, {1, 4}, {4, 5}, {2, 5}, {3, 5}};
  c.metadata_json = "{\"made_by\": \"bench-knn-index\"}";
  if (n >= lists.min_frames) {  // as posetree-build index does
    const auto start = std::chrono::steady_clock::now();
    c.code_lists = build_code_lists(c.codes.data(), n, c.clips, lists);
    c.quantized_codes = quantize_codes(c.codes.data(), n, c.code_lists);
    std::printf("knn lists: %zu lists, %zu runs in %.1f s\n", c.code_lists.list_start.size() - 1,
                c.code_lists.runs.size(),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  if (!model_path.empty()) {
    FILE* f = std::fopen(model_path.c_str(), "rb");
    if (f == nullptr) return Error{model_path + ": cannot open"};
    char buffer[1 << 16];
    for (std::size_t got; (got = std::fread(buffer, 1, sizeof buffer, f)) > 0;)
      c.encoder.append(buffer, got);
    std::fclose(f);
  }
  Result<std::vector<IndexSection>> sections = encode_contents(c);
  if (!sections) return sections.error();
  return write_index_file(out, sections.value());
}

}  // namespace

int main(int argc, char** argv) {
  std::string poses, clips, codes, model, out;
  CodeListOptions lists;
  CLI::App app{"bench-knn-index: an index of given poses and codes for bench-knn"};
  app.add_option("--poses", poses, "poses.npy (N x 48)")->required();
  app.add_option("--clips", clips, "clips.csv")->required();
  app.add_option("--codes", codes, "codes.npy (N x 128)")->required();
  app.add_option("--model", model, "The encoder that made the codes (stored in the index)");
  app.add_option("--out", out, "The index to write")->required();
  app.add_option("--lists-min-frames", lists.min_frames, "KNN lists from this many frames up")
      ->capture_default_str();
  app.add_option("--lists", lists.lists, "Lists (0: 2 sqrt(N))")->capture_default_str();
  app.add_option("--segment", lists.segment, "Frames a segment")->capture_default_str();
  app.add_option("--nprobe", lists.nprobe, "Lists probed at least")->capture_default_str();
  app.add_option("--min-candidates", lists.min_candidates, "Frames scored at least")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  const Status s = make_index(poses, clips, codes, model, lists, out);
  if (!s) return std::fprintf(stderr, "error: %s\n", s.error().message.c_str()), 1;
  std::printf("wrote %s\n", out.c_str());
  return 0;
}
