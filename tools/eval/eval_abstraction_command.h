// `posetree-eval abstraction`: Davies-Bouldin index of AP, KMeans and Splitting on the seed's sets.
#pragma once

#include <CLI/CLI.hpp>

namespace posetree {

void add_eval_abstraction_command(CLI::App& app, int& exit_code);

}  // namespace posetree
