#include "error_reply.h"

namespace posetree::web {

std::vector<std::uint8_t> error_reply(std::uint64_t id, protocol::StatusCode status,
                                      const std::string& message) {
  flatbuffers::FlatBufferBuilder b(256 + message.size());
  const auto text = b.CreateString(message);
  protocol::ResponseBuilder response(b);
  response.add_id(id);
  response.add_status(status);
  response.add_message(text);
  b.Finish(response.Finish(), protocol::kResponseIdentifier);
  return {b.GetBufferPointer(), b.GetBufferPointer() + b.GetSize()};
}

}  // namespace posetree::web
