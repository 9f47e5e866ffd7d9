#include "filter_fixtures.h"

#include <algorithm>
#include <cmath>

#include <catch2/catch.hpp>

#include "posetree/build/code_lists_builder.h"
#include "posetree/build/code_quantizer.h"
#include "served_contents.h"

namespace posetree::test::filters {

using posetree::kCodeDimension;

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

fb::Offset<pr::Filter> build_filter(fb::FlatBufferBuilder& b, const Filter& f) {
  const auto include = b.CreateVectorOfStrings(f.include);
  const auto exclude = b.CreateVectorOfStrings(f.exclude);
  const auto ranges = b.CreateVectorOfStructs(f.ranges);
  return pr::CreateFilter(b, include, exclude, ranges, f.mirroring);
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

}  // namespace posetree::test::filters
