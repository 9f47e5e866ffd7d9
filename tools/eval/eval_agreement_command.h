// `posetree-eval agreement`: how two files of the same take agree after normalization, per joint
// and per bone angle (a new rig or format checked against a known one in one command).
#pragma once

#include <CLI/CLI.hpp>

namespace posetree {

void add_eval_agreement_command(CLI::App& app, int& exit_code);

}  // namespace posetree
