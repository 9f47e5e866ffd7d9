// `posetree-build inspect` and `verify`: what an index holds, and whether it is whole.
#pragma once

#include <CLI/CLI.hpp>

namespace posetree {

void add_inspect_commands(CLI::App& app, int& exit_code);

}  // namespace posetree
