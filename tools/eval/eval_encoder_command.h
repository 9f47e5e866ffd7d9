// `posetree-eval encoder`: ELS against DTW on held-out CMU takes (seed section 4.3): Spearman
// correlation, recall-precision of KNN ranking (ELS, DTW, ELS with beta = 0) and ranking time.
#pragma once

#include <CLI/CLI.hpp>

namespace posetree {

void add_eval_encoder_command(CLI::App& app, int& exit_code);

}  // namespace posetree
