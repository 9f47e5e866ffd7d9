// Filters (clip tags, mirroring, excluded ranges) on KNN, Region and Recluster: filtered KNN
// returns what a brute-force ranking of the allowed frames returns, over many random filters, k,
// gaps and scopes, on an index with and without KNN's lists and their 8-bit copy.
#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "posetree/build/code_lists_builder.h"
#include "posetree/build/code_quantizer.h"
#include "posetree/daemon/query_handler.h"
#include "posetree/format/index_contents.h"
#include "served_contents.h"

namespace {

namespace fb = flatbuffers;
namespace pr = posetree::protocol;
using posetree::kCodeDimension;
using Index = std::shared_ptr<const posetree::daemon::ServedIndex>;

constexpr int kTakes = 24;
// Sorted, as the section keeps them.
const std::vector<std::string> kTags = {"NG", "actor:ana", "actor:bo", "day1", "run", "walk"};

// 24 takes of 300-700 frames whose codes random-walk, each carrying each tag with odds 0.4, the
// last 12 flagged as the first 12's mirrors; four exemplars, each a quarter of the frames, under a
// tree whose nodes 1 and 2 are leaves.
posetree::IndexContents tagged_library(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> start(0.0f, 1.0f), step(0.0f, 0.06f);
  std::bernoulli_distribution has_tag(0.4);
  posetree::IndexContents c;
  c.clip_tags.names = kTags;
  std::int64_t n = 0;
  for (int t = 0; t < kTakes; ++t) {
    const std::int64_t length = t < kTakes / 2
                                    ? std::uniform_int_distribution<std::int64_t>(300, 700)(rng)
                                    : c.clips[t - kTakes / 2].frame_count;
    c.clip_mirrors.counterpart.push_back(t < kTakes / 2 ? t + kTakes / 2 : t - kTakes / 2);
    c.clip_mirrors.mirrored.push_back(t < kTakes / 2 ? 0 : 1);
    c.clips.push_back({"take" + std::to_string(t), "seeded", n, length, 30.0});
    std::vector<float> z(kCodeDimension);
    for (float& v : z) v = start(rng);
    for (std::int64_t f = 0; f < length; ++f) {
      for (float& v : z) v += step(rng);
      c.codes.insert(c.codes.end(), z.begin(), z.end());
    }
    n += length;
    std::vector<std::uint32_t>& tags = c.clip_tags.of_clip.emplace_back();
    for (std::uint32_t k = 0; k < kTags.size(); ++k)
      if (has_tag(rng)) tags.push_back(k);
  }
  posetree::test::add_four_exemplars(c);
  return c;
}

// Serves `c` as it is, or with KNN's lists (few candidates, so probing alone would be inexact)
// and their 8-bit copy.
Index serve(posetree::IndexContents c, bool lists, const std::string& name) {
  if (lists) {
    posetree::CodeListOptions o;
    o.lists = 60;
    o.nprobe = 2;
    o.min_candidates = 500;
    const auto n = static_cast<std::int64_t>(c.frame_cluster.size());
    c.code_lists = posetree::build_code_lists(c.codes.data(), n, c.clips, o);
    c.quantized_codes = posetree::quantize_codes(c.codes.data(), n, c.code_lists);
  }
  Index loaded = posetree::test::serve_contents(c, name);
  REQUIRE(loaded->view().clip_tags() != nullptr);
  REQUIRE(loaded->view().clip_mirrors() != nullptr);
  REQUIRE((loaded->view().quantized_codes() != nullptr) == lists);
  return loaded;
}

struct Filter {
  std::vector<std::string> include, exclude;
  std::vector<pr::FrameRange> ranges;
  pr::Mirroring mirroring = pr::Mirroring::Both;
};

fb::Offset<pr::Filter> build_filter(fb::FlatBufferBuilder& b, const Filter& f) {
  const auto include = b.CreateVectorOfStrings(f.include);
  const auto exclude = b.CreateVectorOfStrings(f.exclude);
  const auto ranges = b.CreateVectorOfStructs(f.ranges);
  return pr::CreateFilter(b, include, exclude, ranges, f.mirroring);
}

struct Answer {
  pr::StatusCode status = pr::StatusCode::Ok;
  std::string message;
  std::vector<std::int64_t> frames;  // library frames, best first
  std::vector<float> distances;
  std::vector<bool> mirrored;  // per match, as the reply flags it
  std::uint64_t candidates = 0;
};

// Builds a request with `body`, answers it, and hands the response to `read`.
template <class Body, class Read>
Answer ask(const posetree::daemon::ServedIndex& index, pr::RequestBody type, Body body,
           fb::FlatBufferBuilder& b, posetree::daemon::Workspace& ws, Read read) {
  b.Finish(pr::CreateRequest(b, 1, 1, type, body.Union()), pr::kRequestIdentifier);
  const posetree::daemon::Limits limits;
  posetree::daemon::RequestStats stats;
  const auto handled =
      posetree::daemon::handle_request(index, b.GetBufferPointer(), b.GetSize(), limits, stats, ws);
  const auto* response = fb::GetRoot<pr::Response>(handled.data);
  Answer a;
  a.status = handled.status;
  if (response->message()) a.message = response->message()->str();
  if (a.status == pr::StatusCode::Ok) read(*response, a);
  return a;
}

Answer knn(const posetree::daemon::ServedIndex& index, const std::vector<float>& code,
           std::uint32_t k, std::int32_t gap, pr::Scope scope,
           const std::vector<pr::FrameRef>& motions, const Filter* filter,
           posetree::daemon::Workspace& ws) {
  fb::FlatBufferBuilder b;
  const auto query = pr::CreateCodeQuery(b, b.CreateVector(code)).Union();
  const auto nodes = scope == pr::Scope::Region ? b.CreateVector(std::vector<int>{1, 2}) : 0;
  const auto listed = scope == pr::Scope::Motions ? b.CreateVectorOfStructs(motions) : 0;
  const auto f = filter ? build_filter(b, *filter) : 0;
  const auto body = pr::CreateKnnRequest(b, pr::KnnQuery::CodeQuery, query, k, scope, nodes, listed,
                                         gap, false, 0, f);
  return ask(
      index, pr::RequestBody::KnnRequest, body, b, ws, [&](const pr::Response& r, Answer& a) {
        const auto* reply = r.body_as_KnnResponse();
        a.candidates = reply->candidates();
        for (std::uint32_t i = 0; i < reply->matches()->size(); ++i) {
          const pr::Match* m = reply->matches()->Get(i);
          a.frames.push_back(index.first_frame(static_cast<std::int32_t>(m->clip())) + m->frame());
          a.distances.push_back(m->distance());
          a.mirrored.push_back(reply->mirrored() && reply->mirrored()->Get(i));
        }
      });
}

// The allowed frames, worked out frame by frame from the contents (not the daemon's spans).
std::vector<bool> allowed_frames(const posetree::IndexContents& c, const Filter& f) {
  const auto index_of = [](const std::string& tag) {
    return static_cast<std::uint32_t>(std::find(kTags.begin(), kTags.end(), tag) - kTags.begin());
  };
  std::vector<bool> allowed;
  for (std::size_t clip = 0; clip < c.clips.size(); ++clip) {
    const auto& tags = c.clip_tags.of_clip[clip];
    const auto has = [&](const std::string& t) {
      return std::find(tags.begin(), tags.end(), index_of(t)) != tags.end();
    };
    const bool mirrored = c.clip_mirrors.mirrored[clip] != 0;
    bool ok = std::all_of(f.include.begin(), f.include.end(), has) &&
              std::none_of(f.exclude.begin(), f.exclude.end(), has) &&
              (f.mirroring == pr::Mirroring::Both ||
               mirrored == (f.mirroring == pr::Mirroring::Mirrored));
    for (std::int64_t frame = 0; frame < c.clips[clip].frame_count; ++frame) {
      bool in_range = false;
      for (const pr::FrameRange& r : f.ranges)
        in_range |= r.clip() == clip && frame >= r.start() && frame < r.end();
      allowed.push_back(ok && !in_range);
    }
  }
  return allowed;
}

// Brute force: every candidate's distance in double, sorted, then the greedy with the gap.
std::vector<std::int64_t> brute_force(const posetree::IndexContents& c,
                                      const std::vector<std::int64_t>& candidates,
                                      const std::vector<float>& q, std::uint32_t k,
                                      std::int32_t gap) {
  std::vector<std::pair<double, std::int64_t>> ranked;
  for (const std::int64_t f : candidates) {
    double d = 0;
    for (int i = 0; i < kCodeDimension; ++i) {
      const double x = c.codes[f * kCodeDimension + i] - q[i];
      d += x * x;
    }
    ranked.emplace_back(d, f);
  }
  std::sort(ranked.begin(), ranked.end());
  const auto clip_of = [&](std::int64_t f) {
    std::size_t clip = 0;
    while (f >= c.clips[clip].first_frame + c.clips[clip].frame_count) ++clip;
    return clip;
  };
  std::vector<std::int64_t> taken;
  const std::int64_t apart = std::max(gap, 1);
  for (const auto& [d, f] : ranked) {
    if (taken.size() == k) break;
    const bool blocked = std::any_of(taken.begin(), taken.end(), [&](std::int64_t t) {
      return clip_of(t) == clip_of(f) && std::llabs(t - f) < apart;
    });
    if (!blocked) taken.push_back(f);
  }
  return taken;
}

// A random filter: up to two tags to include and to exclude, up to five excluded ranges; or,
// one time in four, a single take less some ranges (a selective filter, ~3 % of the frames).
Filter random_filter(const posetree::IndexContents& c, std::mt19937& rng) {
  Filter f;
  std::uniform_int_distribution<std::size_t> tag(0, kTags.size() - 1);
  std::uniform_int_distribution<std::uint32_t> clip(0, kTakes - 1);
  const auto add_ranges = [&](int count, std::uint32_t only_clip) {
    for (int i = 0; i < count; ++i) {
      const std::uint32_t on = only_clip < kTakes ? only_clip : clip(rng);
      const auto frames = static_cast<std::uint32_t>(c.clips[on].frame_count);
      const std::uint32_t a = std::uniform_int_distribution<std::uint32_t>(0, frames - 1)(rng);
      const std::uint32_t b = std::uniform_int_distribution<std::uint32_t>(a + 1, frames)(rng);
      f.ranges.emplace_back(on, a, std::min(b, a + frames / 3 + 1));
    }
  };
  if (std::uniform_int_distribution<int>(0, 3)(rng) == 0) {
    const std::uint32_t only = clip(rng);
    for (std::uint32_t t = 0; t < kTakes; ++t)
      if (t != only)
        f.ranges.emplace_back(t, 0u, static_cast<std::uint32_t>(c.clips[t].frame_count));
    add_ranges(2, only);
    return f;
  }
  for (int i = std::uniform_int_distribution<int>(0, 2)(rng); i > 0; --i)
    f.include.push_back(kTags[tag(rng)]);
  for (int i = std::uniform_int_distribution<int>(0, 2)(rng); i > 0; --i)
    f.exclude.push_back(kTags[tag(rng)]);
  add_ranges(std::uniform_int_distribution<int>(0, 5)(rng), kTakes);
  f.mirroring = static_cast<pr::Mirroring>(std::uniform_int_distribution<int>(0, 2)(rng));
  // An empty filter is no filter (KNN's lists are then probed, not every frame ranked).
  if (f.include.empty() && f.exclude.empty() && f.ranges.empty() &&
      f.mirroring == pr::Mirroring::Both)
    f.ranges.emplace_back(clip(rng), 0u, 1u);
  return f;
}

}  // namespace

TEST_CASE("filtered KNN returns the brute-force ranking of the allowed frames") {
  const posetree::IndexContents c = tagged_library(21);
  const auto n = static_cast<std::int64_t>(c.frame_cluster.size());
  const Index plain = serve(c, false, "filter-plain.ptree");
  const Index lists = serve(c, true, "filter-lists.ptree");
  auto ws = std::make_unique<posetree::daemon::Workspace>();
  std::mt19937 rng(22);
  std::normal_distribution<float> noise(0.0f, 0.1f);
  int compared = 0, selective = 0, empty = 0;
  for (int trial = 0; trial < 150; ++trial) {
    const Filter filter = random_filter(c, rng);
    const std::vector<bool> allowed = allowed_frames(c, filter);
    const auto frame = std::uniform_int_distribution<std::int64_t>(0, n - 1)(rng);
    std::vector<float> q(c.codes.begin() + frame * kCodeDimension,
                         c.codes.begin() + (frame + 1) * kCodeDimension);
    for (float& v : q) v += noise(rng);
    std::vector<pr::FrameRef> motions;
    std::vector<std::int64_t> motion_frames;
    for (int i = 0; i < 300; ++i) {
      const auto clip = std::uniform_int_distribution<std::uint32_t>(0, kTakes - 1)(rng);
      const auto at = std::uniform_int_distribution<std::uint32_t>(
          0, static_cast<std::uint32_t>(c.clips[clip].frame_count) - 1)(rng);
      motions.emplace_back(clip, at);
      motion_frames.push_back(c.clips[clip].first_frame + at);
    }
    std::sort(motion_frames.begin(), motion_frames.end());
    const auto kept = std::count(allowed.begin(), allowed.end(), true);
    selective += kept * 10 < n;
    empty += kept == 0;
    for (const pr::Scope scope : {pr::Scope::Library, pr::Scope::Region, pr::Scope::Motions}) {
      std::vector<std::int64_t> candidates;
      if (scope == pr::Scope::Motions) {
        for (const std::int64_t f : motion_frames)
          if (allowed[f] && (candidates.empty() || candidates.back() != f)) candidates.push_back(f);
      } else {
        for (std::int64_t f = 0; f < n; ++f)
          if (allowed[f] &&
              (scope == pr::Scope::Library || c.frame_cluster[f] == 1 || c.frame_cluster[f] == 2))
            candidates.push_back(f);
      }
      for (const std::uint32_t k : {1u, 10u, 60u}) {
        for (const std::int32_t gap : {0, 1, 45}) {
          const std::vector<std::int64_t> want = brute_force(c, candidates, q, k, gap);
          for (const Index& index : {plain, lists}) {
            const Answer got = knn(*index, q, k, gap, scope, motions, &filter, *ws);
            INFO("trial " << trial << " scope " << static_cast<int>(scope) << " k " << k << " gap "
                          << gap << " lists " << (index == lists) << " allowed " << kept);
            REQUIRE(got.status == pr::StatusCode::Ok);
            REQUIRE(got.frames == want);
            if (scope != pr::Scope::Motions) CHECK(got.candidates == candidates.size());
            for (std::size_t i = 0; i < got.frames.size(); ++i)  // the second half are mirrors
              CHECK(got.mirrored[i] == (got.frames[i] >= c.clips[kTakes / 2].first_frame));
            ++compared;
          }
        }
      }
    }
  }
  CHECK(compared == 150 * 3 * 3 * 3 * 2);
  CHECK(selective > 20);  // the selective filters were drawn, and
  CHECK(empty < 150);     // not every filter kept nothing
}

TEST_CASE("a filter keeping every frame answers as the exact scan, and the 8-bit copy's too") {
  const posetree::IndexContents c = tagged_library(23);
  const Index lists = serve(c, true, "filter-all.ptree");
  auto ws = std::make_unique<posetree::daemon::Workspace>();
  const std::vector<float> q(c.codes.begin() + 1000 * kCodeDimension,
                             c.codes.begin() + 1001 * kCodeDimension);
  const Filter none;  // empty: no filter, so the lists are probed
  Filter nearly_all;  // every frame but the first: scanned from the 8-bit copy, then refined
  nearly_all.ranges.emplace_back(0u, 0u, 1u);
  const Answer unfiltered = knn(*lists, q, 30, 61, pr::Scope::Library, {}, &none, *ws);
  const Answer filtered = knn(*lists, q, 30, 61, pr::Scope::Library, {}, &nearly_all, *ws);
  REQUIRE(filtered.status == pr::StatusCode::Ok);
  CHECK(unfiltered.candidates < static_cast<std::uint64_t>(c.frame_cluster.size()));  // probed
  CHECK(filtered.candidates == c.frame_cluster.size() - 1);
  CHECK(filtered.frames.front() == 1000);
  CHECK(filtered.distances.front() == 0.0f);
}

TEST_CASE("filters that name what the index lacks are refused naming the field") {
  const posetree::IndexContents c = tagged_library(24);
  const Index index = serve(c, false, "filter-errors.ptree");
  auto ws = std::make_unique<posetree::daemon::Workspace>();
  const std::vector<float> q(kCodeDimension, 0.0f);
  Filter unknown;
  unknown.include = {"walk", "sprint"};
  Answer a = knn(*index, q, 5, 0, pr::Scope::Library, {}, &unknown, *ws);
  CHECK(a.status == pr::StatusCode::InvalidArgument);
  CHECK(a.message == "knn: filter.include_tags[1] = 'sprint' is not a tag of this index (6 tags)");
  Filter past;
  past.ranges.emplace_back(3u, 10u, 5000u);
  a = knn(*index, q, 5, 0, pr::Scope::Library, {}, &past, *ws);
  CHECK(a.status == pr::StatusCode::OutOfRange);
  CHECK(a.message.find("knn: filter.excluded_ranges[0] = frames 10..5000 of clip 3") == 0);
  Filter no_clip;
  no_clip.ranges.emplace_back(99u, 0u, 1u);
  a = knn(*index, q, 5, 0, pr::Scope::Library, {}, &no_clip, *ws);
  CHECK(a.message == "knn: filter.excluded_ranges[0]: clip 99: the index has 24 clips");
  // The marks a refused filter set are undone: the next request's tags are its own.
  Filter walk;
  walk.include = {"walk"};
  a = knn(*index, q, 500, 0, pr::Scope::Library, {}, &walk, *ws);
  REQUIRE(a.status == pr::StatusCode::Ok);
  const std::vector<bool> allowed = allowed_frames(c, walk);
  for (const std::int64_t f : a.frames) CHECK(allowed[f]);
}

TEST_CASE("Region and Recluster keep only the allowed frames") {
  const posetree::IndexContents c = tagged_library(25);
  const Index index = serve(c, false, "filter-region.ptree");
  auto ws = std::make_unique<posetree::daemon::Workspace>();
  Filter f;
  f.exclude = {"NG"};
  f.ranges.emplace_back(0u, 10u, 20u);  // a hole in take 0, which the region covers
  const std::vector<bool> allowed = allowed_frames(c, f);
  std::vector<std::int64_t> segments;  // start, end pairs, library frames
  for (const std::uint32_t min_length : {1u, 50u}) {
    fb::FlatBufferBuilder b;
    const auto nodes = b.CreateVector(std::vector<int>{0, 1});
    const auto body = pr::CreateRegionRequest(b, nodes, min_length, 10000, 0, build_filter(b, f));
    std::uint64_t total_frames = 0;
    segments.clear();
    const Answer a = ask(*index, pr::RequestBody::RegionRequest, body, b, *ws,
                         [&](const pr::Response& r, Answer&) {
                           const auto* reply = r.body_as_RegionResponse();
                           total_frames = reply->total_frames();
                           for (const pr::Segment* s : *reply->segments()) {
                             segments.push_back(c.clips[s->clip()].first_frame + s->start());
                             segments.push_back(c.clips[s->clip()].first_frame + s->end());
                           }
                         });
    REQUIRE(a.status == pr::StatusCode::Ok);
    // The region is the first half of the frames: its allowed runs, as brute force finds them.
    std::vector<std::int64_t> want;
    std::int64_t half = 0;  // the region's end: the first frame of exemplar 2
    while (c.frame_cluster[half] < 2) ++half;
    std::uint64_t frames = 0;
    for (std::int64_t s = 0; s < half;) {
      if (!allowed[s]) {
        ++s;
        continue;
      }
      std::int64_t e = s;
      std::size_t clip = 0;
      while (s >= c.clips[clip].first_frame + c.clips[clip].frame_count) ++clip;
      const std::int64_t clip_end = c.clips[clip].first_frame + c.clips[clip].frame_count;
      while (e < half && e < clip_end && allowed[e]) ++e;
      if (e - s >= min_length) {
        want.insert(want.end(), {s, e});
        frames += static_cast<std::uint64_t>(e - s);
      }
      s = e;
    }
    INFO("min_length " << min_length);
    CHECK(segments == want);
    CHECK(total_frames == frames);
  }
  // Recluster over motions: the excluded ones are left out of the answer.
  fb::FlatBufferBuilder b;
  std::vector<pr::FrameRef> motions = {{0, 5}, {0, 15}};
  for (std::uint32_t take = 0; take < kTakes; ++take) motions.emplace_back(take, 100u);
  const auto listed = b.CreateVectorOfStructs(motions);
  const auto body = pr::CreateReclusterRequest(b, listed, 0, 1, 1.0, fb::nullopt, 0.5, 200, 15, 0,
                                               build_filter(b, f));
  std::vector<std::int64_t> clustered;
  const Answer a = ask(*index, pr::RequestBody::ReclusterRequest, body, b, *ws,
                       [&](const pr::Response& r, Answer&) {
                         for (const pr::FrameRef* m : *r.body_as_ReclusterResponse()->motions())
                           clustered.push_back(c.clips[m->clip()].first_frame + m->frame());
                       });
  REQUIRE(a.status == pr::StatusCode::Ok);
  std::vector<std::int64_t> want;
  for (const pr::FrameRef& m : motions) {
    const std::int64_t frame = c.clips[m.clip()].first_frame + m.frame();
    if (allowed[frame]) want.push_back(frame);
  }
  CHECK(want.size() < motions.size());  // frame 15 of take 0 at least
  CHECK(clustered == want);
}

TEST_CASE("Info and Clip flag the mirrors and name each clip's counterpart, and Info lists the tags") {
  const posetree::IndexContents c = tagged_library(26);
  const Index index = serve(c, false, "filter-info.ptree");
  auto ws = std::make_unique<posetree::daemon::Workspace>();
  fb::FlatBufferBuilder b;
  const Answer info =
      ask(*index, pr::RequestBody::InfoRequest, pr::CreateInfoRequest(b), b, *ws,
          [&](const pr::Response& r, Answer&) {
            const auto* reply = r.body_as_InfoResponse();
            REQUIRE(reply->tags()->size() == kTags.size());
            for (std::size_t t = 0; t < kTags.size(); ++t)
              CHECK(reply->tags()->Get(t)->str() == kTags[t]);
            for (int clip = 0; clip < kTakes; ++clip) {
              const pr::ClipInfo* ci = reply->clips()->Get(clip);
              CHECK(ci->mirrored() == (clip >= kTakes / 2));
              CHECK(ci->mirror() == c.clip_mirrors.counterpart[clip]);
              REQUIRE(ci->tags()->size() == c.clip_tags.of_clip[clip].size());
              for (std::uint32_t t = 0; t < ci->tags()->size(); ++t)
                CHECK(ci->tags()->Get(t)->str() == kTags[c.clip_tags.of_clip[clip][t]]);
            }
          });
  REQUIRE(info.status == pr::StatusCode::Ok);
  for (const std::uint32_t clip : {1u, 13u}) {
    fb::FlatBufferBuilder cb;
    bool mirrored = false;
    const Answer a = ask(
        *index, pr::RequestBody::ClipRequest, pr::CreateClipRequest(cb, clip, 0, 5), cb, *ws,
        [&](const pr::Response& r, Answer&) { mirrored = r.body_as_ClipResponse()->mirrored(); });
    REQUIRE(a.status == pr::StatusCode::Ok);
    CHECK(mirrored == (clip == 13));
  }
}
