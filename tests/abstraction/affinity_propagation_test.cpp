#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "posetree/abstraction/affinity_propagation.h"
#include "posetree/abstraction/pose_similarity.h"
#include "posetree/core/npy.h"
#include "posetree/core/skeleton16.h"
#include "test_support.h"

using namespace posetree;
using Catch::Matchers::Contains;

namespace {

// One line of tests/fixtures/ap_cases.txt: the parameters and what scikit-learn reported.
struct SklearnCase {
  std::string name;
  std::string dtype;  // what scikit-learn was given: float32 or float64 similarities
  double preference = 0, damping = 0;
  int convergence_iter = 0, max_iter = 0, iterations = 0, converged = 0;
  std::int64_t k = 0;
};

std::vector<SklearnCase> read_cases() {
  std::ifstream in(test::source_path("tests/fixtures/ap_cases.txt"));
  std::vector<SklearnCase> cases;
  SklearnCase c;
  while (in >> c.name >> c.dtype >> c.preference >> c.damping >> c.convergence_iter >> c.max_iter >>
         c.iterations >> c.converged >> c.k) {
    cases.push_back(c);
  }
  return cases;
}

ApOptions options_of(const SklearnCase& c) {
  ApOptions o;
  o.preference = c.preference;
  o.damping = c.damping;
  o.convergence_iter = c.convergence_iter;
  o.max_iter = c.max_iter;
  return o;
}

NpyArray<float> fixture_f32(const std::string& name) {
  Result<NpyArray<float>> a = read_npy_f32(test::source_path("tests/fixtures/" + name));
  REQUIRE(a.ok());
  return a.value();
}

// Every exemplar labels itself and every label is an exemplar.
void check_invariants(const ApResult& r) {
  const std::set<std::int64_t> exemplars(r.exemplars.begin(), r.exemplars.end());
  CHECK(exemplars.size() == r.exemplars.size());
  CHECK(std::is_sorted(r.exemplars.begin(), r.exemplars.end()));
  for (std::int64_t e : r.exemplars) CHECK(r.labels[e] == e);
  for (std::int64_t l : r.labels) CHECK(exemplars.count(l) == 1);
}

}  // namespace

TEST_CASE("pose similarity is minus the largest joint distance", "[ap]") {
  std::vector<float> a(kPoseFloats, 0.0f), b(kPoseFloats, 0.0f);
  b[3 * kLWrist + 0] = 0.3f;
  b[3 * kLWrist + 1] = 0.4f;
  b[3 * kRKnee + 2] = -0.2f;
  CHECK(pose_similarity(a.data(), b.data()) == Approx(-0.5f));
  CHECK(pose_similarity(b.data(), a.data()) == pose_similarity(a.data(), b.data()));
  CHECK(pose_similarity(a.data(), a.data()) == 0.0f);
}

TEST_CASE("similarity matrix and median match the fixture script bit for bit", "[ap]") {
  const NpyArray<float> poses = fixture_f32("ap_poses.npy");
  const NpyArray<float> s = fixture_f32("ap_similarity.npy");
  const std::int64_t n = poses.shape[0];
  REQUIRE(s.shape == std::vector<std::int64_t>{n, n});
  CHECK(similarity_matrix(poses.data.data(), n, 2) == s.data);
  CHECK(similarity_matrix(poses.data.data(), n, 1) == s.data);
  const SklearnCase c = read_cases().at(0);
  REQUIRE(c.name == "delta0.2");
  CHECK(0.2 * off_diagonal_median(s.data.data(), n) == c.preference);
}

TEST_CASE("AP reproduces scikit-learn's labels, iterations and convergence", "[ap]") {
  const NpyArray<float> s = fixture_f32("ap_similarity.npy");
  Result<NpyArray<std::int64_t>> labels =
      read_npy_i64(test::source_path("tests/fixtures/ap_labels.npy"));
  REQUIRE(labels.ok());
  const std::int64_t n = s.shape[0];
  const std::vector<SklearnCase> cases = read_cases();
  REQUIRE(cases.size() == 7);
  REQUIRE(labels.value().shape == std::vector<std::int64_t>{7, n});
  // Responsibilities implicit (the default) and stored; double similarities always store them.
  for (const ApResponsibilities kept :
       {ApResponsibilities::kImplicit, ApResponsibilities::kStored}) {
    for (std::size_t c = 0; c < cases.size(); ++c) {
      INFO("case " << cases[c].name << " " << cases[c].dtype << " stored R "
                   << (kept == ApResponsibilities::kStored));
      const std::vector<std::int64_t> expected(labels.value().data.begin() + c * n,
                                               labels.value().data.begin() + (c + 1) * n);
      ApOptions o = options_of(cases[c]);
      o.responsibilities = kept;
      // float32 similarities with double messages, or all double: as scikit-learn on that dtype.
      Result<ApResult> ours =
          cases[c].dtype == "float32"
              ? affinity_propagation(s.data, n, o)
              : affinity_propagation(std::vector<double>(s.data.begin(), s.data.end()), n, o);
      REQUIRE(ours.ok());
      CHECK(ours.value().labels == expected);
      CHECK(ours.value().iterations == cases[c].iterations);
      CHECK(ours.value().converged == (cases[c].converged == 1));
      CHECK(static_cast<std::int64_t>(ours.value().exemplars.size()) == cases[c].k);
      check_invariants(ours.value());
    }
  }
}

TEST_CASE("AP from poses with the defaults gives scikit-learn's labels", "[ap]") {
  const NpyArray<float> poses = fixture_f32("ap_poses.npy");
  Result<NpyArray<std::int64_t>> labels =
      read_npy_i64(test::source_path("tests/fixtures/ap_labels.npy"));
  REQUIRE(labels.ok());
  const std::int64_t n = poses.shape[0];
  const SklearnCase reference = read_cases().at(0);
  REQUIRE(reference.dtype == "float32");
  const std::vector<std::int64_t> expected(labels.value().data.begin(),
                                           labels.value().data.begin() + n);
  Result<ApResult> ours = abstract_poses(poses.data.data(), n, ApOptions{});
  REQUIRE(ours.ok());
  CHECK(ours.value().preference == reference.preference);
  CHECK(ours.value().labels == expected);
  CHECK(ours.value().iterations == reference.iterations);
  CHECK(ours.value().converged);
  check_invariants(ours.value());
}

TEST_CASE("float messages give a sound clustering close to scikit-learn's", "[ap]") {
  const NpyArray<float> poses = fixture_f32("ap_poses.npy");
  const SklearnCase reference = read_cases().at(2);
  REQUIRE(reference.name == "damping0.9");
  ApOptions o = options_of(reference);
  o.messages = ApMessages::kFloat;
  Result<ApResult> ours = abstract_poses(poses.data.data(), poses.shape[0], o);
  REQUIRE(ours.ok());
  // float32 rounding is as large as the tie-breaking noise, so near-ties can resolve otherwise
  // (at damping 0.5 this set even oscillates); the cluster count stays within a few percent.
  CHECK(ours.value().converged);
  check_invariants(ours.value());
  CHECK(std::abs(static_cast<double>(ours.value().exemplars.size()) - reference.k) <
        0.05 * reference.k);
}
