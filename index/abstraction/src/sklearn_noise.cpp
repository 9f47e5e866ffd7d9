#include "sklearn_noise.h"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <limits>
#include <mutex>
#include <thread>
#include <vector>

#include "mt19937_block.h"
#include "posetree/abstraction/numpy_random.h"

namespace posetree {

namespace {

// Accepted polar-method pairs, in draw order; their log and sqrt are left to the applying thread.
struct PolarChunk {
  std::vector<double> x1, x2, r2;
};

// The sequential half of numpy's legacy_gauss: MT19937 words and the rejection test.
class PolarSource {
 public:
  explicit PolarSource(std::uint32_t seed) : mt_(seed) {}

  // Overwrites the first `pairs` entries of `chunk` with the next accepted pairs.
  void fill(PolarChunk& chunk, std::int64_t pairs) {
    double* x1 = chunk.x1.data();
    double* x2 = chunk.x2.data();
    double* r2 = chunk.r2.data();
    std::int64_t k = 0;
    while (k < pairs) {
      if (pos_ == Mt19937Block::kWords) {
        words_ = mt_.next_block();
        pos_ = 0;
      }
      // 624 words are 156 whole attempts of 4, so an attempt never spans two blocks.
      for (; pos_ < Mt19937Block::kWords && k < pairs; pos_ += 4) {
        const std::uint32_t* w = words_ + pos_;
        const double a = 2.0 * legacy_double(w[0], w[1]) - 1.0;
        const double b = 2.0 * legacy_double(w[2], w[3]) - 1.0;
        const double r = a * a + b * b;
        x1[k] = a;
        x2[k] = b;
        r2[k] = r;
        k += (r < 1.0 && r != 0.0) ? 1 : 0;  // a rejected pair is overwritten by the next try
      }
    }
  }

 private:
  Mt19937Block mt_;
  const std::uint32_t* words_ = nullptr;
  int pos_ = Mt19937Block::kWords;  // the next unused word of words_
};

// v + (eps * v + tiny * 100) * draw, rounded where numpy rounds for a T matrix.
template <class T>
T noisy(T v, double draw) {
  const T eps = std::numeric_limits<T>::epsilon();
  const T tiny = static_cast<T>(std::numeric_limits<T>::min() * T(100));
  const double scale = static_cast<double>(static_cast<T>(eps * v) + tiny);
  return static_cast<T>(static_cast<double>(v) + scale * draw);
}

// Adds a chunk's draws to s[first, end): each pair gives f * x2, then f * x1 (numpy's order).
template <class T>
void apply(const PolarChunk& chunk, T* s, std::int64_t first, std::int64_t end) {
  const std::int64_t whole = (end - first) / 2;
  for (std::int64_t p = 0; p < whole; ++p) {
    // The expression of numpy's legacy_gauss, so glibc's log and sqrt give its bits.
    const double f = std::sqrt(-2.0 * std::log(chunk.r2[p]) / chunk.r2[p]);
    s[first + 2 * p] = noisy(s[first + 2 * p], f * chunk.x2[p]);
    s[first + 2 * p + 1] = noisy(s[first + 2 * p + 1], f * chunk.x1[p]);
  }
  if ((end - first) % 2 == 1) {  // an odd count's last pair: its second draw is never used
    const double f = std::sqrt(-2.0 * std::log(chunk.r2[whole]) / chunk.r2[whole]);
    s[end - 1] = noisy(s[end - 1], f * chunk.x2[whole]);
  }
}

template <class T>
void add_noise(T* s, std::int64_t count, std::uint32_t seed, int threads, std::int64_t per_chunk) {
  const std::int64_t pairs = (count + 1) / 2;
  // No bigger than the matrix needs: a Recluster of a dozen motions drew into 6 MB of fresh pages.
  per_chunk = std::clamp<std::int64_t>(per_chunk, 1, std::max<std::int64_t>(pairs, 1));
  const std::int64_t chunks = (pairs + per_chunk - 1) / per_chunk;
  if (chunks == 0) return;
  const int workers = static_cast<int>(std::clamp<std::int64_t>(threads, 1, chunks));
  // A bounded ring: chunk c lives in slot c % ring until applied; the slack lets the threads that
  // run go on drawing and applying while another is descheduled (as on shared cores).
  std::vector<PolarChunk> ring(static_cast<std::size_t>(4 * workers));
  for (PolarChunk& c : ring) {
    c.x1.resize(per_chunk);
    c.x2.resize(per_chunk);
    c.r2.resize(per_chunk);
  }
  std::vector<char> slot_free(ring.size(), 1);
  PolarSource source(seed);
  std::mutex mu;
  std::condition_variable changed;
  std::int64_t filled = 0;   // chunks drawn (the next one to draw)
  std::int64_t claimed = 0;  // chunks handed to a thread to apply
  bool drawing = false;      // one thread at a time holds the source
  const auto work = [&] {
    std::unique_lock<std::mutex> lock(mu);
    while (claimed < chunks) {
      const std::int64_t d = filled;
      const std::size_t next = static_cast<std::size_t>(d) % ring.size();
      // Drawing first: the draws are the one sequential stage, so keep them going.
      if (!drawing && d < chunks && slot_free[next]) {
        drawing = true;
        lock.unlock();
        source.fill(ring[next], std::min(per_chunk, pairs - d * per_chunk));
        lock.lock();
        drawing = false;
        slot_free[next] = 0;
        ++filled;
        changed.notify_all();
      } else if (claimed < filled) {
        const std::int64_t c = claimed++;
        lock.unlock();
        const std::int64_t first = 2 * c * per_chunk;
        apply(ring[c % ring.size()], s, first, std::min(count, first + 2 * per_chunk));
        lock.lock();
        slot_free[c % ring.size()] = 1;
        changed.notify_all();
      } else {
        changed.wait(lock);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < workers; ++t) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
}

// Dense AP's noise as it was before the pipeline, kept word for word as the reference.
template <class T>
void add_noise_sequential(T* s, std::int64_t count, std::uint32_t seed) {
  LegacyNormal normal(seed);
  const T eps = std::numeric_limits<T>::epsilon();
  const T tiny = static_cast<T>(std::numeric_limits<T>::min() * T(100));
  for (std::int64_t i = 0; i < count; ++i) {
    const double scale = static_cast<double>(static_cast<T>(eps * s[i]) + tiny);
    s[i] = static_cast<T>(static_cast<double>(s[i]) + scale * normal.next());
  }
}

}  // namespace

void add_sklearn_noise(float* s, std::int64_t count, std::uint32_t seed, int threads,
                       std::int64_t pairs_per_chunk) {
  add_noise(s, count, seed, threads, pairs_per_chunk);
}

void add_sklearn_noise(double* s, std::int64_t count, std::uint32_t seed, int threads,
                       std::int64_t pairs_per_chunk) {
  add_noise(s, count, seed, threads, pairs_per_chunk);
}

void add_sklearn_noise_sequential(float* s, std::int64_t count, std::uint32_t seed) {
  add_noise_sequential(s, count, seed);
}

void add_sklearn_noise_sequential(double* s, std::int64_t count, std::uint32_t seed) {
  add_noise_sequential(s, count, seed);
}

}  // namespace posetree
