#include "reply_budget.h"

#include <cstdlib>
#include <cstring>
#include <new>

namespace posetree::daemon {
namespace {

// Sits in front of the payload in one allocation; the free callback reads it back.
struct Charge {
  std::shared_ptr<QueuedBytes> client;
  std::atomic<std::int64_t>* total;
  std::int64_t bytes;
};

constexpr std::size_t kHeader = (sizeof(Charge) + 15) & ~std::size_t{15};

void give_back(void* /*data*/, void* hint) {
  auto* charge = static_cast<Charge*>(hint);
  charge->total->fetch_sub(charge->bytes, std::memory_order_relaxed);
  charge->client->replies.fetch_sub(1, std::memory_order_relaxed);
  charge->client->bytes.fetch_sub(charge->bytes, std::memory_order_relaxed);
  charge->~Charge();
  std::free(charge);
}

}  // namespace

ReplyBudget::ReplyBudget(std::uint64_t per_client, std::uint64_t total,
                         std::atomic<std::int64_t>& queued)
    : per_client_(static_cast<std::int64_t>(per_client)),
      total_(static_cast<std::int64_t>(total)),
      queued_(queued) {}

ReplyBudget::Verdict ReplyBudget::judge(const QueuedBytes& client, std::size_t size) const {
  const std::int64_t cost = static_cast<std::int64_t>(size) + kOverhead;
  const std::int64_t mine = client.bytes.load(std::memory_order_relaxed);
  if (mine == 0 && cost <= kAlwaysQueued) return Verdict::kQueue;
  if (mine + cost <= per_client_ && queued_.load(std::memory_order_relaxed) + cost <= total_)
    return Verdict::kQueue;
  return mine == 0 ? Verdict::kRefuse : Verdict::kDrop;
}

zmq::message_t ReplyBudget::message(const std::shared_ptr<QueuedBytes>& client, const void* data,
                                    std::size_t size) {
  void* block = std::malloc(kHeader + size);
  if (block == nullptr) throw std::bad_alloc();
  const std::int64_t cost = static_cast<std::int64_t>(size) + kOverhead;
  auto* charge = new (block) Charge{client, &queued_, cost};
  auto* payload = static_cast<unsigned char*>(block) + kHeader;
  if (size > 0) std::memcpy(payload, data, size);
  queued_.fetch_add(cost, std::memory_order_relaxed);
  client->bytes.fetch_add(cost, std::memory_order_relaxed);
  client->replies.fetch_add(1, std::memory_order_relaxed);
  return zmq::message_t(payload, size, give_back, charge);
}

}  // namespace posetree::daemon
