// bench-knn: KNN over one index's codes, posetree's handler beside FAISS and hnswlib on the very
// same codes: per-query latency p50/p99 on one thread, build time, memory, and recall@k against
// posetree's exact scan on held-out query codes (not a test).
//
// Two truths, both from posetree's exact scan: plain k-NN (min_gap 0) and the daemon's default
// (results of one clip at least one window apart). FAISS and hnswlib know no min_gap; their
// "+gap" rows search 10k candidates and run the same greedy over them.
#include <omp.h>

#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <faiss/IndexFlat.h>
#include <faiss/IndexHNSW.h>
#include <faiss/IndexIVFFlat.h>
#include <hnswlib/hnswlib.h>
#include <CLI/CLI.hpp>

#include "posetree/core/npy.h"
#include "posetree/daemon/query_handler.h"

namespace {

namespace pr = posetree::protocol;
namespace fb = flatbuffers;
using posetree::kCodeDimension;
using posetree::daemon::ServedIndex;
using Clock = std::chrono::steady_clock;
using Labels = std::vector<std::int64_t>;  // library frames, nearest first

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

double rss_mib() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / 1048576.0;
}

// One method's answers and timings over every query.
struct Row {
  Row(std::string m, std::string p, double b = 0, double mib = 0)
      : method(std::move(m)), params(std::move(p)), build_s(b), memory_mib(mib) {}
  std::string method, params;
  double build_s = 0, memory_mib = 0;
  std::vector<double> us;
  std::vector<Labels> answers;
  bool gap = false;  // compared with the min_gap truth
};

using Search = std::function<void(const float* query, Labels& out)>;

void run_queries(const std::vector<float>& queries, int count, const Search& search, Row& row) {
  row.answers.resize(static_cast<std::size_t>(count));
  for (int q = -20; q < count; ++q) {  // the first 20 warm the caches
    const float* query = queries.data() + static_cast<std::size_t>(std::max(q, 0)) * kCodeDimension;
    Labels out;
    const auto start = Clock::now();
    search(query, out);
    const double t = seconds_since(start) * 1e6;
    if (q >= 0) row.us.push_back(t), row.answers[static_cast<std::size_t>(q)] = std::move(out);
  }
}

// posetree's own path: a KnnRequest by code through handle_request, as posetreed answers it.
class PosetreeSearch {
 public:
  PosetreeSearch(const ServedIndex& index, std::uint32_t k, int min_gap, bool exact)
      : index_(index), k_(k), min_gap_(min_gap), exact_(exact) {
    ws_ = std::make_unique<posetree::daemon::Workspace>();
  }
  void operator()(const float* query, Labels& out) {
    b_.Clear();
    const auto code = pr::CreateCodeQuery(b_, b_.CreateVector(query, kCodeDimension)).Union();
    const auto body = pr::CreateKnnRequest(b_, pr::KnnQuery::CodeQuery, code, k_,
                                           pr::Scope::Library, 0, 0, min_gap_, exact_);
    b_.Finish(
        pr::CreateRequest(b_, 1, pr::kProtocolVersion, pr::RequestBody::KnnRequest, body.Union()),
        pr::kRequestIdentifier);
    const auto handled =
        handle_request(index_, b_.GetBufferPointer(), b_.GetSize(), limits_, stats_, *ws_);
    const auto* response = fb::GetRoot<pr::Response>(handled.data)->body_as_KnnResponse();
    if (response == nullptr || response->matches() == nullptr) {
      std::fprintf(stderr, "posetree knn failed: %s\n",
                   fb::GetRoot<pr::Response>(handled.data)->message()->c_str());
      std::exit(1);
    }
    for (const pr::Match* m : *response->matches())
      out.push_back(index_.first_frame(static_cast<std::int32_t>(m->clip())) + m->frame());
  }

 private:
  const ServedIndex& index_;
  std::uint32_t k_;
  int min_gap_;
  bool exact_;
  posetree::daemon::Limits limits_;
  posetree::daemon::RequestStats stats_;
  std::unique_ptr<posetree::daemon::Workspace> ws_;
  fb::FlatBufferBuilder b_;
};

// The daemon's greedy over candidates sorted nearest first: a frame is skipped while a result of
// its clip lies fewer than `gap` frames away.
Labels greedy_gap(const ServedIndex& index, const Labels& candidates, std::size_t k, int gap) {
  Labels taken;
  for (const std::int64_t f : candidates) {
    if (f < 0 || taken.size() == k) continue;
    bool blocked = false;
    for (const std::int64_t t : taken)
      blocked = blocked || (index.clip_of(t) == index.clip_of(f) && std::llabs(t - f) < gap);
    if (!blocked) taken.push_back(f);
  }
  return taken;
}

double recall(const std::vector<Labels>& answers, const std::vector<Labels>& truth) {
  double found = 0, total = 0;
  for (std::size_t q = 0; q < truth.size(); ++q) {
    for (const std::int64_t f : truth[q])
      found += std::count(answers[q].begin(), answers[q].end(), f) > 0;
    total += static_cast<double>(truth[q].size());
  }
  return total > 0 ? found / total : 0;
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

struct Options {
  std::string index_path, queries_path, json_path;
  int count = 1000, k = 30, build_threads = 2;
  std::vector<std::string> methods = {"posetree", "flat", "hnsw", "ivf", "hnswlib"};
  double lists_build_s = 0;  // what bench-knn-index printed (the file does not keep it)
  int hnsw_m = 32, hnsw_ef_construction = 40, ivf_lists = 0;
  std::vector<int> hnsw_ef = {64, 128, 256}, ivf_nprobe = {8, 32}, hnswlib_ef = {64, 128, 256};
};

bool wants(const Options& o, const std::string& method) {
  return std::find(o.methods.begin(), o.methods.end(), method) != o.methods.end();
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"bench-knn: posetree's KNN beside FAISS and hnswlib on the same codes"};
  app.add_option("index", o.index_path, "The index file (with codes)")->required();
  app.add_option("--queries", o.queries_path, "Held-out query codes (.npy, M x 128)")->required();
  app.add_option("--count", o.count, "Queries (evenly spaced rows)")->capture_default_str();
  app.add_option("-k", o.k, "k")->capture_default_str();
  app.add_option("--methods", o.methods, "posetree, flat, hnsw, ivf, hnswlib")->delimiter(',');
  app.add_option("--build-threads", o.build_threads, "Threads building FAISS and hnswlib indexes")
      ->capture_default_str();
  app.add_option("--hnsw-ef", o.hnsw_ef, "efSearch values (FAISS HNSW)")->delimiter(',');
  app.add_option("--hnswlib-ef", o.hnswlib_ef, "ef values (hnswlib)")->delimiter(',');
  app.add_option("--ivf-lists", o.ivf_lists, "IVF lists (default: sqrt(N), trained on 64 a list)");
  app.add_option("--ivf-nprobe", o.ivf_nprobe, "nprobe values")->delimiter(',');
  app.add_option("--json", o.json_path, "Also write the rows here");
  app.add_option("--lists-build-s", o.lists_build_s, "The lists' build time, for the table");
  CLI11_PARSE(app, argc, argv);

  auto loaded = ServedIndex::load(o.index_path);
  if (!loaded) return std::fprintf(stderr, "%s\n", loaded.error().message.c_str()), 1;
  const ServedIndex& index = *loaded.value();
  auto read = posetree::read_npy_f32(o.queries_path);
  if (!read) return std::fprintf(stderr, "%s\n", read.error().message.c_str()), 1;
  const std::int64_t rows = static_cast<std::int64_t>(read.value().data.size() / kCodeDimension);
  std::vector<float> queries;
  o.count = static_cast<int>(std::min<std::int64_t>(o.count, rows));
  for (int q = 0; q < o.count; ++q) {
    const float* row = read.value().data.data() + (q * rows / o.count) * kCodeDimension;
    queries.insert(queries.end(), row, row + kCodeDimension);
  }
  const std::int64_t n = index.frame_count();
  const float* codes = index.view().code(0);
  const int gap = index.window_frames();
  const auto k = static_cast<std::uint32_t>(o.k);
  std::printf("%lld frames, %d held-out queries, k = %d, min_gap %d\n", static_cast<long long>(n),
              o.count, o.k, gap);

  std::vector<Row> table;
  Row truth_plain{"posetree exact", "min_gap 0"}, truth_gap{"posetree exact", "min_gap 61"};
  truth_gap.params = "min_gap " + std::to_string(gap), truth_gap.gap = true;
  truth_plain.memory_mib = truth_gap.memory_mib =
      static_cast<double>(n) * kCodeDimension * 4 / 1048576.0;
  PosetreeSearch plain(index, k, 0, true), gapped(index, k, gap, true);
  run_queries(queries, o.count, std::ref(plain), truth_plain);
  run_queries(queries, o.count, std::ref(gapped), truth_gap);
  if (wants(o, "posetree")) table.push_back(truth_plain), table.push_back(truth_gap);
  if (const posetree::CodeListsView* lists = index.view().code_lists();
      lists && wants(o, "posetree")) {
    const std::string params = std::to_string(lists->list_count) + " lists, nprobe " +
                               std::to_string(lists->nprobe) + ", min cand. " +
                               std::to_string(lists->min_candidates);
    Row fast_plain{"posetree lists", params}, fast_gap{"posetree lists +gap", params};
    fast_gap.gap = true;
    fast_plain.build_s = fast_gap.build_s = o.lists_build_s;
    fast_plain.memory_mib = fast_gap.memory_mib =
        (64.0 + 512.0 * lists->list_count + 4.0 * (lists->list_count + 16) +
         8.0 * lists->run_count) /
        1048576.0;  // the section, beside the codes it shares with the exact scan
    PosetreeSearch a(index, k, 0, false), g(index, k, gap, false);
    run_queries(queries, o.count, std::ref(a), fast_plain);
    run_queries(queries, o.count, std::ref(g), fast_gap);
    table.push_back(fast_plain), table.push_back(fast_gap);
  }

  // An ANN method's rows: plain k, and 10k candidates through the greedy for min_gap.
  const auto ann_rows = [&](const std::string& name, const std::string& params, double build_s,
                            double mib, const std::function<void(const float*, int, Labels&)>& s) {
    Row a{name, params, build_s, mib}, g{name + " +gap", params + ", 10k cand.", build_s, mib};
    g.gap = true;
    run_queries(
        queries, o.count, [&](const float* q, Labels& out) { s(q, o.k, out); }, a);
    run_queries(
        queries, o.count,
        [&](const float* q, Labels& out) {
          Labels c;
          s(q, 10 * o.k, c);
          out = greedy_gap(index, c, k, gap);
        },
        g);
    table.push_back(std::move(a)), table.push_back(std::move(g));
  };
  const auto faiss_search = [&](faiss::Index& ix) {
    return [&ix](const float* q, int kk, Labels& out) {
      std::vector<float> d(static_cast<std::size_t>(kk));
      out.resize(static_cast<std::size_t>(kk));
      ix.search(1, q, kk, d.data(), out.data());
    };
  };
  const auto build = [&](faiss::Index& ix, double& build_s, double& mib, std::int64_t train_n) {
    omp_set_num_threads(o.build_threads);
    const double before = rss_mib();
    const auto start = Clock::now();
    if (!ix.is_trained) {
      const std::int64_t sample = std::min<std::int64_t>(n, train_n);
      std::vector<float> train;
      for (std::int64_t i = 0; i < sample; ++i)
        train.insert(train.end(), codes + (i * n / sample) * kCodeDimension,
                     codes + (i * n / sample + 1) * kCodeDimension);
      ix.train(sample, train.data());
    }
    ix.add(n, codes);
    build_s = seconds_since(start), mib = rss_mib() - before;
    omp_set_num_threads(1);
    std::printf("built %s in %.1f s\n", typeid(ix).name(), build_s);
    std::fflush(stdout);
  };
  if (wants(o, "flat")) {
    faiss::IndexFlatL2 ix(kCodeDimension);
    double s = 0, mib = 0;
    build(ix, s, mib, 0);
    ann_rows("faiss IndexFlatL2", "", s, mib, faiss_search(ix));
  }
  if (wants(o, "hnsw")) {
    faiss::IndexHNSWFlat ix(kCodeDimension, o.hnsw_m);
    ix.hnsw.efConstruction = o.hnsw_ef_construction;
    double s = 0, mib = 0;
    build(ix, s, mib, 0);
    for (const int ef : o.hnsw_ef) {
      ix.hnsw.efSearch = ef;
      ann_rows("faiss IndexHNSWFlat",
               "M " + std::to_string(o.hnsw_m) + ", efC " + std::to_string(o.hnsw_ef_construction) +
                   ", efS " + std::to_string(ef),
               s, mib, faiss_search(ix));
    }
  }
  if (wants(o, "ivf")) {
    const int lists = o.ivf_lists > 0 ? o.ivf_lists : static_cast<int>(std::sqrt(double(n)));
    faiss::IndexFlatL2 quantizer(kCodeDimension);
    faiss::IndexIVFFlat ix(&quantizer, kCodeDimension, static_cast<std::size_t>(lists));
    double s = 0, mib = 0;
    build(ix, s, mib, 64 * std::int64_t{lists});
    for (const int nprobe : o.ivf_nprobe) {
      ix.nprobe = static_cast<std::size_t>(nprobe);
      ann_rows("faiss IndexIVFFlat",
               "nlist " + std::to_string(lists) + ", nprobe " + std::to_string(nprobe), s, mib,
               faiss_search(ix));
    }
  }
  if (wants(o, "hnswlib")) {
    hnswlib::L2Space space(kCodeDimension);
    const double before = rss_mib();
    const auto start = Clock::now();
    hnswlib::HierarchicalNSW<float> ix(&space, static_cast<std::size_t>(n), 16, 200);
    ix.addPoint(codes, 0);
    std::vector<std::thread> threads;
    for (int t = 0; t < o.build_threads; ++t)
      threads.emplace_back([&, t] {
        for (std::int64_t i = 1 + t; i < n; i += o.build_threads)
          ix.addPoint(codes + i * kCodeDimension, static_cast<hnswlib::labeltype>(i));
      });
    for (std::thread& t : threads) t.join();
    const double s = seconds_since(start), mib = rss_mib() - before;
    std::printf("built hnswlib in %.1f s\n", s);
    for (const int ef : o.hnswlib_ef) {
      ix.setEf(static_cast<std::size_t>(ef));
      ann_rows("hnswlib", "M 16, efC 200, ef " + std::to_string(ef), s, mib,
               [&](const float* q, int kk, Labels& out) {
                 auto heap = ix.searchKnn(q, static_cast<std::size_t>(kk));
                 out.resize(heap.size());
                 for (std::size_t i = heap.size(); i-- > 0; heap.pop())
                   out[i] = static_cast<std::int64_t>(heap.top().second);
               });
    }
  }

  std::printf("%-24s %-36s %9s %9s %9s %10s %9s\n", "method", "parameters", "p50 us", "p99 us",
              "build s", "memory MiB", "recall");
  std::ofstream json;
  if (!o.json_path.empty()) json.open(o.json_path), json << "[\n";
  for (std::size_t i = 0; i < table.size(); ++i) {
    const Row& r = table[i];
    const double rec = recall(r.answers, r.gap ? truth_gap.answers : truth_plain.answers);
    std::printf("%-24s %-36s %9.1f %9.1f %9.1f %10.1f %9.4f%s\n", r.method.c_str(),
                r.params.c_str(), percentile(r.us, 0.5), percentile(r.us, 0.99), r.build_s,
                r.memory_mib, rec, r.gap ? " (gap)" : "");
    if (json.is_open())
      json << "  {\"frames\": " << n << ", \"method\": \"" << r.method << "\", \"params\": \""
           << r.params << "\", \"min_gap\": " << (r.gap ? gap : 0)
           << ", \"p50_us\": " << percentile(r.us, 0.5)
           << ", \"p99_us\": " << percentile(r.us, 0.99) << ", \"build_s\": " << r.build_s
           << ", \"memory_mib\": " << r.memory_mib << ", \"recall\": " << rec << "}"
           << (i + 1 < table.size() ? ",\n" : "\n");
  }
  if (json.is_open()) json << "]\n";
  return 0;
}
