// `posetree-eval tree`: the seed's average deviation D and quartet satisfaction of tree methods.
#pragma once

#include <CLI/CLI.hpp>

namespace posetree {

void add_eval_tree_command(CLI::App& app, int& exit_code);

}  // namespace posetree
