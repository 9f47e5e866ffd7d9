// The collectives sharded sparse AP needs, behind an interface: one process (LocalExchange) or MPI
// ranks (posetree_distributed's MpiExchange), so that this library never links MPI.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

namespace posetree {

class RankExchange {
 public:
  virtual ~RankExchange() = default;
  virtual int rank() const = 0;
  virtual int ranks() const = 0;
  // All-to-all of items of `item_bytes` each: send[offsets_out[q], offsets_out[q + 1]) goes to
  // rank q, and what rank q sends here lands at recv[offsets_in[q], offsets_in[q + 1]) (counts
  // in items, known to both sides beforehand).
  virtual void all_to_all(const void* send, const std::vector<std::int64_t>& offsets_out,
                          void* recv, const std::vector<std::int64_t>& offsets_in,
                          std::size_t item_bytes) = 0;
  // Every rank's `count` items, concatenated in rank order, on every rank.
  virtual std::vector<char> all_gather(const void* items, std::int64_t count,
                                       std::size_t item_bytes) = 0;
  // Element-wise sums and maxima over ranks, in place on every rank.
  virtual void sum(std::int64_t* values, int count) = 0;
  virtual void max(double* values, int count) = 0;
  virtual void barrier() = 0;
};

// A single process: every collective is a copy (or nothing).
class LocalExchange final : public RankExchange {
 public:
  int rank() const override { return 0; }
  int ranks() const override { return 1; }
  void all_to_all(const void* send, const std::vector<std::int64_t>& offsets_out, void* recv,
                  const std::vector<std::int64_t>& offsets_in, std::size_t item_bytes) override {
    const std::int64_t count = offsets_out[1] - offsets_out[0];
    if (count > 0) {
      std::memcpy(static_cast<char*>(recv) + offsets_in[0] * item_bytes,
                  static_cast<const char*>(send) + offsets_out[0] * item_bytes,
                  static_cast<std::size_t>(count) * item_bytes);
    }
  }
  std::vector<char> all_gather(const void* items, std::int64_t count,
                               std::size_t item_bytes) override {
    const char* b = static_cast<const char*>(items);
    return std::vector<char>(b, b + static_cast<std::size_t>(count) * item_bytes);
  }
  void sum(std::int64_t*, int) override {}
  void max(double*, int) override {}
  void barrier() override {}
};

// Typed all-gather: every rank's `mine`, in rank order.
template <class T>
std::vector<T> gather_all(RankExchange& ex, const std::vector<T>& mine) {
  const std::vector<char> bytes =
      ex.all_gather(mine.data(), static_cast<std::int64_t>(mine.size()), sizeof(T));
  std::vector<T> out(bytes.size() / sizeof(T));
  if (!out.empty()) std::memcpy(out.data(), bytes.data(), bytes.size());
  return out;
}

// Typed all-to-all where only the sender knows the counts: send[q] goes to rank q; returns what
// every rank sent here, concatenated by source rank, and `from` (ranks + 1 offsets into it).
template <class T>
std::vector<T> exchange_lists(RankExchange& ex, const std::vector<std::vector<T>>& send,
                              std::vector<std::int64_t>* from = nullptr) {
  const int p = ex.ranks();
  std::vector<std::int64_t> counts_out(static_cast<std::size_t>(p)), counts_in(counts_out);
  std::vector<std::int64_t> one(static_cast<std::size_t>(p + 1));
  for (int q = 0; q <= p; ++q) one[q] = q;
  for (int q = 0; q < p; ++q) counts_out[q] = static_cast<std::int64_t>(send[q].size());
  ex.all_to_all(counts_out.data(), one, counts_in.data(), one, sizeof(std::int64_t));
  std::vector<std::int64_t> out_at(static_cast<std::size_t>(p + 1), 0), in_at(out_at);
  for (int q = 0; q < p; ++q) {
    out_at[q + 1] = out_at[q] + counts_out[q];
    in_at[q + 1] = in_at[q] + counts_in[q];
  }
  std::vector<T> packed(static_cast<std::size_t>(out_at[p]));
  for (int q = 0; q < p; ++q) std::copy(send[q].begin(), send[q].end(), packed.begin() + out_at[q]);
  std::vector<T> got(static_cast<std::size_t>(in_at[p]));
  ex.all_to_all(packed.data(), out_at, got.data(), in_at, sizeof(T));
  if (from) *from = in_at;
  return got;
}

// Contiguous row ranges, one per rank: rank r holds [bounds[r], bounds[r + 1]).
struct RowShards {
  std::vector<std::int64_t> bounds = {0, 0};
  int owner(std::int64_t row) const {
    return static_cast<int>(std::upper_bound(bounds.begin(), bounds.end(), row) - bounds.begin()) -
           1;
  }
  std::int64_t begin(int rank) const { return bounds[rank]; }
  std::int64_t end(int rank) const { return bounds[rank + 1]; }
};

// n rows in `ranks` ranges in order; with clip starts (sorted first frames), each boundary moves
// to the nearest clip start, so that a clip's frames (most of a pose's neighbours) stay together.
RowShards row_shards(std::int64_t n, int ranks, const std::vector<std::int64_t>& clip_starts = {});

}  // namespace posetree
