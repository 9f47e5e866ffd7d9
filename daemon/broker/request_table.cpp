#include "request_table.h"

#include <algorithm>

namespace posetree::broker {

bool RequestTable::admits(const std::string& client) const {
  const auto it = per_client_.find(client);
  return it == per_client_.end() || it->second < max_per_client_;
}

void RequestTable::enqueue(PendingRequest request, bool front) {
  request.replica.clear();
  if (front)
    queue_.push_front(std::move(request));
  else {
    ++per_client_[request.client()];
    queue_.push_back(std::move(request));
  }
}

PendingRequest RequestTable::take_queued() {
  PendingRequest request = std::move(queue_.front());
  queue_.pop_front();
  return request;
}

RequestTable::Clock::time_point RequestTable::next_wait_end() const {
  Clock::time_point next = Clock::time_point::max();
  for (const PendingRequest& r : queue_) next = std::min(next, r.wait_until);
  return next;
}

std::vector<PendingRequest> RequestTable::take_waited_out(Clock::time_point now) {
  std::vector<PendingRequest> out;
  for (auto it = queue_.begin(); it != queue_.end();) {
    if (it->wait_until <= now) {
      release(*it);
      out.push_back(std::move(*it));
      it = queue_.erase(it);
    } else {
      ++it;
    }
  }
  return out;
}

void RequestTable::sent(std::uint64_t tag, PendingRequest request) {
  in_flight_.emplace(tag, std::move(request));
}

bool RequestTable::answered(std::uint64_t tag, const std::string& replica, PendingRequest& out) {
  const auto it = in_flight_.find(tag);
  if (it == in_flight_.end() || it->second.replica != replica) return false;
  out = std::move(it->second);
  in_flight_.erase(it);
  release(out);
  return true;
}

std::vector<PendingRequest> RequestTable::take_from(const std::string& replica) {
  std::vector<std::pair<std::uint64_t, PendingRequest>> taken;
  for (auto it = in_flight_.begin(); it != in_flight_.end();) {
    if (it->second.replica == replica) {
      taken.emplace_back(it->first, std::move(it->second));
      it = in_flight_.erase(it);
    } else {
      ++it;
    }
  }
  // Tags count up, so this is the order they were sent in.
  std::sort(taken.begin(), taken.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<PendingRequest> out;
  for (auto& [tag, request] : taken) out.push_back(std::move(request));
  return out;
}

std::vector<PendingRequest> RequestTable::take_abandoned(Clock::time_point now) {
  std::vector<PendingRequest> out;
  for (auto it = in_flight_.begin(); it != in_flight_.end();) {
    if (it->second.give_up <= now) {
      release(it->second);
      out.push_back(std::move(it->second));
      it = in_flight_.erase(it);
    } else {
      ++it;
    }
  }
  return out;
}

void RequestTable::release(const PendingRequest& request) {
  const auto it = per_client_.find(request.client());
  if (it == per_client_.end()) return;
  if (--it->second == 0) per_client_.erase(it);
}

}  // namespace posetree::broker
