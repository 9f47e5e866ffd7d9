// `posetree-build import`: motion files -> poses.npy + clips.csv.
#pragma once

#include <CLI/CLI.hpp>

namespace posetree {

// Adds the subcommand; its callback runs the import and sets the exit code.
void add_import_command(CLI::App& app, int& exit_code);

}  // namespace posetree
