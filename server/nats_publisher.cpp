#include "server/nats_publisher.hpp"

#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <stdexcept>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "server/subscription.hpp"

#if LEGIK_HAVE_NATS
#include <nats/nats.h>
#endif

namespace legik::server {

std::string default_nats_prefix(const std::string& session) {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0 || host[0] == '\0') std::snprintf(host, sizeof host, "host");
  std::string token(host);
  for (char& ch : token) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '-' || ch == '_';
    if (!ok) ch = '_';
  }
  return "legik." + token + "." + session;
}

#if LEGIK_HAVE_NATS

namespace {

void check(natsStatus s, const char* what) {
  if (s != NATS_OK) throw std::runtime_error(fmt::format("NATS {}: {}", what, natsStatus_GetText(s)));
}

}  // namespace

struct NatsPublisher::Connection {
  NatsPublisher* owner = nullptr;
  natsOptions* options = nullptr;
  natsConnection* nc = nullptr;
  natsSubscription* hello_sub = nullptr;
  std::string url;
  std::atomic<bool> closing{false};  //!< our own close: not a transition to log

  // libnats delivers a connection's callbacks on its own thread, after natsConnection_Close has
  // returned; the closed callback comes last, once per connection. The hello subscription's
  // messages come on the subscription's own delivery thread, which may be inside
  // on_hello_request while the subscription is destroyed; its completion callback runs once
  // that thread has returned from the last one. release() waits for both, so that no callback
  // runs on a Connection (or its owner) that has been destroyed.
  static constexpr auto kCloseWait = std::chrono::seconds(2);
  std::mutex closed_mutex;
  std::condition_variable closed_cv;
  std::uint64_t closed_seen = 0;  //!< closed callbacks delivered (guarded by closed_mutex)
  std::uint64_t released = 0;     //!< connections closed or replaced (each one closed callback)
  std::uint64_t subs_done = 0;    //!< hello subscriptions whose last callback has returned
  std::uint64_t subs_opened = 0;  //!< hello subscriptions with a completion callback set

  ~Connection() {
    closing = true;
    release();
    if (options != nullptr) natsOptions_Destroy(options);
  }

  //! Closes the connection; true once libnats has delivered its last callback for every
  //! connection closed so far, false when that did not happen within kCloseWait.
  bool release() noexcept {
    if (hello_sub != nullptr) natsSubscription_Destroy(hello_sub);
    hello_sub = nullptr;
    if (nc != nullptr) {
      natsConnection_Close(nc);
      natsConnection_Destroy(nc);
      ++released;
    }
    nc = nullptr;
    std::unique_lock lock(closed_mutex);
    return closed_cv.wait_for(lock, kCloseWait,
                              [this] { return closed_seen >= released && subs_done >= subs_opened; });
  }

  //! Connects (or starts libnats' retries: NATS_NOT_YET_CONNECTED) and subscribes to the hello
  //! requests. Any other status is a configuration libnats refuses.
  natsStatus dial(const std::string& hello_subject) {
    natsStatus s = natsConnection_Connect(&nc, options);
    if (s == NATS_OK) on_connected(nc, this);
    if (s != NATS_OK && s != NATS_NOT_YET_CONNECTED) return s;
    const natsStatus sub = natsConnection_Subscribe(&hello_sub, nc, hello_subject.c_str(), &on_hello_request, this);
    if (sub != NATS_OK) return sub;
    if (natsSubscription_SetOnCompleteCB(hello_sub, &on_hello_done, this) == NATS_OK) {
      std::lock_guard lock(closed_mutex);
      ++subs_opened;
    }
    return s;
  }

  //! libnats (3.4.1, Debian's) closes a connection for good when the server accepted the TCP
  //! connection but never completed the NATS handshake (no INFO within its 2 s timeout), and does
  //! not dial again, whatever the reconnect options say. The sender thread calls this on each
  //! pass (at least once a second: the stats wake it): a closed connection that is not ours to
  //! close is replaced by a new one, at most once per kRedialEvery.
  void redial_if_closed(const std::string& hello_subject) {
    if (closing || nc == nullptr || natsConnection_Status(nc) != NATS_CONN_STATUS_CLOSED) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_redial < kRedialEvery) return;
    last_redial = now;
    if (redials++ == 0) {
      spdlog::warn("NATS: libnats closed the connection to {} (no NATS handshake from it); dialling again every {} s",
                   url, std::chrono::duration_cast<std::chrono::seconds>(kRedialEvery).count());
    }
    release();
    const natsStatus s = dial(hello_subject);
    if (s != NATS_OK && s != NATS_NOT_YET_CONNECTED) spdlog::debug("NATS: dial again: {}", natsStatus_GetText(s));
  }

  static constexpr auto kRedialEvery = std::chrono::seconds(1);
  std::chrono::steady_clock::time_point last_redial{};
  std::uint64_t redials = 0;

  // libnats' threads: each transition is logged once.
  static void on_closed(natsConnection*, void* self) {
    auto* c = static_cast<Connection*>(self);
    {
      std::lock_guard lock(c->closed_mutex);
      ++c->closed_seen;
    }
    c->closed_cv.notify_all();
  }
  static void on_hello_done(void* self) {
    auto* c = static_cast<Connection*>(self);
    {
      std::lock_guard lock(c->closed_mutex);
      ++c->subs_done;
    }
    c->closed_cv.notify_all();
  }
  static void on_connected(natsConnection*, void* self) {
    auto* c = static_cast<Connection*>(self);
    if (c->closing) return;
    if (!c->owner->counts_.connected.exchange(true)) spdlog::info("NATS: connected to {}", c->url);
    c->owner->set_pending_hello_from_current();
  }
  static void on_reconnected(natsConnection*, void* self) {
    auto* c = static_cast<Connection*>(self);
    if (c->closing) return;
    ++c->owner->counts_.reconnects;
    if (!c->owner->counts_.connected.exchange(true)) spdlog::info("NATS: reconnected to {}", c->url);
    c->owner->set_pending_hello_from_current();
  }
  static void on_disconnected(natsConnection*, void* self) {
    auto* c = static_cast<Connection*>(self);
    if (c->closing) return;
    if (c->owner->counts_.connected.exchange(false)) {
      spdlog::warn("NATS: disconnected from {}; frames are dropped until it is back (retrying every 250 ms)", c->url);
    }
  }
  static void on_error(natsConnection*, natsSubscription*, natsStatus s, void* self) {
    auto* c = static_cast<Connection*>(self);
    if (c->closing) return;
    ++c->owner->counts_.errors;
    spdlog::debug("NATS: {}", natsStatus_GetText(s));
  }
  // A request on <prefix>.hello: the hello a WebSocket client would get.
  static void on_hello_request(natsConnection* nc, natsSubscription*, natsMsg* msg, void* self) {
    auto* c = static_cast<Connection*>(self);
    const char* reply = natsMsg_GetReply(msg);
    if (!c->closing && reply != nullptr && reply[0] != '\0') {
      std::string hello;
      {
        std::lock_guard lock(c->owner->control_mutex_);
        hello = c->owner->hello_;
      }
      if (natsConnection_Publish(nc, reply, hello.data(), static_cast<int>(hello.size())) == NATS_OK) {
        ++c->owner->counts_.published;
      } else {
        ++c->owner->counts_.errors;
      }
    }
    natsMsg_Destroy(msg);
  }
};

NatsPublisher::NatsPublisher(const StreamInfo& info, Metrics& metrics, const NatsOutputConfig& config,
                             std::string prefix, std::uint64_t every, std::string hello)
    : info_(info), metrics_(metrics), prefix_(std::move(prefix)), frame_subject_(prefix_ + ".frame"),
      hello_subject_(prefix_ + ".hello"), stats_subject_(prefix_ + ".stats"), every_(every == 0 ? 1 : every),
      all_(default_subscription(info)), handoff_(config.queue, kNatsMaxFrameBytes), hello_(std::move(hello)),
      connection_(std::make_unique<Connection>()) {
  Connection& c = *connection_;
  c.owner = this;
  c.url = config.url;
  check(natsOptions_Create(&c.options), "options");
  check(natsOptions_SetURL(c.options, config.url.c_str()), "url");
  check(natsOptions_SetName(c.options, "legikd"), "name");
  if (!config.user.empty()) check(natsOptions_SetUserInfo(c.options, config.user.c_str(), config.password.c_str()), "user");
  if (!config.token.empty()) check(natsOptions_SetToken(c.options, config.token.c_str()), "token");
  if (config.tls || config.url.rfind("tls://", 0) == 0) {
    check(natsOptions_SetSecure(c.options, true), "tls");
    if (!config.ca_file.empty()) check(natsOptions_LoadCATrustedCertificates(c.options, config.ca_file.c_str()), "ca_file");
  }
  check(natsOptions_SetAllowReconnect(c.options, true), "reconnect");
  check(natsOptions_SetMaxReconnect(c.options, -1), "reconnect");  // forever
  check(natsOptions_SetReconnectWait(c.options, 250), "reconnect wait");
  // Frames are not kept for a broker that is away (they would be stale); libnats' own buffer
  // only covers the moment between a disconnect and the sender seeing it.
  check(natsOptions_SetReconnectBufSize(c.options, 256 * 1024), "reconnect buffer");
  check(natsOptions_SetSendAsap(c.options, true), "send asap");  // the sender thread is the batcher
  // A broker that stops reading (its socket buffers full) fails a write after 200 ms instead of
  // blocking the sender thread for ever: the hand-off drops (counted) meanwhile, and shutdown,
  // which joins that thread, is not held (e2e_nats.py's stalled broker).
  check(natsOptions_SetWriteDeadline(c.options, 200), "write deadline");
  check(natsOptions_SetDisconnectedCB(c.options, &Connection::on_disconnected, &c), "callbacks");
  check(natsOptions_SetClosedCB(c.options, &Connection::on_closed, &c), "callbacks");
  check(natsOptions_SetReconnectedCB(c.options, &Connection::on_reconnected, &c), "callbacks");
  check(natsOptions_SetErrorHandler(c.options, &Connection::on_error, &c), "callbacks");
  check(natsOptions_SetRetryOnFailedConnect(c.options, true, &Connection::on_connected, &c), "retry");
  const natsStatus s = c.dial(hello_subject_);
  if (s == NATS_NOT_YET_CONNECTED) {
    spdlog::warn("NATS: no broker at {} yet; retrying every 250 ms (WebSocket and the other outputs run meanwhile)",
                 config.url);
  } else {
    check(s, "connect");
  }
  spdlog::info("NATS output to {}: {}.frame ({}), .hello (request-reply), .stats", config.url, prefix_,
               every_ == 1 ? std::string("every frame") : fmt::format("every {} frames", every_));
  sender_ = std::thread([this] { run_sender(); });
}

NatsPublisher::~NatsPublisher() {
  stop_ = true;
  handoff_.wake();
  if (sender_.joinable()) sender_.join();
  connection_->closing = true;
  if (!connection_->release()) {
    // A callback may still come: leave its target allocated rather than freed under it.
    spdlog::warn("NATS: libnats did not report the connection closed within {} s; leaving it",
                 std::chrono::duration_cast<std::chrono::seconds>(Connection::kCloseWait).count());
    (void)connection_.release();
    return;
  }
  connection_.reset();
}

void NatsPublisher::set_pending_hello_from_current() {
  {
    std::lock_guard lock(control_mutex_);
    pending_hello_ = hello_;
  }
  handoff_.wake();
}

void NatsPublisher::publish(const FrameRecord& frame) {
  if (frame.seq % every_ != 0) return;
  handoff_.push(writer_.write(frame, info_, all_));
}

bool NatsPublisher::ready_for_next() const noexcept {
  return !counts_.connected.load(std::memory_order_relaxed) || handoff_.queued() < handoff_.capacity();
}

void NatsPublisher::set_hello(std::string hello) {
  {
    std::lock_guard lock(control_mutex_);
    hello_ = std::move(hello);
    pending_hello_ = hello_;
  }
  handoff_.wake();
}

void NatsPublisher::publish_stats(std::string stats) {
  {
    std::lock_guard lock(control_mutex_);
    pending_stats_ = std::move(stats);
  }
  handoff_.wake();
}

void NatsPublisher::update_counters(Counters& c) const noexcept {
  c.nats_published = counts_.published.load();
  c.nats_dropped = handoff_.dropped() + counts_.dropped.load();
  c.nats_errors = counts_.errors.load();
  c.nats_reconnects = counts_.reconnects.load();
  c.nats_connected = counts_.connected.load() ? 1 : 0;
}

void NatsPublisher::run_sender() {
  std::string hello, stats;
  const auto send = [this](const std::string& subject, std::string_view data) {
    natsConnection* nc = connection_->nc;
    if (nc != nullptr &&
        natsConnection_Publish(nc, subject.c_str(), data.data(), static_cast<int>(data.size())) == NATS_OK) {
      ++counts_.published;
    } else {
      ++counts_.errors;
    }
  };
  while (!stop_.load()) {
    const std::uint32_t seen = handoff_.wakes();
    {
      std::lock_guard lock(control_mutex_);
      hello.swap(pending_hello_);
      stats.swap(pending_stats_);
      pending_hello_.clear();
      pending_stats_.clear();
    }
    connection_->redial_if_closed(hello_subject_);
    const bool connected = counts_.connected.load();
    if (connected && !hello.empty()) send(hello_subject_, hello);
    if (connected && !stats.empty()) send(stats_subject_, stats);
    bool any = !hello.empty() || !stats.empty();
    hello.clear();
    stats.clear();
    for (std::string_view m = handoff_.front(); !m.empty(); m = handoff_.front()) {
      if (counts_.connected.load()) {
        send(frame_subject_, m);
      } else {
        ++counts_.dropped;  // the broker is away: a frame kept for later would be stale
      }
      handoff_.pop();
      any = true;
    }
    if (!any) handoff_.wait(seen);
  }
}

#else  // built without libnats-dev: outputs.nats is refused at start

struct NatsPublisher::Connection {};

NatsPublisher::NatsPublisher(const StreamInfo& info, Metrics& metrics, const NatsOutputConfig&, std::string,
                             std::uint64_t, std::string)
    : info_(info), metrics_(metrics), every_(1), handoff_(1, 1) {
  throw std::runtime_error("outputs.nats: this legikd was built without libnats (install libnats-dev: tools/setup.sh)");
}
NatsPublisher::~NatsPublisher() = default;
void NatsPublisher::set_pending_hello_from_current() {}
void NatsPublisher::publish(const FrameRecord&) {}
bool NatsPublisher::ready_for_next() const noexcept { return true; }
void NatsPublisher::set_hello(std::string) {}
void NatsPublisher::publish_stats(std::string) {}
void NatsPublisher::update_counters(Counters&) const noexcept {}
void NatsPublisher::run_sender() {}

#endif

}  // namespace legik::server
