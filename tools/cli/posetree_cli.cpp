// posetree: the command line over posetreed's client library (human-readable output or --json).
// The commands live by family in browse_commands.cpp, search_commands.cpp and frame_commands.cpp.
#include <CLI/CLI.hpp>

#include "cli_common.h"

int main(int argc, char** argv) {
  using namespace posetree::cli;
  CLI::App app{"posetree: queries a posetreed daemon"};
  app.require_subcommand(1);
  // The global options may follow the command too ("posetree knn ... --json"), as every
  // posetree-build command takes its options: each command passes options it lacks to the app.
  app.fallthrough();
  app.footer(
      "Examples (global options go before or after the command):\n"
      "  posetree info\n"
      "  posetree knn --clip 01_01 --frame 40 -k 5 --json\n"
      "  posetree --connect tcp://127.0.0.1:5730 --timeout-ms 2000 tree\n"
      "  posetree --connect tcp://broker:5730 --attempts 3 info\n"
      "  posetree center 12\n"
      "  posetree region 3 17 --min-length 10\n"
      "  posetree knn --file take.bvh --frame 100 --min-gap 30\n"
      "  posetree recluster --motions 01_01:40 02_03:100 07_01:12\n"
      "  posetree poses 01_01:40 --json\n"
      "  posetree clip 01_01 --start 0 --count 120 --json\n"
      "  posetree stats\n"
      "  posetree knn --clip 01_01 --frame 40 --tag walk --not-tag NG --exclude 02_01:0-300\n"
      "  posetree stream --file take.bvh --rate 120 --every 4\n"
      "  posetree keygen --out studio-client\n"
      "  posetree --connect tcp://pose-server:5730 --curve-server-public server.pub "
      "--curve-key studio-client.key info");
  Common common;
  app.add_option("--connect", common.endpoint, "The daemon's endpoint")->capture_default_str();
  app.add_option("--timeout-ms", common.timeout_ms, "How long to wait for a reply")
      ->capture_default_str();
  app.add_option("--attempts", common.attempts,
                 "Sends of a request whose reply does not come, sharing --timeout-ms (behind "
                 "posetree-broker: a replica that died with it)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  app.add_flag("--json", common.json, "Print JSON");
  add_curve_options(app, common.curve_server_public, common.curve_key);
  int exit_code = 0;

  add_browse_commands(app, common, exit_code);
  add_search_commands(app, common, exit_code);
  add_frame_commands(app, common, exit_code);
  add_stats_command(app, common, exit_code);
  add_stream_command(app, common, exit_code);
  add_keygen_command(app, exit_code);
  CLI11_PARSE(app, argc, argv);
  return exit_code;
}
