// `posetree-build render-tree`: the tree as SVG with a stick figure of each exemplar at its leaf.
#pragma once

#include <CLI/CLI.hpp>

namespace posetree {

void add_render_tree_command(CLI::App& app, int& exit_code);

}  // namespace posetree
