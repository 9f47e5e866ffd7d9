// `posetree-build encode`: an encoder model + poses -> codes.npy (one code per frame).
#pragma once

#include <CLI/CLI.hpp>

namespace posetree {

// Adds the subcommand; its callback encodes and sets the exit code.
void add_encode_command(CLI::App& app, int& exit_code);

}  // namespace posetree
