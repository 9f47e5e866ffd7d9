// What every posetree command shares: the connection flags, error reporting, JSON printing, and
// clip names and CLIP:FRAME references resolved through Info.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "posetree/client/client.h"

namespace posetree::cli {

namespace pr = posetree::protocol;
using nlohmann::json;
using posetree::client::Client;
using posetree::client::Reply;

struct Common {
  std::string endpoint = pr::kDefaultEndpoint;
  int timeout_ms = 10000;
  int attempts =
      1;  // Lazy Pirate: sends of a request whose reply does not come, within the timeout
  bool json = false;
  std::string curve_server_public;  // the daemon's public-key file: CURVE when set
  std::string curve_key;            // this client's key-pair file
};

// A client for the daemon that `common` names; throws CLI::RuntimeError (exit code 2, the
// message printed) when its key files cannot be read.
std::unique_ptr<Client> connect(const Common& common);

// The CURVE options on `app` (posetree, posetree-bench): --curve-server-public, --curve-key.
void add_curve_options(CLI::App& app, std::string& server_public, std::string& key);

// The client keys those options name (nullopt: plain); throws as connect() does.
std::optional<posetree::client::CurveClientKeys> curve_keys(const std::string& server_public,
                                                            const std::string& key);

// Prints the reply's error; the exit code: 1 for an error reply, 2 for no reply at all.
int report_failure(const Reply& reply);

void print(const json& j);

// Clip names by index, from Info.
struct ClipTable {
  std::vector<std::string> names;
  std::vector<std::uint32_t> frames;
  int window = 61;
  double fps = 30;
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

// Fills `table` from the daemon's Info; on failure sets exit_code and returns false.
bool load_clips(Client& client, ClipTable& table, int& exit_code);

// "CLIP:FRAME" with CLIP a name or an index.
bool parse_frame_ref(const std::string& text, const ClipTable& clips, pr::FrameRef& out);
// Every text as CLIP:FRAME; prints the first one that is not and returns false.
bool parse_frame_refs(const std::vector<std::string>& texts, const ClipTable& clips,
                      std::vector<pr::FrameRef>& out);

// --tag, --not-tag, --exclude and --mirroring on a command that takes a filter (knn, region,
// recluster).
struct FilterArgs {
  std::vector<std::string> tags, not_tags, excluded;
  std::string mirroring = "both";
};
void add_filter_options(CLI::App* command, FilterArgs& args);
// The filter those options name; prints the first range that is not CLIP:START-END and returns
// false.
bool parse_filter(const FilterArgs& args, const ClipTable& clips,
                  posetree::client::FrameFilter& out);

// The command families, each adding its subcommands to `app` (their results go to exit_code).
void add_browse_commands(CLI::App& app, const Common& common, int& exit_code);
void add_search_commands(CLI::App& app, const Common& common, int& exit_code);
void add_frame_commands(CLI::App& app, const Common& common, int& exit_code);
void add_stats_command(CLI::App& app, const Common& common, int& exit_code);
void add_stream_command(CLI::App& app, const Common& common, int& exit_code);
void add_keygen_command(CLI::App& app, int& exit_code);

}  // namespace posetree::cli
