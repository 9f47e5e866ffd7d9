// posetree: the command line over posetreed's client library (human-readable output or --json).
// The commands live by family in browse_commands.cpp, search_commands.cpp and frame_commands.cpp.
#include <CLI/CLI.hpp>

#include "cli_common.h"

int main(int argc, char** argv) {
  using namespace posetree::cli;
  CLI::App app{"posetree: queries a posetreed daemon"};
  app.require_subcommand(1);
  Common common;
  app.add_option("--connect", common.endpoint, "The daemon's endpoint")->capture_default_str();
  app.add_option("--timeout-ms", common.timeout_ms, "How long to wait for a reply")
      ->capture_default_str();
  app.add_flag("--json", common.json, "Print JSON");
  int exit_code = 0;

  add_browse_commands(app, common, exit_code);
  add_search_commands(app, common, exit_code);
  add_frame_commands(app, common, exit_code);
  add_stats_command(app, common, exit_code);
  CLI11_PARSE(app, argc, argv);
  return exit_code;
}
