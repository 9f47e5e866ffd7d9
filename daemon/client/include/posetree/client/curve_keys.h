// CURVE key files for posetreed and its clients (ZeroMQ's Z85 text, 40 characters a key).
// A key file holds `public-key = "..."` and, for a key pair, `secret-key = "..."` lines ('#'
// comments; czmq's certificate files read too). An authorized-keys file lists one client public
// key a line, bare or as `public-key = "..."` (so `cat client.pub >> authorized` adds one).
#pragma once

#include <string>
#include <vector>

namespace zmq {
class socket_t;
}

namespace posetree::client {

// A key file's contents, or why it could not be read (the message names the file and line).
struct CurveKeyFile {
  std::string public_key;  // Z85
  std::string secret_key;  // Z85; empty in a public-key file
  std::string error;       // empty when read
  bool ok() const { return error.empty(); }
};

// Whether this libzmq was built with CURVE (libsodium).
bool curve_available();

// A fresh key pair (zmq_curve_keypair); error set when CURVE is unavailable.
CurveKeyFile generate_curve_key_pair();

// Writes `keys` to PREFIX.key (both keys, mode 0600) and PREFIX.pub (the public key); returns
// the error, empty when written. Never overwrites an existing file.
std::string write_curve_key_files(const CurveKeyFile& keys, const std::string& prefix);

// Reads a key file; `need_secret`: it must hold a secret key too.
CurveKeyFile read_curve_key_file(const std::string& path, bool need_secret);

// Public keys of an authorized-keys file, or the error (naming the file and line).
struct AuthorizedKeys {
  std::vector<std::string> public_keys;  // Z85
  std::string error;
  bool ok() const { return error.empty(); }
};
AuthorizedKeys read_authorized_keys(const std::string& path);

// What a client needs for CURVE: the daemon's public key and its own key pair (Z85).
struct CurveClientKeys {
  std::string server_public_key;
  std::string public_key;
  std::string secret_key;
};

// Reads the daemon's public-key file and the client's key-pair file; error set on failure.
CurveClientKeys read_curve_client_keys(const std::string& server_public_file,
                                       const std::string& client_key_file, std::string& error);

// Makes `socket` (before it connects) a CURVE client of the peer whose public key `keys` holds.
void use_curve_client_keys(zmq::socket_t& socket, const CurveClientKeys& keys);

}  // namespace posetree::client
