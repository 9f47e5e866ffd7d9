// A stream's asks answered out of order, by a stand-in daemon that answers the last first: each
// answer is reported for the frame whose ask it answers, as the daemon's two workers may reorder.
#include <vector>

#include <catch2/catch.hpp>
#include <zmq.hpp>

#include "posetree/client/live_stream.h"
#include "posetree/protocol/verified_request.h"

namespace {

namespace fb = flatbuffers;
namespace pr = posetree::protocol;

// A ROUTER that takes requests and answers each with one match whose frame is the request's id.
struct StandIn {
  zmq::context_t context;
  zmq::socket_t socket{context, zmq::socket_type::router};
  StandIn() {
    socket.set(zmq::sockopt::linger, 0);
    socket.bind("tcp://127.0.0.1:*");
  }
  std::string endpoint() { return socket.get(zmq::sockopt::last_endpoint); }
  // [peer, empty, request]; the request's id.
  std::uint64_t receive(std::string& peer) {
    std::vector<zmq::message_t> frames;
    for (bool more = true; more;) {
      frames.emplace_back();
      REQUIRE(socket.recv(frames.back()));
      more = frames.back().more();
    }
    REQUIRE(frames.size() == 3);
    peer = frames[0].to_string();
    std::vector<std::uint64_t> copy;
    const pr::Request* request = pr::verified_request(frames[2].data(), frames[2].size(), copy);
    REQUIRE(request != nullptr);
    return request->id();
  }
  void answer(const std::string& peer, std::uint64_t id) {
    fb::FlatBufferBuilder b;
    const pr::Match match(7, static_cast<std::uint32_t>(id), 0.5f);
    const auto matches = b.CreateVectorOfStructs(&match, 1);
    const auto knn = pr::CreateKnnResponse(b, matches);
    b.Finish(pr::CreateResponse(b, id, pr::StatusCode::Ok, 0, pr::ResponseBody::KnnResponse,
                                knn.Union()),
             pr::kResponseIdentifier);
    socket.send(zmq::buffer(peer), zmq::send_flags::sndmore);
    socket.send(zmq::const_buffer(nullptr, 0), zmq::send_flags::sndmore);
    socket.send(zmq::const_buffer(b.GetBufferPointer(), b.GetSize()), zmq::send_flags::none);
  }
};

}  // namespace

TEST_CASE("a stream's asks answered out of order are each reported for their own frame") {
  StandIn daemon;
  posetree::client::Client client(daemon.endpoint(), 3000);
  posetree::client::StreamOptions options;
  options.rate = 30;  // the index's rate: a 61-frame window, warm after 30 frames
  options.max_in_flight = 3;
  posetree::client::LiveStream stream(client, options, 61, 30);
  const std::vector<float> pose(48, 0.25f);
  for (int f = 0; f < 33; ++f) stream.push(pose.data());
  REQUIRE(stream.in_flight() == 3);  // frames 30, 31 and 32
  std::string peer;
  std::vector<std::uint64_t> ids;
  for (int i = 0; i < 3; ++i) ids.push_back(daemon.receive(peer));
  CHECK(ids[1] == ids[0] + 1);
  CHECK(ids[2] == ids[0] + 2);
  for (int i = 2; i >= 0; --i) daemon.answer(peer, ids[static_cast<std::size_t>(i)]);
  std::vector<std::pair<std::uint64_t, std::uint64_t>> answers;  // frame, the answer's id
  while (stream.awaiting())
    stream.poll(3000, [&](const posetree::client::StreamMatch& m, const std::string& error) {
      REQUIRE(error.empty());
      answers.emplace_back(m.frame, m.knn->matches()->Get(0)->frame());
    });
  using Answer = std::pair<std::uint64_t, std::uint64_t>;
  CHECK(answers == std::vector<Answer>{{32, ids[2]}, {31, ids[1]}, {30, ids[0]}});
  CHECK(stream.counters().answered == 3);
  CHECK(stream.counters().dropped == 0);
}
