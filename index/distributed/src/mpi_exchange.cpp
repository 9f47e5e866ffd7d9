#include "posetree/distributed/mpi_exchange.h"

#include <mpi.h>

#include <climits>
#include <cstdio>
#include <cstdlib>
#include <ctime>

namespace posetree {
namespace {

[[noreturn]] void too_large(const char* what) {
  std::fprintf(stderr, "error: MPI %s: more than INT_MAX items between two ranks\n", what);
  MPI_Abort(MPI_COMM_WORLD, 1);
  std::abort();
}

// MPI counts are int: an item type of item_bytes bytes keeps them in items.
class ItemType {
 public:
  explicit ItemType(std::size_t item_bytes) {
    MPI_Type_contiguous(static_cast<int>(item_bytes), MPI_BYTE, &type_);
    MPI_Type_commit(&type_);
  }
  ~ItemType() { MPI_Type_free(&type_); }
  MPI_Datatype get() const { return type_; }

 private:
  MPI_Datatype type_;
};

std::vector<int> ints(const std::vector<std::int64_t>& v, const char* what) {
  std::vector<int> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i] > INT_MAX) too_large(what);
    out[i] = static_cast<int>(v[i]);
  }
  return out;
}

class MpiExchange final : public RankExchange {
 public:
  MpiExchange() {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks_);
  }
  int rank() const override { return rank_; }
  int ranks() const override { return ranks_; }

  void all_to_all(const void* send, const std::vector<std::int64_t>& offsets_out, void* recv,
                  const std::vector<std::int64_t>& offsets_in, std::size_t item_bytes) override {
    std::vector<std::int64_t> counts_out(static_cast<std::size_t>(ranks_)), counts_in(counts_out);
    for (int q = 0; q < ranks_; ++q) {
      counts_out[q] = offsets_out[q + 1] - offsets_out[q];
      counts_in[q] = offsets_in[q + 1] - offsets_in[q];
    }
    const ItemType type(item_bytes);
    const std::vector<int> co = ints(counts_out, "all-to-all"), ci = ints(counts_in, "all-to-all");
    const std::vector<int> ao = ints({offsets_out.begin(), offsets_out.end() - 1}, "all-to-all");
    const std::vector<int> ai = ints({offsets_in.begin(), offsets_in.end() - 1}, "all-to-all");
    MPI_Alltoallv(send, co.data(), ao.data(), type.get(), recv, ci.data(), ai.data(), type.get(),
                  MPI_COMM_WORLD);
  }

  std::vector<char> all_gather(const void* items, std::int64_t count,
                               std::size_t item_bytes) override {
    std::vector<std::int64_t> counts(static_cast<std::size_t>(ranks_));
    MPI_Allgather(&count, 1, MPI_INT64_T, counts.data(), 1, MPI_INT64_T, MPI_COMM_WORLD);
    std::vector<std::int64_t> at(static_cast<std::size_t>(ranks_), 0);
    for (int q = 1; q < ranks_; ++q) at[q] = at[q - 1] + counts[q - 1];
    std::vector<char> out(static_cast<std::size_t>(at[ranks_ - 1] + counts[ranks_ - 1]) *
                          item_bytes);
    const ItemType type(item_bytes);
    const std::vector<int> c = ints(counts, "all-gather"), a = ints(at, "all-gather");
    if (count > INT_MAX) too_large("all-gather");
    MPI_Allgatherv(items, static_cast<int>(count), type.get(), out.data(), c.data(), a.data(),
                   type.get(), MPI_COMM_WORLD);
    return out;
  }

  void sum(std::int64_t* values, int count) override {
    MPI_Allreduce(MPI_IN_PLACE, values, count, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
  }
  void max(double* values, int count) override {
    MPI_Allreduce(MPI_IN_PLACE, values, count, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  }
  // Polls with 1 ms sleeps: ranks that wait while rank 0 alone trains must not spin on the
  // cores it needs (MPI_Barrier busy-waits in OpenMPI).
  void barrier() override {
    MPI_Request request;
    MPI_Ibarrier(MPI_COMM_WORLD, &request);
    int done = 0;
    for (MPI_Test(&request, &done, MPI_STATUS_IGNORE); !done;
         MPI_Test(&request, &done, MPI_STATUS_IGNORE)) {
      const timespec pause{0, 1'000'000};
      nanosleep(&pause, nullptr);
    }
  }

 private:
  int rank_ = 0, ranks_ = 1;
};

}  // namespace

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "PMI_RANK"}) {
    if (std::getenv(v) != nullptr) return true;
  }
  return false;
}

MpiSession::MpiSession(int* argc, char*** argv) {
  MPI_Init(argc, argv);
  exchange_ = std::make_unique<MpiExchange>();
}

MpiSession::~MpiSession() {
  exchange_.reset();
  MPI_Finalize();
}

void MpiSession::abort_all(int code) {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

}  // namespace posetree
