// `posetree-build index`: the whole offline job, clips -> one verified .ptree file.
#pragma once

#include <CLI/CLI.hpp>

namespace posetree {

void add_index_command(CLI::App& app, int& exit_code);

}  // namespace posetree
