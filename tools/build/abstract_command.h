// `posetree-build abstract`: poses.npy -> Affinity Propagation labels.npy + exemplars.npy.
#pragma once

#include <CLI/CLI.hpp>

namespace posetree {

// Adds the subcommand; its callback runs the abstraction and sets the exit code.
void add_abstract_command(CLI::App& app, int& exit_code);

}  // namespace posetree
