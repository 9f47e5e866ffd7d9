// `posetree-build hierarchy`: exemplars -> levels of exemplars, a tree per group and a top tree.
#pragma once

#include <CLI/CLI.hpp>

namespace posetree {

// Adds the subcommand; its callback builds and writes the hierarchy and sets the exit code.
void add_hierarchy_command(CLI::App& app, int& exit_code);

}  // namespace posetree
