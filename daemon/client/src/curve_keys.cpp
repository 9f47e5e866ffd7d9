#include "posetree/client/curve_keys.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>

#include <zmq.h>
#include <zmq.hpp>

namespace posetree::client {
namespace {

constexpr std::size_t kZ85KeyLength = 40;

bool is_z85_key(const std::string& text) {
  if (text.size() != kZ85KeyLength) return false;
  std::uint8_t binary[32];
  return zmq_z85_decode(binary, text.c_str()) != nullptr;
}

std::string trim(const std::string& text) {
  const auto begin = text.find_first_not_of(" \t\r");
  if (begin == std::string::npos) return {};
  const auto end = text.find_last_not_of(" \t\r");
  return text.substr(begin, end - begin + 1);
}

// The value of `name = "value"` (quotes optional); `found` says whether the line sets `name`.
std::string value_of(const std::string& line, const char* name, bool& found) {
  found = false;
  const std::size_t n = std::strlen(name);
  if (line.compare(0, n, name) != 0) return {};
  std::string rest = trim(line.substr(n));
  if (rest.empty() || rest[0] != '=') return {};
  found = true;
  rest = trim(rest.substr(1));
  if (rest.size() >= 2 && rest.front() == '"' && rest.back() == '"')
    rest = rest.substr(1, rest.size() - 2);
  return rest;
}

std::string write_private(const std::string& path, const std::string& text, mode_t mode) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
  if (fd < 0) return path + ": " + std::strerror(errno) + " (key files are never overwritten)";
  const bool written = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  const bool synced = ::fsync(fd) == 0;
  ::close(fd);
  if (!written || !synced) return path + ": write failed: " + std::strerror(errno);
  return {};
}

}  // namespace

bool curve_available() {
  return zmq_has("curve") != 0;
}

CurveKeyFile generate_curve_key_pair() {
  CurveKeyFile keys;
  char public_key[41] = {}, secret_key[41] = {};
  if (!curve_available() || zmq_curve_keypair(public_key, secret_key) != 0) {
    keys.error = "this libzmq has no CURVE support (built without libsodium)";
    return keys;
  }
  keys.public_key = public_key;
  keys.secret_key = secret_key;
  return keys;
}

std::string write_curve_key_files(const CurveKeyFile& keys, const std::string& prefix) {
  const std::string public_line = "public-key = \"" + keys.public_key + "\"\n";
  std::string error =
      write_private(prefix + ".key",
                    "# posetree CURVE key pair (ZeroMQ Z85). Private: it holds the secret key.\n" +
                        public_line + "secret-key = \"" + keys.secret_key + "\"\n",
                    0600);
  if (!error.empty()) return error;
  return write_private(prefix + ".pub",
                       "# posetree CURVE public key (ZeroMQ Z85): for --curve-server-public "
                       "or an authorized-keys file\n" +
                           public_line,
                       0644);
}

CurveKeyFile read_curve_key_file(const std::string& path, bool need_secret) {
  CurveKeyFile keys;
  std::ifstream in(path);
  if (!in) {
    keys.error = path + ": cannot open the key file";
    return keys;
  }
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string text = trim(line);
    bool is_public = false, is_secret = false;
    const std::string public_value = value_of(text, "public-key", is_public);
    const std::string secret_value = value_of(text, "secret-key", is_secret);
    if (!is_public && !is_secret) continue;  // comments, czmq's sections and metadata
    const std::string& value = is_public ? public_value : secret_value;
    if (!is_z85_key(value)) {
      keys.error = path + ":" + std::to_string(number) + ": " +
                   (is_public ? "public-key" : "secret-key") + " is not a 40-character Z85 key";
      return keys;
    }
    (is_public ? keys.public_key : keys.secret_key) = value;
  }
  if (keys.public_key.empty())
    keys.error = path + ": no public-key line (posetree keygen writes key files)";
  else if (need_secret && keys.secret_key.empty())
    keys.error = path + ": no secret-key line: this is a public-key file, a key pair is needed";
  return keys;
}

AuthorizedKeys read_authorized_keys(const std::string& path) {
  AuthorizedKeys keys;
  std::ifstream in(path);
  if (!in) {
    keys.error = path + ": cannot open the authorized-keys file";
    return keys;
  }
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    // '#' is a Z85 character too: a comment starts a line, or follows a bare key and a blank.
    std::string text = trim(line);
    if (text.empty() || text[0] == '#') continue;
    bool is_public = false, is_secret = false;
    const std::string value = value_of(text, "public-key", is_public);
    (void)value_of(text, "secret-key", is_secret);
    if (!is_public && !is_secret) text = text.substr(0, text.find_first_of(" \t"));
    if (is_secret) {
      keys.error = path + ":" + std::to_string(number) +
                   ": a secret key has no place in an authorized-keys file";
      return keys;
    }
    if (is_public) text = value;
    if (!is_z85_key(text)) {
      keys.error = path + ":" + std::to_string(number) +
                   ": not a 40-character Z85 public key (one key a line)";
      return keys;
    }
    keys.public_keys.push_back(text);
  }
  return keys;
}

CurveClientKeys read_curve_client_keys(const std::string& server_public_file,
                                       const std::string& client_key_file, std::string& error) {
  CurveClientKeys keys;
  const CurveKeyFile server = read_curve_key_file(server_public_file, false);
  const CurveKeyFile own = read_curve_key_file(client_key_file, true);
  error = !server.ok() ? server.error : own.error;
  if (!error.empty()) return keys;
  keys.server_public_key = server.public_key;
  keys.public_key = own.public_key;
  keys.secret_key = own.secret_key;
  return keys;
}

void use_curve_client_keys(zmq::socket_t& socket, const CurveClientKeys& keys) {
  socket.set(zmq::sockopt::curve_serverkey, keys.server_public_key);
  socket.set(zmq::sockopt::curve_publickey, keys.public_key);
  socket.set(zmq::sockopt::curve_secretkey, keys.secret_key);
}

}  // namespace posetree::client
