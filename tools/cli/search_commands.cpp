// posetree knn and recluster: nearest motions by ELS distance, and AP over chosen motions.
#include <cstdio>

#include "cli_common.h"
#include "posetree/core/skeleton16.h"
#include "posetree/import/motion_importer.h"

namespace posetree::cli {
namespace {

// The window of `frames` frames centred on `centre` of a motion file, ends padded by repetition.
bool window_from_file(const std::string& path, int centre, int frames, std::vector<float>& out) {
  posetree::Result<posetree::ImportedClip> clip = posetree::import_clip(path, {});
  if (!clip) {
    std::fprintf(stderr, "posetree: %s\n", clip.error().message.c_str());
    return false;
  }
  const std::vector<float>& poses = clip.value().poses;
  const int count = static_cast<int>(poses.size() / posetree::kPoseFloats);
  if (centre < 0 || centre >= count) {
    std::fprintf(stderr, "posetree: %s has %d frames at 30 fps; --frame %d is outside\n",
                 path.c_str(), count, centre);
    return false;
  }
  for (int t = centre - frames / 2; t <= centre + frames / 2; ++t) {
    const int f = std::clamp(t, 0, count - 1);
    out.insert(out.end(), poses.begin() + f * posetree::kPoseFloats,
               poses.begin() + (f + 1) * posetree::kPoseFloats);
  }
  return true;
}

struct KnnArgs {
  std::string clip, file;
  int frame = 0;
  posetree::client::KnnOptions options;
  std::vector<int> region;
  std::vector<std::string> motions;
  FilterArgs filter;
};

int run_knn(Client& client, const Common& common, KnnArgs& args) {
  ClipTable clips;
  int code = 0;
  if (!load_clips(client, clips, code)) return code;
  if (!parse_filter(args.filter, clips, args.options.filter)) return 1;
  if (!args.region.empty()) {
    args.options.scope = pr::Scope::Region;
    args.options.region_nodes = args.region;
  }
  if (!args.motions.empty()) {
    args.options.scope = pr::Scope::Motions;
    if (!parse_frame_refs(args.motions, clips, args.options.motions)) return 1;
  }
  Reply reply = Reply::failure("");
  if (!args.file.empty()) {
    std::vector<float> window;
    if (!window_from_file(args.file, args.frame, clips.window, window)) return 1;
    reply = client.knn_window(window, 30.0f, args.options);
  } else {
    const long clip = clips.find(args.clip);
    if (clip < 0) {
      std::fprintf(stderr, "posetree: no clip '%s' in this index (see `posetree info`)\n",
                   args.clip.c_str());
      return 1;
    }
    reply = client.knn_frame(
        pr::FrameRef(static_cast<std::uint32_t>(clip), static_cast<std::uint32_t>(args.frame)),
        args.options);
  }
  if (!reply.ok()) return report_failure(reply);
  const auto* knn = reply.body<pr::KnnResponse>();
  if (common.json) {
    json matches = json::array();
    for (std::uint32_t i = 0; i < knn->matches()->size(); ++i) {
      const pr::Match* m = knn->matches()->Get(i);
      matches.push_back({{"clip", clips.name(m->clip())},
                         {"frame", m->frame()},
                         {"distance", m->distance()},
                         {"mirrored", knn->mirrored() && knn->mirrored()->Get(i)}});
    }
    print({{"candidates", knn->candidates()}, {"matches", matches}});
    return 0;
  }
  std::printf("%u nearest of %llu frames (ELS distance)\n", knn->matches()->size(),
              static_cast<unsigned long long>(knn->candidates()));
  int rank = 1;
  for (const pr::Match* m : *knn->matches())
    std::printf("  %2d  %-12s frame %5u  %.4f\n", rank++, clips.name(m->clip()).c_str(), m->frame(),
                m->distance());
  return 0;
}

struct ReclusterArgs {
  std::vector<int> region;
  std::vector<std::string> motions;
  posetree::client::ReclusterOptions options;
  double preference = 0;
  bool absolute = false;
  FilterArgs filter;
};

int run_recluster(Client& client, const Common& common, ReclusterArgs& args) {
  ClipTable clips;
  int code = 0;
  if (!load_clips(client, clips, code)) return code;
  if (args.absolute) args.options.preference = args.preference;
  if (!parse_filter(args.filter, clips, args.options.filter)) return 1;
  Reply reply = Reply::failure("");
  if (!args.motions.empty()) {
    std::vector<pr::FrameRef> motions;
    if (!parse_frame_refs(args.motions, clips, motions)) return 1;
    reply = client.recluster_motions(motions, args.options);
  } else {
    reply = client.recluster_region(args.region, args.options);
  }
  if (!reply.ok()) return report_failure(reply);
  const auto* r = reply.body<pr::ReclusterResponse>();
  const auto motion_json = [&](std::uint32_t i) {
    const pr::FrameRef* f = r->motions()->Get(i);
    return json{{"clip", clips.name(f->clip())}, {"frame", f->frame()}};
  };
  if (common.json) {
    json clusters = json::array();
    for (const pr::Cluster* c : *r->clusters()) {
      json members = json::array();
      for (const std::uint32_t m : *c->members()) members.push_back(motion_json(m));
      clusters.push_back({{"exemplar", motion_json(c->exemplar())}, {"members", members}});
    }
    print({{"motions", r->motions()->size()},
           {"iterations", r->iterations()},
           {"converged", r->converged()},
           {"preference", r->preference()},
           {"clusters", clusters}});
    return 0;
  }
  std::printf("%u motions -> %u clusters (%u iterations, %s, preference %.4g)\n",
              r->motions()->size(), r->clusters()->size(), r->iterations(),
              r->converged() ? "converged" : "not converged", r->preference());
  for (const pr::Cluster* c : *r->clusters()) {
    const pr::FrameRef* e = r->motions()->Get(c->exemplar());
    std::printf("  exemplar %s:%u  %u members\n", clips.name(e->clip()).c_str(), e->frame(),
                c->members()->size());
  }
  return 0;
}

}  // namespace

void add_search_commands(CLI::App& app, const Common& common, int& exit_code) {
  auto* knn = app.add_subcommand("knn", "Nearest motions by ELS distance");
  static KnnArgs knn_args;
  auto* by_clip = knn->add_option("--clip", knn_args.clip, "Query clip (name or index)");
  auto* by_file = knn->add_option("--file", knn_args.file, "Query window from a BVH/AMC file");
  by_clip->excludes(by_file);
  knn->add_option("--frame", knn_args.frame, "Query frame (the window's centre)")->required();
  knn->add_option("-k", knn_args.options.k, "How many")->capture_default_str();
  knn->add_option("--min-gap", knn_args.options.min_gap,
                  "Frames between results of one clip (-1: one window)");
  knn->add_flag("--exact", knn_args.options.exact,
                "Scan every code even where the index has KNN's lists");
  knn->add_option("--region", knn_args.region, "Rank only frames below these tree nodes");
  knn->add_option("--motions", knn_args.motions, "Rank only these CLIP:FRAME motions");
  add_filter_options(knn, knn_args.filter);
  knn->callback([&] {
    if (knn_args.clip.empty() && knn_args.file.empty()) {
      std::fprintf(stderr, "posetree: knn needs --clip or --file\n");
      exit_code = 1;
      return;
    }
    exit_code = run_knn(*connect(common), common, knn_args);
  });

  auto* recluster = app.add_subcommand("recluster", "Affinity Propagation over motions");
  static ReclusterArgs rc;
  recluster->add_option("--region", rc.region, "Cluster the segments below these tree nodes");
  recluster->add_option("--motions", rc.motions, "Cluster these CLIP:FRAME motions");
  recluster->add_option("--preference-factor", rc.options.preference_factor,
                        "Preference as a factor of the median similarity");
  recluster->add_option("--preference", rc.preference, "Absolute preference")
      ->each([&](const std::string&) { rc.absolute = true; });
  recluster->add_option("--damping", rc.options.damping, "AP damping");
  recluster->add_option("--min-length", rc.options.min_length, "Shortest region segment");
  add_filter_options(recluster, rc.filter);
  recluster->callback([&] { exit_code = run_recluster(*connect(common), common, rc); });
}

}  // namespace posetree::cli
