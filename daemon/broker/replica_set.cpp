#include "replica_set.h"

#include <algorithm>

#include "posetree/protocol/protocol.h"

namespace posetree::broker {

ReplicaSet::ReplicaSet(std::string pinned_build, Clock::duration expiry)
    : pinned_(std::move(pinned_build)), build_(pinned_), expiry_(expiry) {}

ReplicaSet::Replica* ReplicaSet::find(const std::string& id) {
  for (Replica& r : replicas_)
    if (r.id == id) return &r;
  return nullptr;
}

std::string ReplicaSet::admit(const std::string& id, const daemon::replica::Control& ready,
                              Clock::time_point now) {
  if (ready.protocol != protocol::kProtocolVersion)
    return "the replica answers protocol " + std::to_string(ready.protocol) +
           ", the broker forwards protocol " + std::to_string(protocol::kProtocolVersion);
  Replica* known = find(id);
  // The only replica may bring a build of its own (a reload) if it fits --build-id: the whole
  // identity, or the build id alone (then any digest, which every later replica must share).
  const bool alone = replicas_.empty() || (known != nullptr && replicas_.size() == 1);
  const bool fits_pin =
      pinned_.empty() || ready.text == pinned_ ||
      (pinned_.find('/') == std::string::npos && ready.text.rfind(pinned_ + "/", 0) == 0);
  if (ready.text != build_ && !(alone && fits_pin)) {
    if (known != nullptr) remove(id);
    return "it serves build " + ready.text + ", the set serves build " +
           (build_.empty() ? pinned_ : build_) +
           (pinned_.empty() ? " (the first replica's)" : " (--build-id)") +
           ": every replica must map the same index file";
  }
  build_ = ready.text;
  if (known == nullptr) {
    replicas_.push_back({id, ready.text, ready.capacity, 0, now + expiry_, Clock::time_point{}});
  } else {
    known->build = ready.text;
    known->capacity = ready.capacity;
    known->expires = now + expiry_;
  }
  return {};
}

bool ReplicaSet::heard(const std::string& id, Clock::time_point now) {
  Replica* r = find(id);
  if (r == nullptr) return false;
  r->expires = now + expiry_;
  return true;
}

ReplicaSet::Replica* ReplicaSet::pick() {
  Replica* best = nullptr;
  for (Replica& r : replicas_) {
    if (r.in_flight >= r.capacity) continue;
    if (best == nullptr) {
      best = &r;
      continue;
    }
    const unsigned room = r.capacity - r.in_flight, best_room = best->capacity - best->in_flight;
    if (room > best_room || (room == best_room && r.last_used < best->last_used)) best = &r;
  }
  return best;
}

void ReplicaSet::started(Replica& replica, Clock::time_point now) {
  ++replica.in_flight;
  replica.last_used = now;
}

void ReplicaSet::finished(const std::string& id) {
  Replica* r = find(id);
  if (r != nullptr && r->in_flight > 0) --r->in_flight;
}

bool ReplicaSet::remove(const std::string& id) {
  const auto it = std::find_if(replicas_.begin(), replicas_.end(),
                               [&](const Replica& r) { return r.id == id; });
  if (it == replicas_.end()) return false;
  replicas_.erase(it);
  if (replicas_.empty()) build_ = pinned_;  // the next replica sets it again
  return true;
}

std::vector<std::string> ReplicaSet::expire(Clock::time_point now) {
  std::vector<std::string> gone;
  for (const Replica& r : replicas_)
    if (r.expires <= now) gone.push_back(r.id);
  for (const std::string& id : gone) remove(id);
  return gone;
}

ReplicaSet::Clock::time_point ReplicaSet::next_expiry() const {
  Clock::time_point next = Clock::time_point::max();
  for (const Replica& r : replicas_) next = std::min(next, r.expires);
  return next;
}

std::string hex_id(const std::string& id) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (const unsigned char c : id) {
    out.push_back(digits[c >> 4]);
    out.push_back(digits[c & 15]);
  }
  return out;
}

}  // namespace posetree::broker
