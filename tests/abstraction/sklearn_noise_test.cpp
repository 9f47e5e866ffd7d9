#include <catch2/catch.hpp>

#include <cstring>
#include <random>
#include <vector>

#include "mt19937_block.h"
#include "posetree/abstraction/numpy_random.h"
#include "sklearn_noise.h"

using namespace posetree;

namespace {

// Similarity-like entries: negative, some exact zeros, some equal (the ties the noise breaks).
template <class T>
std::vector<T> similarities(std::int64_t count, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-50.0, 0.0);
  std::vector<T> s(static_cast<std::size_t>(count));
  for (std::size_t i = 0; i < s.size(); ++i)
    s[i] = i % 97 == 0 ? T(0) : i % 5 == 0 ? T(-3) : T(u(rng));
  return s;
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

template <class T>
void check_against_sequential(std::int64_t count, std::uint32_t seed) {
  const std::vector<T> input = similarities<T>(count, seed + 1);
  std::vector<T> expected = input;
  add_sklearn_noise_sequential(expected.data(), count, seed);
  if (count > 0) CHECK_FALSE(same_bits(expected, input));  // the noise changed something
  for (int threads : {1, 2, 3}) {
    // Tiny chunks wrap the ring many times; on millions of entries they would only be slow.
    const std::vector<std::int64_t> chunk_sizes =
        count < 10000 ? std::vector<std::int64_t>{1, 7, kNoisePairsPerChunk}
                      : std::vector<std::int64_t>{997, kNoisePairsPerChunk};
    for (std::int64_t per_chunk : chunk_sizes) {
      INFO("count " << count << ", threads " << threads << ", pairs per chunk " << per_chunk);
      std::vector<T> s = input;
      add_sklearn_noise(s.data(), count, seed, threads, per_chunk);
      CHECK(same_bits(s, expected));
    }
  }
}

}  // namespace

TEST_CASE("Mt19937Block gives std::mt19937's words", "[ap][noise]") {
  for (std::uint32_t seed : {0u, 5489u, 0xffffffffu}) {
    std::mt19937 reference(seed);
    Mt19937Block blocks(seed);
    bool same = true;
    for (int b = 0; b < 4; ++b) {
      const std::uint32_t* w = blocks.next_block();
      for (int i = 0; i < Mt19937Block::kWords; ++i) same = same && w[i] == reference();
    }
    CHECK(same);
  }
}

TEST_CASE("LegacyNormal draws numpy's RandomState(seed).standard_normal bits", "[ap][noise]") {
  // numpy 1.24: [float(v).hex() for v in RandomState(seed).standard_normal(100001)], some indices.
  struct Expected {
    std::uint32_t seed;
    double first[5];
    double at_99999, at_100000;
  };
  const Expected cases[] = {
      {0,
       {0x1.c398ef3e5cfa5p+0, 0x1.99c2cfacc8953p-2, 0x1.f51d25222c9abp-1, 0x1.1ed5969e3314ep+1,
        0x1.de1847cb13ddap+0},
       -0x1.49035e4ee7df6p+0,
       -0x1.ef689c1760c1bp-2},
      {1234567,
       {-0x1.077ce429df9f7p-1, -0x1.cc580050def04p-2, 0x1.bc102707a02dfp+0, 0x1.49691fd456b5bp-1,
        0x1.ac4492242e73dp-6},
       0x1.6bcd165b6d4bbp-1,
       0x1.5bde0024007c7p-1},
  };
  for (const Expected& e : cases) {
    LegacyNormal normal(e.seed);
    for (double x : e.first) CHECK(normal.next() == x);
    for (int i = 5; i < 99999; ++i) normal.next();
    CHECK(normal.next() == e.at_99999);
    CHECK(normal.next() == e.at_100000);
  }
}

TEST_CASE("add_sklearn_noise equals the sequential LegacyNormal noise bit for bit", "[ap][noise]") {
  for (std::int64_t count : {0, 1, 2, 3, 1001}) {
    check_against_sequential<float>(count, 0);
    check_against_sequential<double>(count, 7);
  }
  check_against_sequential<float>(3'000'001, 0);
  check_against_sequential<float>(2'000'000, 42);
  check_against_sequential<double>(1'000'003, 3);
}
