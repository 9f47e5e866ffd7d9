// What the broker did with the requests and replicas it saw, logged when it stops.
#pragma once

#include <cstdint>
#include <string>

namespace posetree::broker {

struct BrokerCounts {
  std::uint64_t requests = 0, answered = 0;
  std::uint64_t busy = 0, unavailable = 0;  // our own error replies
  std::uint64_t resent = 0;                 // requests a lost replica had, sent to another
  std::uint64_t late_replies = 0;           // replies to requests given up or sent again
  std::uint64_t abandoned = 0;              // requests a replica never answered
  std::uint64_t dropped_replies = 0;        // replies to clients that left or do not read
  std::uint64_t refused_replicas = 0, refused_auth = 0;
  std::uint64_t malformed_client = 0, malformed_replica = 0;

  std::string summary() const {
    return "requests " + std::to_string(requests) + ", answered " + std::to_string(answered) +
           ", busy " + std::to_string(busy) + ", unavailable " + std::to_string(unavailable) +
           ", resent " + std::to_string(resent) + ", late replies " + std::to_string(late_replies) +
           ", abandoned " + std::to_string(abandoned) + ", dropped replies " +
           std::to_string(dropped_replies) + ", refused replicas " +
           std::to_string(refused_replicas) + ", refused keys " + std::to_string(refused_auth) +
           ", malformed from clients " + std::to_string(malformed_client) + ", from replicas " +
           std::to_string(malformed_replica);
  }
};

}  // namespace posetree::broker
