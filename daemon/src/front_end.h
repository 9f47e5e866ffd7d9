// The daemon's main loop's share of the work: requests taken from the front end's socket and
// answered there or handed to the workers, workers' replies forwarded, within each peer's limits.
#pragma once

#include <memory>

#include <zmq.hpp>

#include "front_end_security.h"
#include "message_frames.h"
#include "peer_table.h"
#include "posetree/daemon/query_handler.h"
#include "replica_link.h"
#include "reply_budget.h"
#include "server_state.h"
#include "worker_pool.h"
#include "zap_handler.h"

namespace posetree::daemon {

// The front end: the main loop's sockets, tables and buffers.
struct FrontEnd {
  zmq::socket_t& socket;
  WorkerPool& pool;
  Shared& shared;
  ReplyBudget budget;
  std::shared_ptr<const KeySet> keys;  // null: no list of client keys to check requests against
  PeerTable peers;
  Workspace ws;
  Frames frames;
  ReplicaLink* link;          // null unless a replica behind posetree-broker
  ZapHandler* zap = nullptr;  // refuses the keys (addresses) of clients disconnected unread
};

// Takes the requests waiting, a batch at most, and stops early for a worker's reply.
void take_requests(FrontEnd& front);
// Forwards one worker's reply to its client; drops the queued work whose clients gave up.
void take_worker_message(FrontEnd& front);

}  // namespace posetree::daemon
