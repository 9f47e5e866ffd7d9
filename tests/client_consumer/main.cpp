// Asks a running posetreed for its Info and one KNN answer through the installed client library.
#include <cstdio>

#include <posetree/client/client.h>

int main(int argc, char** argv) {
  if (argc != 2) return std::fprintf(stderr, "usage: consumer ENDPOINT\n"), 2;
  posetree::client::Client client(argv[1]);
  const posetree::client::Reply info = client.info();
  if (!info.ok()) return std::fprintf(stderr, "info: %s\n", info.error().c_str()), 1;
  const auto* body = info.body<posetree::protocol::InfoResponse>();
  posetree::client::KnnOptions options;
  options.k = 3;
  const posetree::client::Reply knn = client.knn_frame(posetree::protocol::FrameRef(0, 0), options);
  if (!knn.ok()) return std::fprintf(stderr, "knn: %s\n", knn.error().c_str()), 1;
  const auto* first = knn.body<posetree::protocol::KnnResponse>()->matches()->Get(0);
  std::printf("frames %llu exemplars %u first match %u:%u\n",
              static_cast<unsigned long long>(body->frame_count()), body->exemplar_count(),
              first->clip(), first->frame());
  return 0;
}
