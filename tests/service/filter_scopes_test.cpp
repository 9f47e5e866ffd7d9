// Filters beyond KNN: Region and Recluster keep only the allowed frames, and Info and Clip show the
// tags and mirrors the filters read.
#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "filter_fixtures.h"
#include "posetree/daemon/query_handler.h"
#include "posetree/format/index_contents.h"

namespace {

using namespace posetree::test::filters;
using posetree::kCodeDimension;

}  // namespace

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

TEST_CASE(
    "Info and Clip flag the mirrors and name each clip's counterpart, and Info lists the tags") {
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
