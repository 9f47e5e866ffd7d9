// posetree keygen: a CURVE key pair for posetreed or a client (PREFIX.key private, PREFIX.pub).
#include <cstdio>

#include "cli_common.h"
#include "posetree/client/curve_keys.h"

namespace posetree::cli {

void add_keygen_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "keygen",
      "Write a CURVE key pair: PREFIX.key (public and secret, mode 0600) and PREFIX.pub (public: "
      "for posetreed's --authorized-keys, or for clients when it is the daemon's)");
  auto prefix = std::make_shared<std::string>();
  cmd->add_option("--out", *prefix, "Path prefix of the two files")->required();
  cmd->callback([prefix, &exit_code] {
    const posetree::client::CurveKeyFile keys = posetree::client::generate_curve_key_pair();
    std::string error = keys.error;
    if (error.empty()) error = posetree::client::write_curve_key_files(keys, *prefix);
    if (!error.empty()) {
      std::fprintf(stderr, "posetree keygen: %s\n", error.c_str());
      exit_code = 1;
      return;
    }
    std::printf("%s\n", keys.public_key.c_str());
    std::fprintf(stderr, "wrote %s.key (keep it private) and %s.pub\n", prefix->c_str(),
                 prefix->c_str());
  });
}

}  // namespace posetree::cli
