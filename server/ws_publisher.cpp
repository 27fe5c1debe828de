#include "server/ws_publisher.hpp"

#include <algorithm>
#include <atomic>

namespace legik::server {
namespace {
// Beyond this many live messages a new string is made and not kept (pool growth is bounded).
constexpr std::size_t kMaxPool = 512;
constexpr std::size_t kMinCapacity = 4096;
}  // namespace

SharedText MessagePool::make(std::string_view text) {
  for (auto& s : pool_) {
    if (s.use_count() == 1) {
      // The last other holder (perhaps a sender thread) released it with an acq_rel decrement:
      // this fence orders its reads of the text before the overwrite.
      std::atomic_thread_fence(std::memory_order_acquire);
      s->assign(text.data(), text.size());
      return s;
    }
  }
  // Room for the texts of other subscriptions and frames that grow a little (more joints seen),
  // so that reused strings do not reallocate once the pool has warmed up.
  auto s = std::make_shared<std::string>();
  s->reserve(std::max(kMinCapacity, 2 * text.size()));
  s->assign(text.data(), text.size());
  if (pool_.size() < kMaxPool) pool_.push_back(s);
  return s;
}

void WsPublisher::add(std::shared_ptr<WsClient> client) {
  clients_.push_back(std::move(client));
  groups_.reserve(clients_.size());
}

void WsPublisher::remove(const WsClient* client) noexcept {
  std::erase_if(clients_, [client](const auto& c) { return c.get() == client; });
}

void WsPublisher::publish(const FrameRecord& frame) {
  groups_.clear();
  bool first = writes_inline_;
  // send() may not remove clients synchronously, but iterate over indices to be safe.
  for (std::size_t i = 0; i < clients_.size(); ++i) {
    const std::shared_ptr<WsClient> client = clients_[i];
    const Subscription& sub = client->subscription();
    if (!sub.wants_seq(frame.seq)) continue;
    auto it = std::find_if(groups_.begin(), groups_.end(),
                           [&sub](const auto& g) { return g.first.same_content(sub); });
    if (it == groups_.end()) {
      groups_.emplace_back(sub, pool_.make(writer_.write(frame, info_, sub)));
      it = groups_.end() - 1;
    }
    if (first) {
      first = false;
      metrics_.first_send_us.record(static_cast<double>(realtime_ns() - frame.t.rx_ns) / 1000.0);
    }
    client->send(it->second, true);
  }
  groups_.clear();
}

void WsPublisher::warm(const FrameRecord& frame) noexcept {
  if (clients_.empty()) return;
  try {
    (void)writer_.write(frame, info_, clients_.front()->subscription());
  } catch (...) {  // the buffer grew past what it held (bad_alloc): the next publish() reports it
  }
}

bool WsPublisher::ready_for_next() const noexcept {
  const auto now = std::chrono::steady_clock::now();
  return std::none_of(clients_.begin(), clients_.end(),
                      [now](const auto& c) { return c->holds_back(now); });
}

void WsPublisher::send_stats() {
  for (std::size_t i = 0; i < clients_.size(); ++i) {
    const std::shared_ptr<WsClient> client = clients_[i];
    if (!client->subscription().stats) continue;
    client->send(std::make_shared<const std::string>(stats_message(metrics_, client->stats())), false);
  }
}

void WsPublisher::broadcast(const SharedText& text) {
  for (std::size_t i = 0; i < clients_.size(); ++i) {
    const std::shared_ptr<WsClient> client = clients_[i];
    client->send(text, false);
  }
}

void WsPublisher::close_all() {
  const auto clients = std::move(clients_);
  clients_.clear();
  for (const auto& c : clients) c->close_going_away();
}

std::vector<ClientStats> WsPublisher::client_stats() const {
  std::vector<ClientStats> out;
  out.reserve(clients_.size());
  for (const auto& c : clients_) out.push_back(c->stats());
  return out;
}

}  // namespace legik::server
