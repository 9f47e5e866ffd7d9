// `posetree-build train`: poses.npy + clips.csv -> an encoder model file.
#pragma once

#include <CLI/CLI.hpp>

namespace posetree {

// Adds the subcommand; its callback trains and sets the exit code.
void add_train_command(CLI::App& app, int& exit_code);

}  // namespace posetree
