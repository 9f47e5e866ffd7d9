// posetree-eval: the seed's evaluations of each stage, as tables and JSON.
#include <CLI/CLI.hpp>

#include "eval_abstraction_command.h"
#include "eval_agreement_command.h"
#include "eval_encoder_command.h"
#include "eval_tree_command.h"
#include "posetree/core/process_stats.h"

int main(int argc, char** argv) {
  posetree::keep_freed_memory();  // training reallocates its tapes every step
  CLI::App app{"posetree-eval: measures each posetree stage as the seed paper does"};
  app.require_subcommand(1);
  int exit_code = 0;
  posetree::add_eval_abstraction_command(app, exit_code);
  posetree::add_eval_tree_command(app, exit_code);
  posetree::add_eval_encoder_command(app, exit_code);
  posetree::add_eval_agreement_command(app, exit_code);
  CLI11_PARSE(app, argc, argv);
  return exit_code;
}
