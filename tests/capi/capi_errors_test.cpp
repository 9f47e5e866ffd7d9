// Failures come back as a status and a message naming what was wrong; short buffers say how long
// they must be; structs from another header version are read or refused, never misread.
#include <cstdio>
#include <string>
#include <vector>

#include "capi_support.h"
#include "test_support.h"

using namespace posetree::capi_test;

namespace {

std::string message() {
  return posetree_last_message();
}

}  // namespace

TEST_CASE("a file that is not an index is refused with BAD_INDEX naming it") {
  const std::string path = posetree::test::write_temp_file("not-an-index.ptree", "hello");
  posetree_index* index = reinterpret_cast<posetree_index*>(1);
  CHECK(posetree_open(path.c_str(), nullptr, &index) == POSETREE_BAD_INDEX);
  CHECK(index == nullptr);
  CHECK(message().find("not-an-index.ptree") != std::string::npos);
  CHECK(posetree_open("/no/such/file.ptree", nullptr, &index) == POSETREE_BAD_INDEX);
  CHECK(message().find("/no/such/file.ptree") != std::string::npos);
  CHECK(posetree_open(nullptr, nullptr, &index) == POSETREE_INVALID_ARGUMENT);
  posetree_close(nullptr);  // harmless
}

TEST_CASE("the handler's refusals keep their status and message") {
  Handle h(kTinyIndex);
  posetree_info info;
  posetree_info_init(&info);
  REQUIRE(posetree_get_info(h.index, &info) == POSETREE_OK);
  posetree_match matches[4];
  posetree_knn_request q;
  posetree_knn_request_init(&q);
  q.frame = {info.clip_count, 0};
  posetree_knn_result r;
  posetree_knn_result_init(&r);
  r.matches = matches;
  r.match_capacity = 4;
  CHECK(posetree_knn(h.index, &q, &r) == POSETREE_OUT_OF_RANGE);
  CHECK(message().find("clip " + std::to_string(info.clip_count)) != std::string::npos);
  q.frame = {0, 0};
  q.k = 0;
  CHECK(posetree_knn(h.index, &q, &r) == POSETREE_INVALID_ARGUMENT);
  q.k = 5;
  q.query = 9;
  CHECK(posetree_knn(h.index, &q, &r) == POSETREE_INVALID_ARGUMENT);
  CHECK(message().find("query 9") != std::string::npos);

  posetree_center_request c;
  posetree_center_request_init(&c);
  c.exemplar = -5;
  posetree_center_result cr;
  posetree_center_result_init(&cr);
  CHECK(posetree_center_view(h.index, &c, &cr) == POSETREE_OUT_OF_RANGE);
  CHECK(message().find("exemplar -5") != std::string::npos);

  posetree_region_request g;
  posetree_region_request_init(&g);
  g.node_count = 3;  // with no array
  posetree_region_result gr;
  posetree_region_result_init(&gr);
  CHECK(posetree_region(h.index, &g, &gr) == POSETREE_INVALID_ARGUMENT);
  CHECK(message().find("nodes is NULL") != std::string::npos);
  CHECK(posetree_region(nullptr, &g, &gr) == POSETREE_INVALID_HANDLE);
}

TEST_CASE("a short buffer gets what fits and the count it needed") {
  Handle h(kTinyIndex);
  posetree_match matches[3] = {};
  posetree_knn_request q;
  posetree_knn_request_init(&q);
  q.frame = {0, 10};
  q.k = 8;
  posetree_knn_result r;
  posetree_knn_result_init(&r);
  r.matches = matches;
  r.match_capacity = 3;
  CHECK(posetree_knn(h.index, &q, &r) == POSETREE_BUFFER_TOO_SMALL);
  CHECK(r.match_count == 8);
  CHECK(matches[0].frame == 10);
  CHECK(message().find("matches needs 8") != std::string::npos);

  // No buffer at all asks for the size only.
  posetree_center_request c;
  posetree_center_request_init(&c);
  posetree_center_result cr;
  posetree_center_result_init(&cr);
  CHECK(posetree_center_view(h.index, &c, &cr) == POSETREE_BUFFER_TOO_SMALL);
  posetree_info info;
  posetree_info_init(&info);
  REQUIRE(posetree_get_info(h.index, &info) == POSETREE_OK);
  CHECK(cr.edge_count_count == info.exemplar_count);
}

TEST_CASE("structs of an older header are read as far as they go, unknown sizes refused") {
  Handle h(kTinyIndex);
  posetree_info info;
  posetree_info_init(&info);
  info.struct_size = offsetof(posetree_info, fps);  // a caller that knew only frame_count
  info.fps = -1;
  REQUIRE(posetree_get_info(h.index, &info) == POSETREE_OK);
  CHECK(info.frame_count > 0);
  CHECK(info.fps == -1);  // beyond its struct: untouched
  CHECK(info.struct_size == offsetof(posetree_info, fps));

  posetree_clip_request q;
  posetree_clip_request_init(&q);
  q.struct_size = sizeof q + 8;  // a newer header's
  posetree_positions_result r;
  posetree_positions_result_init(&r);
  CHECK(posetree_clip(h.index, &q, &r) == POSETREE_INVALID_HANDLE);
  CHECK(message().find("struct_size") != std::string::npos);
  q.struct_size = 0;
  CHECK(posetree_clip(h.index, &q, &r) == POSETREE_INVALID_HANDLE);
}

TEST_CASE("status names are stable words") {
  CHECK(std::string(posetree_status_name(POSETREE_OUT_OF_RANGE)) == "out of range");
  CHECK(std::string(posetree_status_name(static_cast<posetree_status>(999))) == "unknown status");
  CHECK(posetree_api_version() == POSETREE_API_VERSION);
}
