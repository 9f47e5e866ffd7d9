#include "peer_table.h"

#include <algorithm>

namespace posetree::daemon {
namespace {

constexpr auto kFirstStall = std::chrono::milliseconds(10);
constexpr auto kLongestStall = std::chrono::milliseconds(2000);

}  // namespace

bool PeerTable::stalled(const std::string& peer, Clock::time_point now) const {
  const auto it = peers_.find(peer);
  return it != peers_.end() && now < it->second.stalled_until;
}

void PeerTable::reply_dropped(const std::string& peer, Clock::time_point now) {
  Peer& p = peers_[peer];
  p.backoff = p.backoff == Clock::duration{}
                  ? Clock::duration(kFirstStall)
                  : std::min<Clock::duration>(2 * p.backoff, kLongestStall);
  p.stalled_until = now + p.backoff;
  if (p.unread_since == Clock::time_point{}) p.unread_since = now;
}

void PeerTable::reply_queued(const std::string& peer) {
  const auto it = peers_.find(peer);
  if (it == peers_.end()) return;
  it->second.backoff = Clock::duration{};
  it->second.unread_since = Clock::time_point{};
}

void PeerTable::replies_unread(const std::string& peer, Clock::time_point now) {
  Peer& p = peers_[peer];
  if (p.unread_since == Clock::time_point{}) p.unread_since = now;
}

PeerTable::Clock::duration PeerTable::unread_for(const std::string& peer,
                                                 Clock::time_point now) const {
  const auto it = peers_.find(peer);
  if (it == peers_.end() || it->second.unread_since == Clock::time_point{}) return {};
  return now - it->second.unread_since;
}

bool PeerTable::mark_disconnected(const std::string& peer) {
  Peer& p = peers_[peer];
  if (p.disconnected) return false;
  p.disconnected = true;
  return true;
}

bool PeerTable::admit(const std::string& peer, unsigned limit) {
  Peer& p = peers_[peer];
  if (p.in_flight >= limit) return false;
  ++p.in_flight;
  return true;
}

void PeerTable::finished(const std::string& peer) {
  const auto it = peers_.find(peer);
  if (it != peers_.end() && it->second.in_flight > 0) --it->second.in_flight;
}

const std::shared_ptr<QueuedBytes>& PeerTable::queued(const std::string& peer) {
  return peers_[peer].queued;
}

void PeerTable::sweep(Clock::time_point now) {
  for (auto it = peers_.begin(); it != peers_.end();) {
    const Peer& p = it->second;
    const bool idle = p.in_flight == 0 && now >= p.stalled_until + kLongestStall &&
                      p.queued->bytes.load(std::memory_order_relaxed) == 0;
    it = idle ? peers_.erase(it) : std::next(it);
  }
}

}  // namespace posetree::daemon
