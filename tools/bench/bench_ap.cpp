// Benchmark: dense AP, sparse AP and scikit-learn's AffinityPropagation side by side on the same
// poses, at several n: time (by phase), iterations, k, peak memory, and how the labels agree.
//
// Every run happens in a child process of its own (fork; scikit-learn through
// bench_ap_sklearn.py), so that each one's peak resident memory is its own (wait4's ru_maxrss).
// The n poses of a size are taken evenly from the input (frame i * N / n), written to one .npy
// that all three read.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "posetree/abstraction/affinity_propagation.h"
#include "posetree/abstraction/pose_similarity.h"
#include "posetree/abstraction/similarity_graph.h"
#include "posetree/abstraction/sparse_affinity_propagation.h"
#include "posetree/core/atomic_file.h"
#include "posetree/core/npy.h"
#include "posetree/core/pose_set.h"
#include "posetree/core/process_stats.h"
#include "posetree/eval/cluster_agreement.h"

namespace fs = std::filesystem;
using posetree::Stopwatch;
using json = nlohmann::json;

namespace {

struct Args {
  std::string poses;
  std::vector<std::string> sizes{"2000", "5000", "10000", "15000", "all"};
  std::int64_t dense_max = 30000;
  std::int64_t sklearn_max = 10000;
  int sparse_k = 64;
  std::vector<std::string> messages{"implicit"};  // one dense run per message type
  double delta = 0.2;
  double damping = 0.5;
  int max_iter = 200;
  int convergence_iter = 15;
  int threads = 2;
  std::string python = "/usr/bin/python3";
  std::string script = POSETREE_SOURCE_DIR "/tools/bench/bench_ap_sklearn.py";
  std::string work;
  std::string json_out;
};

struct Run {
  bool ok = false;
  std::string error;
  json stats;
  double peak_rss_mib = 0;
  std::vector<std::int64_t> labels;
};

// Runs body() in a child that writes its JSON to a pipe; the parent collects it and the child's
// peak RSS. A child that dies (out of memory, a signal) is reported as an error, not a crash.
Run in_child(const std::function<json()>& body) {
  Run run;
  int fds[2];
  if (pipe(fds) != 0) return Run{false, "pipe failed", {}, 0, {}};
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t pid = fork();
  if (pid < 0) return Run{false, "fork failed", {}, 0, {}};
  if (pid == 0) {
    close(fds[0]);
    const std::string text = body().dump();
    for (std::size_t done = 0; done < text.size();) {
      const ssize_t w = write(fds[1], text.data() + done, text.size() - done);
      if (w <= 0) _exit(3);
      done += static_cast<std::size_t>(w);
    }
    _exit(0);
  }
  close(fds[1]);
  std::string text;
  char buffer[4096];
  for (ssize_t got; (got = read(fds[0], buffer, sizeof buffer)) > 0;) text.append(buffer, got);
  close(fds[0]);
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  run.peak_rss_mib = static_cast<double>(usage.ru_maxrss) / 1024.0;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    run.error = WIFSIGNALED(status) ? std::string("killed by signal ") + strsignal(WTERMSIG(status))
                                    : "exit status " + std::to_string(WEXITSTATUS(status));
    return run;
  }
  run.stats = json::parse(text, nullptr, false);
  if (run.stats.is_discarded()) return Run{false, "unreadable result: " + text, {}, 0, {}};
  if (run.stats.contains("error")) {
    run.error = run.stats["error"].get<std::string>();
    return run;
  }
  run.ok = true;
  return run;
}

// Like in_child, for scikit-learn: the script's last stdout line is its JSON.
Run sklearn_child(const Args& a, const std::string& poses, const std::string& labels) {
  return in_child([&]() -> json {
    const std::string cmd = a.python + " " + a.script + " " + poses + " " + labels + " --delta " +
                            std::to_string(a.delta) + " --damping " + std::to_string(a.damping) +
                            " --max-iter " + std::to_string(a.max_iter) + " --convergence-iter " +
                            std::to_string(a.convergence_iter);
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) return {{"error", "cannot run " + cmd}};
    std::string out;
    char buffer[4096];
    for (std::size_t got; (got = std::fread(buffer, 1, sizeof buffer, p)) > 0;) {
      out.append(buffer, got);
    }
    const int status = pclose(p);
    if (status != 0)
      return {
          {"error", "scikit-learn script failed (status " + std::to_string(status) + "): " + out}};
    const std::size_t line = out.find_last_of('{');
    json j = json::parse(out.substr(line == std::string::npos ? 0 : line), nullptr, false);
    if (j.is_discarded()) return {{"error", "scikit-learn script printed: " + out}};
    return j;
  });
}

posetree::ApOptions options_of(const Args& a) {
  posetree::ApOptions o;
  o.delta = a.delta;
  o.damping = a.damping;
  o.max_iter = a.max_iter;
  o.convergence_iter = a.convergence_iter;
  o.threads = a.threads;
  return o;
}

// Times the iterations through the progress callback: first to last report.
struct IterationClock {
  Stopwatch clock;
  double first = -1, last = 0;
  int iterations = 0;
  void tick(int it) {
    last = clock.seconds();
    if (first < 0) first = last;
    iterations = it;
  }
  double per_iteration() const { return iterations > 1 ? (last - first) / (iterations - 1) : last; }
};

json result_json(const posetree::ApResult& r) {
  return {{"k", r.exemplars.size()},
          {"iterations", r.iterations},
          {"converged", r.converged},
          {"preference", r.preference}};
}

// --messages: double (stored R), implicit (double messages, R rebuilt from S), float.
json dense_run(const Args& a, const std::vector<float>& poses, std::int64_t n,
               const std::string& messages, const std::string& labels_path) {
  const Stopwatch total;
  posetree::ApOptions o = options_of(a);
  o.messages = messages == "float" ? posetree::ApMessages::kFloat : posetree::ApMessages::kDouble;
  o.responsibilities = messages == "implicit" ? posetree::ApResponsibilities::kImplicit
                                              : posetree::ApResponsibilities::kStored;
  IterationClock iterations;
  o.progress = [&](const posetree::ApProgress& p) { iterations.tick(p.iteration); };
  std::vector<float> s = posetree::similarity_matrix(poses.data(), n, a.threads);
  const double similarity_s = total.seconds();
  o.preference = a.delta * posetree::off_diagonal_median(s.data(), n, a.threads);
  const double median_s = total.seconds() - similarity_s;
  iterations.clock = Stopwatch();
  posetree::Result<posetree::ApResult> r = posetree::affinity_propagation(std::move(s), n, o);
  const double ap_s = iterations.clock.seconds();
  if (!r) return {{"error", r.error().message}};
  if (posetree::Status w = posetree::write_npy_i64(labels_path, {n}, r.value().labels.data()); !w) {
    return {{"error", w.error().message}};
  }
  json j = result_json(r.value());
  j.update({{"similarity_s", similarity_s},
            {"median_s", median_s},
            {"ap_s", ap_s},
            {"per_iteration_s", iterations.per_iteration()},
            {"labels_s", ap_s - iterations.last},
            {"seconds", total.seconds()}});
  return j;
}

json sparse_run(const Args& a, const std::vector<float>& poses, std::int64_t n,
                const std::string& labels_path) {
  const Stopwatch total;
  posetree::ApOptions o = options_of(a);
  IterationClock iterations;
  o.progress = [&](const posetree::ApProgress& p) { iterations.tick(p.iteration); };
  const posetree::MedianEstimate median = posetree::median_similarity(poses.data(), n, a.threads);
  o.preference = a.delta * median.median;
  const double median_s = total.seconds();
  const posetree::SimilarityGraph g =
      posetree::knn_similarity_graph(poses.data(), n, a.sparse_k, a.threads);
  const double graph_s = total.seconds() - median_s;
  iterations.clock = Stopwatch();
  posetree::Result<posetree::ApResult> r =
      posetree::sparse_affinity_propagation(poses.data(), g, o);
  const double ap_s = iterations.clock.seconds();
  if (!r) return {{"error", r.error().message}};
  if (posetree::Status w = posetree::write_npy_i64(labels_path, {n}, r.value().labels.data()); !w) {
    return {{"error", w.error().message}};
  }
  json j = result_json(r.value());
  j.update({{"median_s", median_s},
            {"median_exact", median.exact},
            {"median_pairs", median.pairs},
            {"graph_s", graph_s},
            {"edges", g.column.size()},
            {"ap_s", ap_s},
            {"per_iteration_s", iterations.per_iteration()},
            {"labels_s", ap_s - iterations.last},
            {"seconds", total.seconds()}});
  return j;
}

std::vector<std::int64_t> read_labels(const std::string& path) {
  posetree::Result<posetree::NpyArray<std::int64_t>> l = posetree::read_npy_i64(path);
  return l ? l.value().data : std::vector<std::int64_t>{};
}

std::string cell(const Run& r, const char* key, const char* format) {
  if (!r.ok || !r.stats.contains(key) || r.stats[key].is_null()) return "-";
  char text[64];
  const json& v = r.stats[key];
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  std::snprintf(text, sizeof text, format, v.get<double>());
  return text;
}

void print_row(std::int64_t n, const char* method, const Run& r, const std::string& ari_sklearn,
               const std::string& ari_dense) {
  if (!r.ok && r.error.empty()) return;
  if (!r.ok) {
    std::printf("%6lld %-12s failed: %s (peak %.0f MiB)\n", static_cast<long long>(n), method,
                r.error.c_str(), r.peak_rss_mib);
    return;
  }
  std::printf("%6lld %-12s %6s %5s %4s %8s %8s %8s %8s %8s %9s %9.0f %9s %9s\n",
              static_cast<long long>(n), method, cell(r, "k", "%.0f").c_str(),
              cell(r, "iterations", "%.0f").c_str(), cell(r, "converged", "").c_str(),
              cell(r, "similarity_s", "%.2f").c_str(), cell(r, "median_s", "%.2f").c_str(),
              cell(r, "graph_s", "%.2f").c_str(), cell(r, "per_iteration_s", "%.4f").c_str(),
              cell(r, r.stats.contains("fit_s") ? "fit_s" : "ap_s", "%.2f").c_str(),
              cell(r, "seconds", "%.2f").c_str(), r.peak_rss_mib, ari_sklearn.c_str(),
              ari_dense.c_str());
  std::fflush(stdout);
}

// Points whose exemplar differs (all of them when the sizes differ).
std::size_t count_differences(const std::vector<std::int64_t>& x,
                              const std::vector<std::int64_t>& y) {
  if (x.size() != y.size()) return std::max(x.size(), y.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < x.size(); ++i) differ += x[i] != y[i];
  return differ;
}

std::string ari_text(const Run& x, const Run& y) {
  if (!x.ok || !y.ok || x.labels.size() != y.labels.size() || x.labels.empty()) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.6f", posetree::adjusted_rand_index(x.labels, y.labels));
  return text;
}

int run_bench(const Args& a) {
  posetree::Result<std::vector<float>> all = posetree::read_poses_npy(a.poses);
  if (!all) return std::fprintf(stderr, "error: %s\n", all.error().message.c_str()), 1;
  const auto frames = static_cast<std::int64_t>(all.value().size() / posetree::kPoseFloats);
  const std::string work =
      a.work.empty()
          ? (fs::temp_directory_path() / ("bench-ap." + std::to_string(getpid()))).string()
          : a.work;
  std::error_code ec;
  fs::create_directories(work, ec);
  std::printf(
      "bench-ap: %s, %lld frames; delta %.2f, damping %.2f, max_iter %d, threads %d, "
      "sparse k %d\n",
      a.poses.c_str(), static_cast<long long>(frames), a.delta, a.damping, a.max_iter, a.threads,
      a.sparse_k);
  std::printf("%6s %-12s %6s %5s %4s %8s %8s %8s %8s %8s %9s %9s %9s %9s\n", "n", "method", "k",
              "iter", "conv", "sim_s", "median_s", "graph_s", "s/iter", "ap_s", "total_s",
              "peak_MiB", "ARI_skl", "ARI_dense");
  json report = json::array();
  for (const std::string& size : a.sizes) {
    const std::int64_t n =
        size == "all" ? frames : std::min<std::int64_t>(std::stoll(size), frames);
    std::vector<float> poses(static_cast<std::size_t>(n * posetree::kPoseFloats));
    for (std::int64_t i = 0; i < n; ++i) {
      const std::int64_t f = i * frames / n;
      std::memcpy(&poses[i * posetree::kPoseFloats], &all.value()[f * posetree::kPoseFloats],
                  sizeof(float) * posetree::kPoseFloats);
    }
    const std::string stem = work + "/n" + std::to_string(n);
    if (posetree::Status w = posetree::write_npy_f32(stem + "_poses.npy",
                                                     {n, posetree::kJointCount, 3}, poses.data());
        !w) {
      return std::fprintf(stderr, "error: %s\n", w.error().message.c_str()), 1;
    }
    Run sklearn, sparse;
    std::vector<Run> dense(a.messages.size());
    if (n <= a.sklearn_max) {
      sklearn = sklearn_child(a, stem + "_poses.npy", stem + "_sklearn.npy");
      if (sklearn.ok) sklearn.labels = read_labels(stem + "_sklearn.npy");
    }
    for (std::size_t m = 0; m < a.messages.size() && n <= a.dense_max; ++m) {
      const std::string path = stem + "_dense_" + a.messages[m] + ".npy";
      dense[m] = in_child([&] { return dense_run(a, poses, n, a.messages[m], path); });
      if (dense[m].ok) dense[m].labels = read_labels(path);
    }
    const Run none;
    const Run& first = dense.empty() ? none : dense[0];
    if (a.sparse_k > 0) {
      sparse = in_child([&] { return sparse_run(a, poses, n, stem + "_sparse.npy"); });
      if (sparse.ok) sparse.labels = read_labels(stem + "_sparse.npy");
    }
    print_row(n, "sklearn", sklearn, "", "");
    for (std::size_t m = 0; m < dense.size(); ++m) {
      print_row(n, ("dense-" + a.messages[m]).c_str(), dense[m], ari_text(dense[m], sklearn),
                m == 0 ? "" : ari_text(dense[m], first));
    }
    print_row(n, "sparse", sparse, ari_text(sparse, sklearn), ari_text(sparse, first));
    json row = {{"n", n}};
    const auto add = [&](const std::string& name, const Run& r) {
      if (!r.ok && r.error.empty()) return;
      json j = r.ok ? r.stats : json{{"error", r.error}};
      j["peak_rss_mib"] = r.peak_rss_mib;
      row[name] = j;
    };
    add("sklearn", sklearn);
    for (std::size_t m = 0; m < dense.size(); ++m) {
      // The first type keeps the plain names ("dense", "dense_equals_sklearn", ...).
      const std::string name = m == 0 ? "dense" : "dense_" + a.messages[m];
      add(name, dense[m]);
      if (!dense[m].ok || !sklearn.ok) continue;
      const std::size_t differ = count_differences(dense[m].labels, sklearn.labels);
      row[name]["labels_differing_from_sklearn"] = differ;
      row[name + "_equals_sklearn"] = differ == 0;
      row["ari_" + name + "_sklearn"] =
          posetree::adjusted_rand_index(dense[m].labels, sklearn.labels);
      row["speedup_" + name + "_vs_sklearn"] =
          sklearn.stats["seconds"].get<double>() / dense[m].stats["seconds"].get<double>();
      std::printf(
          "%6lld dense-%s labels %s scikit-learn's (%zu differ); %.2fx its time (%.2f s vs %.2f "
          "s)\n",
          static_cast<long long>(n), a.messages[m].c_str(), differ == 0 ? "equal" : "DIFFER from",
          differ, row["speedup_" + name + "_vs_sklearn"].get<double>(),
          dense[m].stats["seconds"].get<double>(), sklearn.stats["seconds"].get<double>());
    }
    add("sparse", sparse);
    if (sparse.ok && first.ok) {
      row["ari_sparse_dense"] = posetree::adjusted_rand_index(sparse.labels, first.labels);
    }
    report.push_back(row);
    std::fflush(stdout);
  }
  if (!a.json_out.empty()) {
    if (posetree::Status w = posetree::write_file_atomically(a.json_out, report.dump(2) + "\n");
        !w) {
      return std::fprintf(stderr, "error: %s\n", w.error().message.c_str()), 1;
    }
  }
  if (a.work.empty()) fs::remove_all(work, ec);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app{"Dense AP, sparse AP and scikit-learn's AffinityPropagation on the same poses"};
  app.add_option("poses", a.poses, "Poses (N x 16 x 3 float32 .npy, from posetree-build import)")
      ->required();
  app.add_option("--sizes", a.sizes, "Numbers of poses, or 'all'")->delimiter(',');
  app.add_option("--dense-max", a.dense_max, "Largest n for dense AP")->capture_default_str();
  app.add_option("--sklearn-max", a.sklearn_max, "Largest n for scikit-learn (0: never)")
      ->capture_default_str();
  app.add_option("--sparse-k", a.sparse_k, "Neighbours per pose of sparse AP (0: no sparse AP)")
      ->capture_default_str();
  app.add_option("--messages", a.messages,
                 "Dense AP's message types, one run each: double (scikit-learn's, R stored), "
                 "implicit (double, R rebuilt from S each iteration), float")
      ->delimiter(',')
      ->check(CLI::IsMember({"double", "implicit", "float"}))
      ->capture_default_str();
  app.add_option("--delta", a.delta, "Preference = delta x median similarity")
      ->capture_default_str();
  app.add_option("--damping", a.damping)->capture_default_str();
  app.add_option("--max-iter", a.max_iter)->capture_default_str();
  app.add_option("--convergence-iter", a.convergence_iter)->capture_default_str();
  app.add_option("--threads", a.threads)->capture_default_str();
  app.add_option("--python", a.python, "Python with numpy and scikit-learn")->capture_default_str();
  app.add_option("--script", a.script, "bench_ap_sklearn.py")->capture_default_str();
  app.add_option("--work", a.work, "Keep the subsets and labels in this folder");
  app.add_option("--json", a.json_out, "Also write every figure to this JSON file");
  CLI11_PARSE(app, argc, argv);
  return run_bench(a);
}
