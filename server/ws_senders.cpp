#include "server/ws_senders.hpp"

#include <algorithm>

#include <boost/asio/post.hpp>

namespace legik::server {

void SenderThread::deliver(std::shared_ptr<WsClient> client, SharedText text, Kind kind) {
  bool post = false;
  {
    const std::lock_guard lock(mutex_);
    inbox_.push_back({std::move(client), std::move(text), kind});
    post = !drain_posted_;
    drain_posted_ = true;
  }
  if (post) asio::post(io_, [this] { drain(); });
}

void SenderThread::drain() {
  if (next_ == draining_.size()) {
    draining_.clear();  // releases the clients and texts here
    next_ = 0;
    const std::lock_guard lock(mutex_);
    std::swap(inbox_, draining_);
    if (draining_.empty()) {
      drain_posted_ = false;
      return;
    }
  }
  seen_.clear();
  for (; next_ < draining_.size(); ++next_) {
    Delivery& d = draining_[next_];
    if (std::find(seen_.begin(), seen_.end(), d.client.get()) != seen_.end()) break;  // next pass
    seen_.push_back(d.client.get());
    if (d.kind == Kind::Reply) {
      d.client->send_reply(std::move(d.text));
    } else {
      d.client->send(std::move(d.text), d.kind == Kind::Frame);
    }
    d = {};
  }
  asio::post(io_, [this] { drain(); });  // after the write completions this pass posted
}

SenderThreads::SenderThreads(std::size_t count) {
  for (std::size_t i = 0; i < std::max<std::size_t>(count, 1); ++i) {
    threads_.push_back(std::make_unique<SenderThread>());
    work_.push_back(asio::make_work_guard(threads_.back()->io()));
  }
  for (auto& t : threads_) {
    t->thread_ = std::thread([&io = t->io()] { io.run(); });
  }
}

SenderThreads::~SenderThreads() { stop(); }

SenderThread& SenderThreads::assign() {
  auto least = std::min_element(threads_.begin(), threads_.end(), [](const auto& a, const auto& b) {
    return a->sessions.load(std::memory_order_relaxed) < b->sessions.load(std::memory_order_relaxed);
  });
  (*least)->sessions.fetch_add(1, std::memory_order_relaxed);
  return **least;
}

void SenderThreads::stop() {
  work_.clear();
  for (auto& t : threads_) {
    t->io().stop();
    if (t->thread_.joinable()) t->thread_.join();
  }
}

std::vector<std::size_t> SenderThreads::sessions() const {
  std::vector<std::size_t> out;
  for (const auto& t : threads_) out.push_back(t->sessions.load(std::memory_order_relaxed));
  return out;
}

std::size_t ws_thread_count(std::size_t configured) noexcept {
  if (configured > 0) return configured;
  // One core stays with the server thread (source, solve, serialisation): on 2 cores that is no
  // sender thread at all, which measured better than two there (docs/benchmarks.md, issue 17).
  const unsigned cores = std::thread::hardware_concurrency();
  return cores > 2 ? cores - 1 : 1;
}

}  // namespace legik::server
