#include "cli_common.h"

#include <cstdio>
#include <cstdlib>

namespace posetree::cli {

void add_curve_options(CLI::App& app, std::string& server_public, std::string& key) {
  app.add_option("--curve-server-public", server_public,
                 "The daemon's CURVE public-key file (its .pub from posetree keygen)");
  app.add_option("--curve-key", key, "This client's CURVE key-pair file (posetree keygen)");
}

std::optional<posetree::client::CurveClientKeys> curve_keys(const std::string& server_public,
                                                            const std::string& key) {
  if (server_public.empty() && key.empty()) return std::nullopt;
  if (server_public.empty() || key.empty())
    throw CLI::RuntimeError("--curve-server-public and --curve-key go together", 2);
  std::string error;
  posetree::client::CurveClientKeys keys =
      posetree::client::read_curve_client_keys(server_public, key, error);
  if (!error.empty()) throw CLI::RuntimeError(error, 2);
  return keys;
}

std::unique_ptr<Client> connect(const Common& common) {
  try {
    auto client =
        std::make_unique<Client>(common.endpoint, common.timeout_ms,
                                 curve_keys(common.curve_server_public, common.curve_key));
    client->set_attempts(common.attempts);
    return client;
  } catch (const CLI::RuntimeError& e) {
    std::fprintf(stderr, "posetree: %s\n", e.what());
    throw;
  }
}

int report_failure(const Reply& reply) {
  std::fprintf(stderr, "posetree: %s\n", reply.error().c_str());
  return reply.response() ? 1 : 2;  // 2: no reply at all
}

void print(const json& j) {
  std::printf("%s\n", j.dump(2).c_str());
}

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
  table.fps = info->fps();
  return true;
}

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

void add_filter_options(CLI::App* command, FilterArgs& args) {
  command->add_option("--tag", args.tags, "Only clips with this tag (repeat: with every one)");
  command->add_option("--not-tag", args.not_tags, "Leave out clips with this tag");
  command->add_option("--exclude", args.excluded,
                      "Leave out frames START..END-1 of a clip: CLIP:START-END");
  command
      ->add_option("--mirroring", args.mirroring,
                   "With an index built with --mirror: both, unmirrored or mirrored clips")
      ->check(CLI::IsMember({"both", "unmirrored", "mirrored"}))
      ->capture_default_str();
}

bool parse_filter(const FilterArgs& args, const ClipTable& clips,
                  posetree::client::FrameFilter& out) {
  out.include_tags = args.tags;
  out.exclude_tags = args.not_tags;
  out.mirroring = args.mirroring == "mirrored"     ? pr::Mirroring::Mirrored
                  : args.mirroring == "unmirrored" ? pr::Mirroring::Unmirrored
                                                   : pr::Mirroring::Both;
  for (const std::string& text : args.excluded) {
    const auto colon = text.rfind(':');
    const auto dash = text.rfind('-');
    char* start_end = nullptr;
    char* end_end = nullptr;
    const long clip = colon == std::string::npos ? -1 : clips.find(text.substr(0, colon));
    const long start = std::strtol(text.c_str() + colon + 1, &start_end, 10);
    const long end = dash == std::string::npos || dash < colon
                         ? -1
                         : std::strtol(text.c_str() + dash + 1, &end_end, 10);
    if (clip < 0 || start < 0 || end <= start || start_end != text.c_str() + dash ||
        *end_end != '\0') {
      std::fprintf(stderr,
                   "posetree: --exclude '%s' is not CLIP:START-END with a clip of this index\n",
                   text.c_str());
      return false;
    }
    out.excluded_ranges.emplace_back(static_cast<std::uint32_t>(clip),
                                     static_cast<std::uint32_t>(start),
                                     static_cast<std::uint32_t>(end));
  }
  return true;
}

}  // namespace posetree::cli
