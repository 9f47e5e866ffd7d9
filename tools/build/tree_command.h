// `posetree-build tree`: exemplar poses -> quartets -> unrooted tree (Newick).
#pragma once

#include <CLI/CLI.hpp>

namespace posetree {

// Adds the subcommand; its callback builds the tree and sets the exit code.
void add_tree_command(CLI::App& app, int& exit_code);

}  // namespace posetree
