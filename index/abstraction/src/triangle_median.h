// The exact median of a symmetric matrix's upper triangle by radix selection on the values' bits:
// a few counting passes over the rows (16-bit digits: two for float, four for double) and no copy
// of them, so the middle values, and the median, are the ones sorting would give. Small triangles
// (under 8,192 values) copy their keys and select the middle in that order instead.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

#include "posetree/core/parallel_blocks.h"

namespace posetree {
namespace triangle_radix {

// 16-bit digits: a float's key takes two passes over the triangle, a double's four.
constexpr int kDigitBits = 16;
constexpr std::size_t kBuckets = std::size_t{1} << kDigitBits;

template <class T>
using KeyOf = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;

template <class K>
constexpr K kSignBit = K{1} << (8 * sizeof(K) - 1);

// An unsigned key in the values' order: negatives' bits flipped below the positives'. -0 sits just
// below +0; they compare equal, so at a rank they share either is what a sort could put there.
template <class T>
KeyOf<T> key_of(T x) {
  using K = KeyOf<T>;
  K u;
  std::memcpy(&u, &x, sizeof u);
  return (u & kSignBit<K>) ? ~u : (u | kSignBit<K>);
}

template <class T>
T value_of(KeyOf<T> k) {
  using K = KeyOf<T>;
  const K u = (k & kSignBit<K>) ? (k & ~kSignBit<K>) : ~k;
  T x;
  std::memcpy(&x, &u, sizeof x);
  return x;
}

// A rank being selected: the key digits found so far, and its rank among the keys that have them.
template <class K>
struct Wanted {
  K prefix = 0;
  std::uint64_t rank = 0;
};

// Which keys a pass counts: all (the first pass), those with one prefix, or with either of two.
enum class Filter { kAll, kOne, kTwo };

// Counts the digit at `shift` of x[0, count)'s keys into h0 (prefix p0) or h1 (prefix p1).
template <Filter kFilter, class T>
void count_digits(const T* x, std::int64_t count, int shift, KeyOf<T> p0, KeyOf<T> p1,
                  std::uint64_t* h0, std::uint64_t* h1) {
  const int above = shift + kDigitBits;
  for (std::int64_t k = 0; k < count; ++k) {
    const KeyOf<T> key = key_of(x[k]);
    const std::size_t digit = static_cast<std::size_t>(key >> shift) & (kBuckets - 1);
    if constexpr (kFilter == Filter::kAll) {
      ++h0[digit];
    } else {
      const KeyOf<T> top = key >> above;
      if (top == p0) {
        ++h0[digit];
      } else if (kFilter == Filter::kTwo && top == p1) {
        ++h1[digit];
      }
    }
  }
}

// One pass: histograms of the digit at `shift` over the triangle, rows shared out round robin.
// hist gets two histograms a thread; the first two come back holding the sums.
template <Filter kFilter, class T, class Rows>
void count_pass(std::int64_t n, int threads, Rows& rows, int shift,
                const Wanted<KeyOf<T>> (&want)[2], std::vector<std::uint64_t>& hist) {
  const int t = static_cast<int>(std::clamp<std::int64_t>(threads, 1, n));
  hist.assign(static_cast<std::size_t>(t) * 2 * kBuckets, 0);
  parallel_blocks(t, t, [&](std::int64_t b, std::int64_t) {
    std::uint64_t* h = hist.data() + b * 2 * kBuckets;
    std::vector<T> scratch;
    for (std::int64_t i = b; i < n; i += t) {
      count_digits<kFilter>(rows(i, scratch), n - 1 - i, shift, want[0].prefix, want[1].prefix, h,
                            h + kBuckets);
    }
  });
  for (int b = 1; b < t; ++b) {
    for (std::size_t d = 0; d < 2 * kBuckets; ++d) hist[d] += hist[b * 2 * kBuckets + d];
  }
}

// Appends the digit holding w's rank to its prefix, and makes the rank relative to that digit.
template <class K>
void descend(const std::uint64_t* h, Wanted<K>& w) {
  std::size_t d = 0;
  while (w.rank >= h[d]) w.rank -= h[d++];
  w.prefix = (w.prefix << kDigitBits) | static_cast<K>(d);
}

// Below this many values (up to 128 rows) one copy of their keys and nth_element beat the radix
// passes, each of which clears and scans 2 x 65,536 counts (4 MB for a double's four passes).
constexpr std::uint64_t kSelectBelow = 8192;

// The two middle keys of the triangle's m values by nth_element, in the radix's order.
template <class T, class Rows>
void select_middle(std::int64_t n, std::uint64_t m, Rows& rows, Wanted<KeyOf<T>> (&want)[2]) {
  std::vector<KeyOf<T>> keys;
  keys.reserve(m);
  std::vector<T> scratch;
  for (std::int64_t i = 0; i < n; ++i) {
    const T* row = rows(i, scratch);
    for (std::int64_t k = 0; k < n - 1 - i; ++k) keys.push_back(key_of(row[k]));
  }
  const auto upper = keys.begin() + static_cast<std::ptrdiff_t>(want[1].rank);
  std::nth_element(keys.begin(), upper, keys.end());
  want[1].prefix = *upper;
  want[0].prefix = want[0].rank == want[1].rank ? *upper : *std::max_element(keys.begin(), upper);
}

}  // namespace triangle_radix

// The median of the n(n-1)/2 values right of the diagonal (the mean of the two middle ones when
// their count is even), exact; 0 when n < 2. rows(i, scratch) gives row i's n - 1 - i values
// (columns i + 1 ... n - 1), from memory or written into scratch (one per thread).
template <class T, class Rows>
double triangle_median(std::int64_t n, int threads, Rows&& rows) {
  using namespace triangle_radix;
  if (n < 2) return 0;
  const std::uint64_t m = static_cast<std::uint64_t>(n) * static_cast<std::uint64_t>(n - 1) / 2;
  // The two middle ranks (one and the same when m is odd), as nth_element and max_element took
  // them.
  Wanted<KeyOf<T>> want[2];
  want[0].rank = m % 2 == 1 ? m / 2 : m / 2 - 1;
  want[1].rank = m / 2;
  if (m < kSelectBelow) {
    select_middle<T>(n, m, rows, want);
  } else {
    constexpr int kKeyBits = 8 * sizeof(KeyOf<T>);
    std::vector<std::uint64_t> hist;
    for (int shift = kKeyBits - kDigitBits; shift >= 0; shift -= kDigitBits) {
      const bool first = shift == kKeyBits - kDigitBits;
      const bool apart = want[0].prefix != want[1].prefix;
      if (first) {
        count_pass<Filter::kAll, T>(n, threads, rows, shift, want, hist);
      } else if (apart) {
        count_pass<Filter::kTwo, T>(n, threads, rows, shift, want, hist);
      } else {
        count_pass<Filter::kOne, T>(n, threads, rows, shift, want, hist);
      }
      descend(hist.data(), want[0]);
      descend(hist.data() + (apart ? kBuckets : 0), want[1]);
    }
  }
  const double upper = static_cast<double>(value_of<T>(want[1].prefix));
  if (m % 2 == 1) return upper;
  const double lower = static_cast<double>(value_of<T>(want[0].prefix));
  return (lower + upper) / 2;
}

}  // namespace posetree
