#include "test_support.h"

#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

namespace fs = std::filesystem;

namespace posetree::test {

std::string source_path(const std::string& relative) {
  return std::string(POSETREE_SOURCE_DIR) + "/" + relative;
}

std::string shared_data_or_skip() {
  const std::string dir = POSETREE_SHARED_DATA;
  if (!fs::is_directory(dir + "/cmu")) {
    std::printf("SKIPPED: shared data not found at %s\n", dir.c_str());
    std::fflush(stdout);
    std::_Exit(77);
  }
  return dir;
}

static fs::path temp_root() {
  static const fs::path root = [] {
    fs::path p = fs::temp_directory_path() / ("posetree-test-" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(fs::temp_directory_path() / ("posetree-test-" + std::to_string(::getpid())),
                     ec);
    });
    return p;
  }();
  return root;
}

std::string write_temp_file(const std::string& name, std::string_view text) {
  const fs::path p = temp_root() / name;
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary).write(text.data(), static_cast<std::streamsize>(text.size()));
  return p.string();
}

std::string make_temp_dir(const std::string& name) {
  const fs::path p = temp_root() / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

std::vector<float> random_similarities(std::int64_t n, std::uint32_t seed, float spread) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, spread);
  std::vector<float> x(n), y(n), s(n * n);
  for (std::int64_t i = 0; i < n; ++i) {
    x[i] = 6.0f * static_cast<float>(i % 2) + noise(rng);
    y[i] = 6.0f * static_cast<float>(i / 2 % 2) + noise(rng);
  }
  for (std::int64_t i = 0; i < n; ++i) {
    for (std::int64_t k = 0; k < n; ++k) {
      s[i * n + k] = -((x[i] - x[k]) * (x[i] - x[k]) + (y[i] - y[k]) * (y[i] - y[k]));
    }
  }
  return s;
}

double knee_forward_fraction(const std::vector<float>& poses) {
  const auto at = [&](std::size_t f, int j, int k) { return double(poses[f * 48 + 3 * j + k]); };
  int bent = 0, forward = 0;
  for (std::size_t f = 0; f < poses.size() / 48; ++f) {
    for (const auto& [hip, knee, ankle] : {std::array<int, 3>{10, 11, 12}, {13, 14, 15}}) {
      double u[3], v[3], dot = 0, nu = 0, nv = 0;
      for (int k = 0; k < 3; ++k) {
        u[k] = at(f, knee, k) - at(f, hip, k);
        v[k] = at(f, ankle, k) - at(f, knee, k);
        dot += u[k] * v[k], nu += u[k] * u[k], nv += v[k] * v[k];
      }
      if (dot / std::sqrt(nu * nv) > std::cos(20 * 3.14159265358979 / 180)) continue;
      ++bent;
      // The knee ahead of the line from hip to ankle.
      const double mid = 0.5 * (at(f, hip, 2) + at(f, ankle, 2));
      if (at(f, knee, 2) > mid) ++forward;
    }
  }
  return bent == 0 ? 0.0 : double(forward) / bent;
}

}  // namespace posetree::test
