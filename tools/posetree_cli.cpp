// posetree: the command line over posetreed's client library (human-readable output or --json).
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "posetree/client/client.h"
#include "posetree/core/skeleton16.h"
#include "posetree/import/motion_importer.h"

namespace {

namespace pr = posetree::protocol;
using nlohmann::json;
using posetree::client::Client;
using posetree::client::Reply;

struct Common {
  std::string endpoint = pr::kDefaultEndpoint;
  int timeout_ms = 10000;
  bool json = false;
};

int report_failure(const Reply& reply) {
  std::fprintf(stderr, "posetree: %s\n", reply.error().c_str());
  return reply.response() ? 1 : 2;  // 2: no reply at all
}

void print(const json& j) {
  std::printf("%s\n", j.dump(2).c_str());
}

// Clip names by index, from Info.
struct ClipTable {
  std::vector<std::string> names;
  std::vector<std::uint32_t> frames;
  int window = 61;
  std::string name(std::uint32_t clip) const {
    return clip < names.size() ? names[clip] : "#" + std::to_string(clip);
  }
  // A clip named by its name or its index; -1 when there is none.
  long find(const std::string& text) const {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == text) return static_cast<long>(i);
    char* end = nullptr;
    const long n = std::strtol(text.c_str(), &end, 10);
    if (!text.empty() && *end == '\0' && n >= 0 && n < static_cast<long>(names.size())) return n;
    return -1;
  }
};

bool load_clips(Client& client, ClipTable& table, int& exit_code) {
  const Reply reply = client.info();
  if (!reply.ok()) {
    exit_code = report_failure(reply);
    return false;
  }
  const auto* info = reply.body<pr::InfoResponse>();
  if (info->clips()) {
    for (const pr::ClipInfo* c : *info->clips()) {
      table.names.push_back(c->name() ? c->name()->str() : "");
      table.frames.push_back(c->frame_count());
    }
  }
  table.window = static_cast<int>(info->window_frames());
  return true;
}

// "CLIP:FRAME" with CLIP a name or an index.
bool parse_frame_ref(const std::string& text, const ClipTable& clips, pr::FrameRef& out) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos) return false;
  const long clip = clips.find(text.substr(0, colon));
  char* end = nullptr;
  const long frame = std::strtol(text.c_str() + colon + 1, &end, 10);
  if (clip < 0 || *end != '\0' || frame < 0) return false;
  out = pr::FrameRef(static_cast<std::uint32_t>(clip), static_cast<std::uint32_t>(frame));
  return true;
}

bool parse_frame_refs(const std::vector<std::string>& texts, const ClipTable& clips,
                      std::vector<pr::FrameRef>& out) {
  for (const std::string& t : texts) {
    pr::FrameRef ref;
    if (!parse_frame_ref(t, clips, ref)) {
      std::fprintf(stderr, "posetree: '%s' is not CLIP:FRAME with a clip of this index\n",
                   t.c_str());
      return false;
    }
    out.push_back(ref);
  }
  return true;
}

int run_info(Client& client, const Common& common) {
  const Reply reply = client.info();
  if (!reply.ok()) return report_failure(reply);
  const auto* info = reply.body<pr::InfoResponse>();
  json clips = json::array();
  if (info->clips()) {
    for (const pr::ClipInfo* c : *info->clips())
      clips.push_back({{"name", c->name() ? c->name()->str() : ""},
                       {"source", c->source() ? c->source()->str() : ""},
                       {"first_frame", c->first_frame()},
                       {"frames", c->frame_count()}});
  }
  if (common.json) {
    print({{"protocol_version", info->protocol_version()},
           {"build_id", info->build_id() ? info->build_id()->str() : ""},
           {"frames", info->frame_count()},
           {"exemplars", info->exemplar_count()},
           {"fps", info->fps()},
           {"has_codes", info->has_codes()},
           {"window_frames", info->window_frames()},
           {"clips", clips},
           {"limits", json::parse(info->limits_json() ? info->limits_json()->str() : "{}")},
           {"metadata", json::parse(info->metadata_json() ? info->metadata_json()->str() : "{}",
                                    nullptr, false)}});
    return 0;
  }
  std::printf("build %s: %llu frames at %g fps, %u exemplars, %zu clips, codes %s, window %u\n",
              info->build_id() ? info->build_id()->c_str() : "?",
              static_cast<unsigned long long>(info->frame_count()), info->fps(),
              info->exemplar_count(), clips.size(), info->has_codes() ? "yes" : "no",
              info->window_frames());
  for (std::size_t i = 0; i < clips.size(); ++i)
    std::printf("  %3zu  %-12s %6llu frames  %s\n", i, clips[i]["name"].get<std::string>().c_str(),
                static_cast<unsigned long long>(clips[i]["frames"].get<std::uint64_t>()),
                clips[i]["source"].get<std::string>().c_str());
  return 0;
}

int run_tree(Client& client, const Common& common) {
  ClipTable clips;
  int code = 0;
  if (!load_clips(client, clips, code)) return code;
  const Reply reply = client.tree();
  if (!reply.ok()) return report_failure(reply);
  const auto* tree = reply.body<pr::TreeResponse>();
  if (common.json) {
    json edges = json::array(), leaves = json::array(), layout = json::array();
    for (const pr::Edge* e : *tree->edges()) edges.push_back({e->a(), e->b()});
    for (const pr::FrameRef* f : *tree->leaf_exemplars())
      leaves.push_back({{"clip", clips.name(f->clip())}, {"frame", f->frame()}});
    for (const pr::Point* p : *tree->layout()) layout.push_back({p->x(), p->y()});
    print({{"leaves", tree->leaf_count()},
           {"nodes", tree->node_count()},
           {"root", tree->root()},
           {"edges", edges},
           {"leaf_exemplars", leaves},
           {"layout", layout}});
    return 0;
  }
  std::printf(
      "unrooted tree: %u leaves (exemplars), %u nodes, %u edges; regions hang from node %d\n",
      tree->leaf_count(), tree->node_count(), tree->edges()->size(), tree->root());
  const std::uint32_t shown = std::min<std::uint32_t>(tree->leaf_count(), 10);
  for (std::uint32_t i = 0; i < shown; ++i) {
    const pr::FrameRef* f = tree->leaf_exemplars()->Get(i);
    const pr::Point* p = tree->layout()->Get(i);
    std::printf("  leaf %3u  %s:%u  at (%.2f, %.2f)\n", i, clips.name(f->clip()).c_str(),
                f->frame(), p->x(), p->y());
  }
  if (shown < tree->leaf_count()) std::printf("  ... (--json lists all)\n");
  return 0;
}

int run_center(Client& client, const Common& common, int exemplar) {
  const Reply reply = client.center(exemplar);
  if (!reply.ok()) return report_failure(reply);
  const auto* view = reply.body<pr::CenterViewResponse>();
  std::vector<int> ring(view->max_edge_count() + 1u, 0);
  for (const std::uint16_t d : *view->edge_counts()) ++ring[d];
  if (common.json) {
    print({{"exemplar", view->exemplar()},
           {"edge_counts",
            std::vector<std::uint16_t>(view->edge_counts()->begin(), view->edge_counts()->end())},
           {"ring_sizes", ring}});
    return 0;
  }
  std::printf("center view of exemplar %d: exemplars per ring, as edges:count\n", view->exemplar());
  int shown = 0;
  for (std::size_t d = 1; d < ring.size(); ++d) {
    if (ring[d] == 0) continue;
    std::printf("%s%zu:%d", shown % 12 == 0 ? (shown ? "\n  " : "  ") : "  ", d, ring[d]);
    ++shown;
  }
  std::printf("\n");
  return 0;
}

void print_segments(const pr::RegionResponse* region, const ClipTable& clips, bool as_json) {
  if (as_json) {
    json segments = json::array();
    for (const pr::Segment* s : *region->segments())
      segments.push_back({{"clip", clips.name(s->clip())},
                          {"start", s->start()},
                          {"end", s->end()},
                          {"centre", s->centre()}});
    print(
        {{"exemplars", std::vector<int>(region->exemplars()->begin(), region->exemplars()->end())},
         {"total_segments", region->total_segments()},
         {"total_frames", region->total_frames()},
         {"segments", segments}});
    return;
  }
  std::printf("%u exemplars, %u segments, %llu frames\n", region->exemplars()->size(),
              region->total_segments(), static_cast<unsigned long long>(region->total_frames()));
  for (const pr::Segment* s : *region->segments())
    std::printf("  %-12s frames %5u..%-5u (centre %u)\n", clips.name(s->clip()).c_str(), s->start(),
                s->end(), s->centre());
}

int run_region(Client& client, const Common& common, const std::vector<int>& nodes,
               unsigned min_length, unsigned limit) {
  ClipTable clips;
  int code = 0;
  if (!load_clips(client, clips, code)) return code;
  const Reply reply = client.region(nodes, min_length, limit);
  if (!reply.ok()) return report_failure(reply);
  print_segments(reply.body<pr::RegionResponse>(), clips, common.json);
  return 0;
}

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
};

int run_knn(Client& client, const Common& common, KnnArgs& args) {
  ClipTable clips;
  int code = 0;
  if (!load_clips(client, clips, code)) return code;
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
    for (const pr::Match* m : *knn->matches())
      matches.push_back(
          {{"clip", clips.name(m->clip())}, {"frame", m->frame()}, {"distance", m->distance()}});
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
};

int run_recluster(Client& client, const Common& common, ReclusterArgs& args) {
  ClipTable clips;
  int code = 0;
  if (!load_clips(client, clips, code)) return code;
  if (args.absolute) args.options.preference = args.preference;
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

int run_poses(Client& client, const Common& common, const std::vector<std::string>& texts) {
  ClipTable clips;
  int code = 0;
  if (!load_clips(client, clips, code)) return code;
  std::vector<pr::FrameRef> frames;
  if (!parse_frame_refs(texts, clips, frames)) return 1;
  const Reply reply = client.poses(frames);
  if (!reply.ok()) return report_failure(reply);
  const auto* positions = reply.body<pr::PosesResponse>()->positions();
  json out = json::array();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    json joints = json::object();
    for (int j = 0; j < posetree::kJointCount; ++j) {
      const std::size_t at = i * posetree::kPoseFloats + 3 * j;
      joints[std::string(posetree::kJointNames[j])] = {positions->Get(at), positions->Get(at + 1),
                                                       positions->Get(at + 2)};
    }
    out.push_back(
        {{"clip", clips.name(frames[i].clip())}, {"frame", frames[i].frame()}, {"joints", joints}});
  }
  if (common.json) {
    print(out);
    return 0;
  }
  for (const json& p : out) {
    std::printf("%s:%d\n", p["clip"].get<std::string>().c_str(), p["frame"].get<int>());
    for (const auto& [name, xyz] : p["joints"].items())
      std::printf("  %-10s % .3f % .3f % .3f\n", name.c_str(), xyz[0].get<double>(),
                  xyz[1].get<double>(), xyz[2].get<double>());
  }
  return 0;
}

int run_clip(Client& client, const Common& common, const std::string& name, unsigned start,
             unsigned count) {
  ClipTable clips;
  int code = 0;
  if (!load_clips(client, clips, code)) return code;
  const long clip = clips.find(name);
  if (clip < 0) {
    std::fprintf(stderr, "posetree: no clip '%s' in this index\n", name.c_str());
    return 1;
  }
  const Reply reply = client.clip(static_cast<std::uint32_t>(clip), start, count);
  if (!reply.ok()) return report_failure(reply);
  const auto* r = reply.body<pr::ClipResponse>();
  const std::size_t frames = r->positions()->size() / posetree::kPoseFloats;
  if (common.json) {
    print({{"clip", clips.name(r->clip())},
           {"start", r->start()},
           {"fps", r->fps()},
           {"frames", frames},
           {"positions", std::vector<float>(r->positions()->begin(), r->positions()->end())}});
    return 0;
  }
  std::printf("%s: frames %u..%zu at %g fps (%zu poses of 16 joints; --json gives them)\n",
              clips.name(r->clip()).c_str(), r->start(), r->start() + frames, r->fps(), frames);
  return 0;
}

int run_stats(Client& client, const Common& common) {
  const Reply reply = client.stats();
  if (!reply.ok()) return report_failure(reply);
  const auto* s = reply.body<pr::StatsResponse>();
  json rows = json::array();
  for (const pr::RequestStats* r : *s->requests())
    rows.push_back({{"type", r->type()->str()},
                    {"served", r->served()},
                    {"errors", r->errors()},
                    {"p50_us", r->p50_us()},
                    {"p99_us", r->p99_us()},
                    {"p999_us", r->p999_us()}});
  if (common.json) {
    print({{"uptime_s", s->uptime_s()},
           {"reloads", s->reloads()},
           {"rss_kib", s->rss_kib()},
           {"peak_rss_kib", s->peak_rss_kib()},
           {"requests", rows}});
    return 0;
  }
  std::printf(
      "up %.1f s, %llu reloads, memory %.1f MiB (peak %.1f MiB)\n  %-10s %8s %7s %9s %9s %9s\n",
      s->uptime_s(), static_cast<unsigned long long>(s->reloads()), s->rss_kib() / 1024.0,
      s->peak_rss_kib() / 1024.0, "type", "served", "errors", "p50 us", "p99 us", "p99.9 us");
  for (const json& r : rows)
    std::printf("  %-10s %8llu %7llu %9.1f %9.1f %9.1f\n", r["type"].get<std::string>().c_str(),
                r["served"].get<unsigned long long>(), r["errors"].get<unsigned long long>(),
                r["p50_us"].get<double>(), r["p99_us"].get<double>(), r["p999_us"].get<double>());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"posetree: queries a posetreed daemon"};
  app.require_subcommand(1);
  Common common;
  app.add_option("--connect", common.endpoint, "The daemon's endpoint")->capture_default_str();
  app.add_option("--timeout-ms", common.timeout_ms, "How long to wait for a reply")
      ->capture_default_str();
  app.add_flag("--json", common.json, "Print JSON");
  int exit_code = 0;
  const auto client = [&] { return std::make_unique<Client>(common.endpoint, common.timeout_ms); };

  app.add_subcommand("info", "Index metadata, counts and clips")->callback([&] {
    exit_code = run_info(*client(), common);
  });
  app.add_subcommand("tree", "The unrooted tree: nodes, edges, leaf exemplars, layout")
      ->callback([&] { exit_code = run_tree(*client(), common); });

  auto* center = app.add_subcommand("center", "Edge counts from one exemplar (the center view)");
  static int exemplar = 0;
  center->add_option("exemplar", exemplar, "Exemplar (leaf) index")->required();
  center->callback([&] { exit_code = run_center(*client(), common, exemplar); });

  auto* region = app.add_subcommand("region", "Segments whose exemplars lie below tree nodes");
  static std::vector<int> region_nodes;
  static unsigned min_length = 1, limit = 10000;
  region->add_option("nodes", region_nodes, "Tree nodes (leaves or inner nodes)")->required();
  region->add_option("--min-length", min_length, "Shortest segment, in frames");
  region->add_option("--limit", limit, "Most segments listed");
  region->callback(
      [&] { exit_code = run_region(*client(), common, region_nodes, min_length, limit); });

  auto* knn = app.add_subcommand("knn", "Nearest motions by ELS distance");
  static KnnArgs knn_args;
  auto* by_clip = knn->add_option("--clip", knn_args.clip, "Query clip (name or index)");
  auto* by_file = knn->add_option("--file", knn_args.file, "Query window from a BVH/AMC file");
  by_clip->excludes(by_file);
  knn->add_option("--frame", knn_args.frame, "Query frame (the window's centre)")->required();
  knn->add_option("-k", knn_args.options.k, "How many")->capture_default_str();
  knn->add_option("--min-gap", knn_args.options.min_gap,
                  "Frames between results of one clip (-1: one window)");
  knn->add_option("--region", knn_args.region, "Rank only frames below these tree nodes");
  knn->add_option("--motions", knn_args.motions, "Rank only these CLIP:FRAME motions");
  knn->callback([&] {
    if (knn_args.clip.empty() && knn_args.file.empty()) {
      std::fprintf(stderr, "posetree: knn needs --clip or --file\n");
      exit_code = 1;
      return;
    }
    exit_code = run_knn(*client(), common, knn_args);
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
  recluster->callback([&] { exit_code = run_recluster(*client(), common, rc); });

  auto* poses = app.add_subcommand("poses", "Joint positions of frames");
  static std::vector<std::string> pose_frames;
  poses->add_option("frames", pose_frames, "CLIP:FRAME ...")->required();
  poses->callback([&] { exit_code = run_poses(*client(), common, pose_frames); });

  auto* clip = app.add_subcommand("clip", "The frames of a clip range");
  static std::string clip_name;
  static unsigned clip_start = 0, clip_count = 0xFFFFFFFFu;
  clip->add_option("clip", clip_name, "Clip name or index")->required();
  clip->add_option("--start", clip_start, "First frame");
  clip->add_option("--count", clip_count, "Frames");
  clip->callback(
      [&] { exit_code = run_clip(*client(), common, clip_name, clip_start, clip_count); });

  app.add_subcommand("stats", "Requests served, errors, latency percentiles")->callback([&] {
    exit_code = run_stats(*client(), common);
  });
  CLI11_PARSE(app, argc, argv);
  return exit_code;
}
