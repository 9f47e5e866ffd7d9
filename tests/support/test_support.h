// Helpers shared by the tests: fixture paths, temporary files, the shared-data gate.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace posetree::test {

// A path inside the project's source tree ("data/cmu/...", "tests/fixtures/...").
std::string source_path(const std::string& relative);

// The shared CMU data folder; exits the test process with 77 (ctest: skipped) when absent.
std::string shared_data_or_skip();

// Writes `text` to a fresh file named `name` in a per-process temporary folder; returns its path.
std::string write_temp_file(const std::string& name, std::string_view text);

// A fresh empty temporary folder.
std::string make_temp_dir(const std::string& name);

// Seeded n x n similarities for AP tests: -squared distance between random points in the plane,
// in four loose groups whose points scatter by `spread`.
std::vector<float> random_similarities(std::int64_t n, std::uint32_t seed, float spread = 1.0f);

// Of the frames where a knee bends by more than 20 degrees, the fraction where it bends forward
// (+z, the facing normalization's front): near 1 when left and right are labelled right, near 0
// when a map swaps them (the body then faces -z).
double knee_forward_fraction(const std::vector<float>& poses);

}  // namespace posetree::test
