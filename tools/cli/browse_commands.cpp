// posetree info, tree, center, region and stats: what the index holds and how the daemon fares.
#include <cstdio>
#include <optional>

#include "cli_common.h"

namespace posetree::cli {
namespace {

// A tree of the hierarchy from --level and --node (level 0: the top tree).
struct TreeChoice {
  unsigned level = 0;
  unsigned node = 0;
  std::optional<pr::TreeRef> ref() const {
    if (level == 0) return std::nullopt;
    return pr::TreeRef(level, node);
  }
};

void add_tree_choice(CLI::App* command, TreeChoice& choice) {
  command->add_option("--level", choice.level,
                      "With --node: the tree of exemplar NODE of level LEVEL (1 and up), over the "
                      "members it owns one level down; default: the top tree");
  command->add_option("--node", choice.node, "The exemplar of --level whose tree is meant");
}

int run_info(Client& client, const Common& common) {
  const Reply reply = client.info();
  if (!reply.ok()) return report_failure(reply);
  const auto* info = reply.body<pr::InfoResponse>();
  json clips = json::array();
  if (info->clips()) {
    for (const pr::ClipInfo* c : *info->clips()) {
      std::vector<std::string> tags;
      if (c->tags())
        for (const auto* t : *c->tags()) tags.push_back(t->str());
      clips.push_back({{"name", c->name() ? c->name()->str() : ""},
                       {"source", c->source() ? c->source()->str() : ""},
                       {"first_frame", c->first_frame()},
                       {"frames", c->frame_count()},
                       {"tags", tags},
                       {"mirrored", c->mirrored()},
                       {"mirror", c->mirror()}});
    }
  }
  std::vector<std::string> tags;
  if (info->tags())
    for (const auto* t : *info->tags()) tags.push_back(t->str());
  if (common.json) {
    print({{"protocol_version", info->protocol_version()},
           {"build_id", info->build_id() ? info->build_id()->str() : ""},
           {"frames", info->frame_count()},
           {"exemplars", info->exemplar_count()},
           {"fps", info->fps()},
           {"has_codes", info->has_codes()},
           {"window_frames", info->window_frames()},
           {"level_exemplars", info->level_exemplars()
                                   ? std::vector<std::uint32_t>(info->level_exemplars()->begin(),
                                                                info->level_exemplars()->end())
                                   : std::vector<std::uint32_t>{info->exemplar_count()}},
           {"clips", clips},
           {"tags", tags},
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
  if (info->level_exemplars() && info->level_exemplars()->size() > 1) {
    std::printf("levels (exemplars, level 0 first):");
    for (const std::uint32_t n : *info->level_exemplars()) std::printf(" %u", n);
    std::printf("\n");
  }
  if (!tags.empty()) {
    std::printf("tags:");
    for (const std::string& t : tags) std::printf(" %s", t.c_str());
    std::printf("\n");
  }
  for (std::size_t i = 0; i < clips.size(); ++i) {
    std::string clip_tags;
    for (const json& t : clips[i]["tags"]) clip_tags += " [" + t.get<std::string>() + "]";
    if (clips[i]["mirrored"].get<bool>()) clip_tags += " (mirror)";
    std::printf("  %3zu  %-12s %6llu frames  %s%s\n", i,
                clips[i]["name"].get<std::string>().c_str(),
                static_cast<unsigned long long>(clips[i]["frames"].get<std::uint64_t>()),
                clips[i]["source"].get<std::string>().c_str(), clip_tags.c_str());
  }
  return 0;
}

int run_tree(Client& client, const Common& common, const TreeChoice& choice) {
  ClipTable clips;
  int code = 0;
  if (!load_clips(client, clips, code)) return code;
  const Reply reply = client.tree(choice.ref());
  if (!reply.ok()) return report_failure(reply);
  const auto* tree = reply.body<pr::TreeResponse>();
  if (common.json) {
    json edges = json::array(), leaves = json::array(), layout = json::array();
    for (const pr::Edge* e : *tree->edges()) edges.push_back({e->a(), e->b()});
    for (const pr::FrameRef* f : *tree->leaf_exemplars())
      leaves.push_back({{"clip", clips.name(f->clip())}, {"frame", f->frame()}});
    for (const pr::Point* p : *tree->layout()) layout.push_back({p->x(), p->y()});
    const auto list = [](const auto* v) {
      return v ? json(std::vector<std::uint64_t>(v->begin(), v->end())) : json::array();
    };
    print({{"leaves", tree->leaf_count()},
           {"nodes", tree->node_count()},
           {"root", tree->root()},
           {"edges", edges},
           {"leaf_exemplars", leaves},
           {"layout", layout},
           {"leaf_level", tree->leaf_level()},
           {"leaf_nodes", list(tree->leaf_nodes())},
           {"leaf_members", list(tree->leaf_members())},
           {"leaf_frames", list(tree->leaf_frames())}});
    return 0;
  }
  std::printf(
      "unrooted tree: %u leaves (exemplars of level %u), %u nodes, %u edges; regions hang from "
      "node %d\n",
      tree->leaf_count(), tree->leaf_level(), tree->node_count(), tree->edges()->size(),
      tree->root());
  const std::uint32_t shown = std::min<std::uint32_t>(tree->leaf_count(), 10);
  for (std::uint32_t i = 0; i < shown; ++i) {
    const pr::FrameRef* f = tree->leaf_exemplars()->Get(i);
    const pr::Point* p = tree->layout()->Get(i);
    std::printf("  leaf %3u  %s:%u  at (%.2f, %.2f)", i, clips.name(f->clip()).c_str(), f->frame(),
                p->x(), p->y());
    if (tree->leaf_nodes() && tree->leaf_frames() && tree->leaf_members())
      std::printf("  exemplar %u, %llu frames below, %u members (--level %u --node %u)",
                  tree->leaf_nodes()->Get(i),
                  static_cast<unsigned long long>(tree->leaf_frames()->Get(i)),
                  tree->leaf_members()->Get(i), tree->leaf_level(), tree->leaf_nodes()->Get(i));
    std::printf("\n");
  }
  if (shown < tree->leaf_count()) std::printf("  ... (--json lists all)\n");
  return 0;
}

int run_center(Client& client, const Common& common, int exemplar, const TreeChoice& choice) {
  const Reply reply = client.center(exemplar, choice.ref());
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
         {"leaves", region->leaves()
                        ? std::vector<int>(region->leaves()->begin(), region->leaves()->end())
                        : std::vector<int>{}},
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
               unsigned min_length, unsigned limit, const TreeChoice& choice,
               const FilterArgs& filter_args) {
  ClipTable clips;
  int code = 0;
  if (!load_clips(client, clips, code)) return code;
  posetree::client::FrameFilter filter;
  if (!parse_filter(filter_args, clips, filter)) return 1;
  const Reply reply = client.region(nodes, min_length, limit, choice.ref(), filter);
  if (!reply.ok()) return report_failure(reply);
  print_segments(reply.body<pr::RegionResponse>(), clips, common.json);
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
           {"busy", s->busy()},
           {"expired", s->expired()},
           {"dropped_replies", s->dropped_replies()},
           {"reload_refused", s->reload_refused()},
           {"detached_copies", s->detached_copies()},
           {"connections", s->connections()},
           {"refused_connections", s->refused_connections()},
           {"refused_auth", s->refused_auth()},
           {"queued_reply_bytes", s->queued_reply_bytes()},
           {"refused_reply_bytes", s->refused_reply_bytes()},
           {"disconnected_peers", s->disconnected_peers()},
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
  std::printf(
      "  busy %llu, expired %llu, dropped replies %llu, reloads refused %llu, in-place "
      "overwrites survived %llu\n",
      static_cast<unsigned long long>(s->busy()), static_cast<unsigned long long>(s->expired()),
      static_cast<unsigned long long>(s->dropped_replies()),
      static_cast<unsigned long long>(s->reload_refused()),
      static_cast<unsigned long long>(s->detached_copies()));
  std::printf(
      "  connections %llu (refused %llu, keys refused %llu, disconnected for not reading %llu), "
      "unsent reply bytes %llu (replies refused for bytes %llu)\n",
      static_cast<unsigned long long>(s->connections()),
      static_cast<unsigned long long>(s->refused_connections()),
      static_cast<unsigned long long>(s->refused_auth()),
      static_cast<unsigned long long>(s->disconnected_peers()),
      static_cast<unsigned long long>(s->queued_reply_bytes()),
      static_cast<unsigned long long>(s->refused_reply_bytes()));
  return 0;
}

}  // namespace

void add_browse_commands(CLI::App& app, const Common& common, int& exit_code) {
  app.add_subcommand("info", "Index metadata, counts and clips")->callback([&] {
    exit_code = run_info(*connect(common), common);
  });
  static TreeChoice tree_choice, center_choice, region_choice;
  auto* tree =
      app.add_subcommand("tree", "The unrooted tree: nodes, edges, leaf exemplars, layout");
  add_tree_choice(tree, tree_choice);
  tree->callback([&] { exit_code = run_tree(*connect(common), common, tree_choice); });

  auto* center = app.add_subcommand("center", "Edge counts from one exemplar (the center view)");
  static int exemplar = 0;
  center->add_option("exemplar", exemplar, "Exemplar (leaf) index")->required();
  add_tree_choice(center, center_choice);
  center->callback(
      [&] { exit_code = run_center(*connect(common), common, exemplar, center_choice); });

  auto* region = app.add_subcommand("region", "Segments whose exemplars lie below tree nodes");
  static std::vector<int> region_nodes;
  static unsigned min_length = 1, limit = 10000;
  region->add_option("nodes", region_nodes, "Tree nodes (leaves or inner nodes)")->required();
  region->add_option("--min-length", min_length, "Shortest segment, in frames");
  region->add_option("--limit", limit, "Most segments listed");
  add_tree_choice(region, region_choice);
  static FilterArgs region_filter;
  add_filter_options(region, region_filter);
  region->callback([&] {
    exit_code = run_region(*connect(common), common, region_nodes, min_length, limit, region_choice,
                           region_filter);
  });
}

void add_stats_command(CLI::App& app, const Common& common, int& exit_code) {
  app.add_subcommand("stats", "Requests served, errors, latency percentiles")->callback([&] {
    exit_code = run_stats(*connect(common), common);
  });
}

}  // namespace posetree::cli
