// Ranks as threads of one test process: a RankExchange whose collectives meet at a barrier, so
// sharded code runs at any rank count without MPI.
#pragma once

#include <catch2/catch.hpp>

#include <atomic>
#include <condition_variable>
#include <cstring>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "posetree/abstraction/rank_exchange.h"

namespace posetree::test {

class ThreadRanks {
 public:
  explicit ThreadRanks(int ranks) : ranks_(ranks), posted_(static_cast<std::size_t>(ranks)) {}

  // Runs body(exchange) on `ranks` threads, one exchange each; returns once all are done.
  void run(const std::function<void(RankExchange&)>& body);

 private:
  struct Post {  // what a rank put up for the others in the current collective
    const void* data = nullptr;
    const std::vector<std::int64_t>* offsets = nullptr;
    std::int64_t count = 0;
  };
  class Exchange;
  void meet() {  // a reusable barrier
    std::unique_lock<std::mutex> lock(mutex_);
    const long generation = generation_;
    if (++waiting_ == ranks_) {
      waiting_ = 0;
      ++generation_;
      ready_.notify_all();
    } else {
      ready_.wait(lock, [&] { return generation_ != generation; });
    }
  }
  int ranks_;
  std::vector<Post> posted_;
  std::mutex mutex_;
  std::condition_variable ready_;
  int waiting_ = 0;
  long generation_ = 0;
  std::atomic<bool> disagreed_{false};  // an all-to-all whose two sides counted differently
};

class ThreadRanks::Exchange final : public RankExchange {
 public:
  Exchange(ThreadRanks& all, int rank) : all_(all), rank_(rank) {}
  int rank() const override { return rank_; }
  int ranks() const override { return all_.ranks_; }
  void all_to_all(const void* send, const std::vector<std::int64_t>& offsets_out, void* recv,
                  const std::vector<std::int64_t>& offsets_in, std::size_t item_bytes) override {
    all_.posted_[rank_] = {send, &offsets_out, 0};
    all_.meet();
    for (int q = 0; q < all_.ranks_; ++q) {
      const Post& p = all_.posted_[q];
      const std::int64_t count = (*p.offsets)[rank_ + 1] - (*p.offsets)[rank_];
      if (count != offsets_in[q + 1] - offsets_in[q])
        all_.disagreed_ = true;  // checked by run()
      else if (count > 0)
        std::memcpy(static_cast<char*>(recv) + offsets_in[q] * item_bytes,
                    static_cast<const char*>(p.data) + (*p.offsets)[rank_] * item_bytes,
                    static_cast<std::size_t>(count) * item_bytes);
    }
    all_.meet();
  }
  std::vector<char> all_gather(const void* items, std::int64_t count,
                               std::size_t item_bytes) override {
    all_.posted_[rank_] = {items, nullptr, count};
    all_.meet();
    std::vector<char> out;
    for (const Post& p : all_.posted_) {
      const char* b = static_cast<const char*>(p.data);
      out.insert(out.end(), b, b + static_cast<std::size_t>(p.count) * item_bytes);
    }
    all_.meet();
    return out;
  }
  void sum(std::int64_t* values, int count) override {
    std::vector<std::int64_t> total(static_cast<std::size_t>(count), 0);
    all_.posted_[rank_] = {values, nullptr, count};
    all_.meet();
    for (const Post& p : all_.posted_)
      for (int i = 0; i < count; ++i) total[i] += static_cast<const std::int64_t*>(p.data)[i];
    all_.meet();
    std::copy(total.begin(), total.end(), values);
  }
  void max(double* values, int count) override {
    std::vector<double> top(values, values + count);
    all_.posted_[rank_] = {values, nullptr, count};
    all_.meet();
    for (const Post& p : all_.posted_)
      for (int i = 0; i < count; ++i)
        top[i] = std::max(top[i], static_cast<const double*>(p.data)[i]);
    all_.meet();
    std::copy(top.begin(), top.end(), values);
  }
  void barrier() override { all_.meet(); }

 private:
  ThreadRanks& all_;
  int rank_;
};

inline void ThreadRanks::run(const std::function<void(RankExchange&)>& body) {
  std::vector<std::thread> threads;
  for (int r = 0; r < ranks_; ++r) {
    threads.emplace_back([this, r, &body] {
      Exchange ex(*this, r);
      body(ex);
    });
  }
  for (std::thread& t : threads) t.join();
  CHECK_FALSE(disagreed_);  // on the test's thread: Catch's assertions are not thread-safe
}

}  // namespace posetree::test
