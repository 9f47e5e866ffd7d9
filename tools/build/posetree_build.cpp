// posetree-build: the offline builder's command line.
#include <CLI/CLI.hpp>

#include "abstract_command.h"
#include "builder_ranks.h"
#include "encode_command.h"
#include "hierarchy_command.h"
#include "import_command.h"
#include "index_command.h"
#include "inspect_command.h"
#include "posetree/core/process_stats.h"
#include "render_tree_command.h"
#include "train_command.h"
#include "tree_command.h"

int main(int argc, char** argv) {
  posetree::keep_freed_memory();  // training reallocates its tapes every step
  if (!posetree::start_builder_ranks(&argc, &argv)) return 1;
  CLI::App app{"posetree-build: turns motion-capture clips into a posetree index"};
  app.require_subcommand(1);
  int exit_code = 0;
  posetree::add_import_command(app, exit_code);
  posetree::add_abstract_command(app, exit_code);
  posetree::add_tree_command(app, exit_code);
  posetree::add_hierarchy_command(app, exit_code);
  posetree::add_render_tree_command(app, exit_code);
  posetree::add_train_command(app, exit_code);
  posetree::add_encode_command(app, exit_code);
  posetree::add_index_command(app, exit_code);
  posetree::add_inspect_commands(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = posetree::is_lead_rank() ? app.exit(e) : (e.get_exit_code());
    posetree::finish_builder_ranks();
    return code;
  }
  posetree::finish_builder_ranks();
  return exit_code;
}
