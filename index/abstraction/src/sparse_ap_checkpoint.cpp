#include "sparse_ap_checkpoint.h"

#include <cstring>
#include <filesystem>

#include "posetree/core/atomic_file.h"
#include "posetree/core/crc32.h"

namespace posetree {
namespace {

constexpr char kMagic[8] = {'P', 'T', 'A', 'P', 'C', 'K', '0', '1'};

std::string rank_file(const std::string& dir, int iterations, const RankExchange& ex) {
  return dir + "/ap-" + std::to_string(iterations) + "-rank" + std::to_string(ex.rank()) + "of" +
         std::to_string(ex.ranks()) + ".ckpt";
}

std::string manifest(const std::string& dir) {
  return dir + "/ap-latest";
}

template <class T>
void put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

template <class T>
void put_all(std::string& out, const std::vector<T>& v) {
  out.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

// Reads in order from a byte string; false once it runs out.
struct Reader {
  const std::string& bytes;
  std::size_t at = 0;
  bool take(void* to, std::size_t size) {
    if (bytes.size() - at < size) return false;
    std::memcpy(to, bytes.data() + at, size);
    at += size;
    return true;
  }
  template <class T>
  bool all(std::vector<T>& v, std::int64_t count) {
    v.resize(static_cast<std::size_t>(count));
    return take(v.data(), v.size() * sizeof(T));
  }
};

// This rank's file, or why it cannot be used.
Result<ApCheckpoint> read_rank_file(const std::string& path, std::uint32_t fingerprint,
                                    std::int64_t edges, std::int64_t rows) {
  const std::size_t expected = sizeof kMagic + 4 + 4 + 4 + 16 +
                               static_cast<std::size_t>(2 * edges + 2 * rows) * 8 +
                               static_cast<std::size_t>(rows) + 4;
  Result<std::string> bytes = read_binary_file(path, expected);
  if (!bytes) return bytes.error();
  const std::string& b = bytes.value();
  if (b.size() != expected)
    return Error{path + ": " + std::to_string(b.size()) + " bytes, expected " +
                 std::to_string(expected)};
  std::uint32_t crc = 0;
  std::memcpy(&crc, b.data() + b.size() - 4, 4);
  if (crc != crc32(b.data(), b.size() - 4)) return Error{path + ": CRC-32 does not match"};
  Reader in{b};
  char magic[8];
  std::uint32_t print = 0;
  std::int64_t e = 0, r = 0;
  ApCheckpoint c;
  in.take(magic, 8);
  in.take(&print, 4);
  in.take(&c.iterations, 4);
  in.take(&c.unchanged, 4);
  in.take(&e, 8);
  in.take(&r, 8);
  if (std::memcmp(magic, kMagic, 8) != 0) return Error{path + ": not an AP checkpoint"};
  if (print != fingerprint || e != edges || r != rows)
    return Error{path + ": taken over other poses, parameters or ranks"};
  in.all(c.r, edges);
  in.all(c.a, edges);
  in.all(c.r_self, rows);
  in.all(c.a_self, rows);
  in.all(c.exemplar, rows);
  return c;
}

}  // namespace

Status write_ap_checkpoint(const std::string& dir, std::uint32_t fingerprint, const ApCheckpoint& c,
                           RankExchange& exchange) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  std::string out(kMagic, sizeof kMagic);
  put(out, fingerprint);
  put(out, c.iterations);
  put(out, c.unchanged);
  put(out, static_cast<std::int64_t>(c.r.size()));
  put(out, static_cast<std::int64_t>(c.r_self.size()));
  put_all(out, c.r);
  put_all(out, c.a);
  put_all(out, c.r_self);
  put_all(out, c.a_self);
  put_all(out, c.exemplar);
  put(out, crc32(out.data(), out.size()));
  std::int64_t failed = write_file_atomically(rank_file(dir, c.iterations, exchange), out) ? 0 : 1;
  exchange.sum(&failed, 1);  // also the barrier: every rank's file is in place
  if (failed > 0)
    return Error{dir + ": " + std::to_string(failed) + " rank(s) could not write their checkpoint"};
  Status listed = Ok{};
  if (exchange.rank() == 0)
    listed = write_file_atomically(manifest(dir), std::to_string(c.iterations) + " " +
                                                      std::to_string(exchange.ranks()) + "\n");
  std::int64_t unlisted = listed ? 0 : 1;
  exchange.sum(&unlisted, 1);
  if (unlisted > 0) return Error{manifest(dir) + ": cannot write the checkpoint's manifest"};
  // Only now are older files unneeded: the manifest names this one.
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    const std::string tail = "-rank" + std::to_string(exchange.rank()) + "of" +
                             std::to_string(exchange.ranks()) + ".ckpt";
    if (name.rfind("ap-", 0) == 0 && name.size() > tail.size() &&
        name.compare(name.size() - tail.size(), tail.size(), tail) == 0 &&
        entry.path().string() != rank_file(dir, c.iterations, exchange))
      std::filesystem::remove(entry.path(), ec);
  }
  return Ok{};
}

std::optional<ApCheckpoint> read_ap_checkpoint(const std::string& dir, std::uint32_t fingerprint,
                                               std::int64_t edges, std::int64_t rows,
                                               RankExchange& exchange, std::string* why) {
  Result<ApCheckpoint> c = Error{manifest(dir) + ": no checkpoint"};
  if (Result<std::string> text = read_binary_file(manifest(dir), 64)) {
    int iterations = 0, ranks = 0;
    if (std::sscanf(text.value().c_str(), "%d %d", &iterations, &ranks) != 2 || iterations < 1)
      c = Error{manifest(dir) + ": unreadable"};
    else if (ranks != exchange.ranks())
      c = Error{manifest(dir) + ": taken over " + std::to_string(ranks) + " ranks, not " +
                std::to_string(exchange.ranks())};
    else
      c = read_rank_file(rank_file(dir, iterations, exchange), fingerprint, edges, rows);
    if (c && c.value().iterations != iterations)
      c = Error{rank_file(dir, iterations, exchange) + ": holds another iteration"};
  }
  std::int64_t bad = c ? 0 : 1;
  exchange.sum(&bad, 1);  // all ranks resume, or none
  if (bad > 0) {
    if (why)
      *why = c ? std::to_string(bad) + " rank(s) found no usable checkpoint" : c.error().message;
    return std::nullopt;
  }
  return std::move(c.value());
}

}  // namespace posetree
