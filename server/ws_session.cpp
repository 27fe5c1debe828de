#include "server/ws_session.hpp"

#include <linux/sock_diag.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/uio.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <spdlog/spdlog.h>

#include "server/http_routes.hpp"
#include "server/ws_senders.hpp"

namespace legik::server {
namespace {

namespace beast = boost::beast;
namespace websocket = beast::websocket;

// Non-frame messages (replies, stats) queued beyond the frame limit before they are dropped.
constexpr std::size_t kMaxControlBacklog = 64;
// Replies queued at which the session stops reading requests until its client reads replies
// (TCP back-pressure: a client that floods requests without reading loses no reply and holds
// a bounded queue).
constexpr std::size_t kMaxPendingReplies = kMaxControlBacklog / 2;

bool is_normal_end(const beast::error_code& ec) {
  return ec == websocket::error::closed || ec == asio::error::operation_aborted ||
         ec == asio::error::eof || ec == asio::error::connection_reset ||
         ec == beast::error::timeout;
}

// The keep-alive (options.keepalive, outputs.ws_keepalive_s): a client that sent nothing (no
// message, no control frame) for one interval is pinged; one that then sends nothing for another
// interval is dropped (what Beast's suggested server timeout does, 150 s + 150 s, but with
// legikd's own ping: see "Direct writes" below).
// Bytes kept free beyond a message before it is written directly: the kernel's own per-buffer
// overhead (an sk_buff's truesize) over the payload.
constexpr std::size_t kDirectSlack = 4096;
// Longest a direct write the kernel took only part of (memory pressure) may take to finish.
constexpr int kDirectRestMs = 50;

struct Item {
  SharedText text;
  bool frame = false;
  bool ping = false;  //!< the keep-alive's ping (no text)
};

//! The header of one unmasked, final text frame of `size` payload bytes (RFC 6455 5.2): what a
//! server sends; returns its length.
std::size_t text_frame_header(std::size_t size, std::array<unsigned char, 10>& h) noexcept {
  h[0] = 0x81;  // FIN, opcode 1 (text)
  if (size < 126) {
    h[1] = static_cast<unsigned char>(size);
    return 2;
  }
  if (size <= 0xffff) {
    h[1] = 126;
    h[2] = static_cast<unsigned char>(size >> 8);
    h[3] = static_cast<unsigned char>(size);
    return 4;
  }
  h[1] = 127;
  for (int i = 0; i < 8; ++i) h[2 + i] = static_cast<unsigned char>(static_cast<std::uint64_t>(size) >> (56 - 8 * i));
  return 10;
}

//! Bytes the socket's send memory can still take (SO_MEMINFO: sndbuf minus what is queued),
//! 0 when unknown.
std::size_t free_send_memory(int fd) noexcept {
  std::array<std::uint32_t, SK_MEMINFO_VARS> info{};
  socklen_t len = sizeof info;
  if (::getsockopt(fd, SOL_SOCKET, SO_MEMINFO, info.data(), &len) != 0 || len < sizeof info) return 0;
  const std::uint32_t sndbuf = info[SK_MEMINFO_SNDBUF], queued = info[SK_MEMINFO_WMEM_QUEUED];
  return sndbuf > queued ? sndbuf - queued : 0;
}

// A fixed-capacity FIFO (allocated once per session), so queueing a frame never allocates.
class SendQueue {
 public:
  explicit SendQueue(std::size_t capacity) : items_(capacity) {}
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }
  [[nodiscard]] bool full() const noexcept { return size_ == items_.size(); }
  //! Items that are frames (kept up to date by every operation below).
  [[nodiscard]] std::size_t frames() const noexcept { return frames_; }
  [[nodiscard]] const Item& operator[](std::size_t i) const noexcept {
    return items_[(head_ + i) % items_.size()];
  }
  [[nodiscard]] Item& operator[](std::size_t i) noexcept { return items_[(head_ + i) % items_.size()]; }
  [[nodiscard]] Item& front() noexcept { return (*this)[0]; }
  [[nodiscard]] const Item& front() const noexcept { return (*this)[0]; }
  void push_back(Item item) noexcept {
    frames_ += item.frame ? 1 : 0;
    (*this)[size_] = std::move(item);
    ++size_;
  }
  void pop_front() noexcept {
    frames_ -= front().frame ? 1 : 0;
    front() = {};
    head_ = (head_ + 1) % items_.size();
    --size_;
  }
  void pop_back() noexcept {
    --size_;
    frames_ -= (*this)[size_].frame ? 1 : 0;
    (*this)[size_] = {};
  }
  void erase(std::size_t i) noexcept {
    // Rotate item i to the back, then drop it there (pop_back counts what it removes).
    for (; i + 1 < size_; ++i) std::swap((*this)[i], (*this)[i + 1]);
    pop_back();
  }
  void clear() noexcept {
    while (!empty()) pop_back();
  }

 private:
  std::vector<Item> items_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
  std::size_t frames_ = 0;
};

// Direct writes (outputs.ws_direct, default on): a message for a client with nothing queued and
// no write in flight is written at once by one non-blocking sendmsg of its frame header and the
// shared text, the way a bare sender writes (bench_loopback), instead of through Beast's composed
// async_write (its initiation, the posted completion and the handler, per client and frame). The
// bytes are those Beast writes for a server's text frame (unmasked, no extension is negotiated).
// Safe only while Beast writes nothing itself, so:
//  * Beast's idle pings are off; the session pings through its own queue (the keep-alive);
//  * a ping or close from the client (Beast answers it) stops direct writes until a write of the
//    session's through Beast, begun after it, completes: Beast's writes are serialised, so its
//    answer is out by then;
//  * a message is written directly only when the socket's free send memory (SO_MEMINFO) holds it
//    with kDirectSlack to spare, so the kernel takes all of it; if it still takes part (memory
//    pressure), the rest is written before anything else can run, at most kDirectRestMs, else the
//    client is dropped, and the session writes through Beast from then on.
// Otherwise (a backlog, a slow client) messages queue and go through Beast as before.
//
// Threads: with outputs.ws_threads 1 everything runs on the io_context thread. Otherwise the
// socket, the queue and the writes belong to the session's sender thread (`sender_`), while the
// subscription, the control rate limit and every call into the context (publisher, source and
// algorithm controls, counters) stay on the io_context thread: a request read on the sender
// thread is handled there and its reply comes back. What the io_context thread reads of the
// session (stats, holds_back) are atomics the sender thread updates.
class WsSession final : public WsClient, public std::enable_shared_from_this<WsSession> {
 public:
  //! Created on the io_context thread; `sender` null runs the session on that thread.
  WsSession(tcp::socket socket, ServerContext& ctx, SenderThread* sender)
      : ws_(std::move(socket)), ctx_(ctx), sender_(sender), sub_(default_subscription(ctx.info)),
        keepalive_(ws_.get_executor()), direct_(ctx.options.direct_write),
        // In flight + frames up to the limit + replies/stats up to limit + backlog.
        queue_(2 * ctx.options.queue_limit + kMaxControlBacklog + 1) {
    id_ = ctx_.next_client_id++;
    ++ctx_.live_sessions;
    if (ctx_.options.send_buffer > 0) {
      boost::system::error_code ignored;
      ws_.next_layer().set_option(
          asio::socket_base::send_buffer_size(static_cast<int>(ctx_.options.send_buffer)), ignored);
    }
  }
  ~WsSession() override {
    if (sender_ != nullptr) --sender_->sessions;
    --ctx_.live_sessions;
  }
  WsSession(const WsSession&) = delete;
  WsSession& operator=(const WsSession&) = delete;

  void run(HttpRequest request, bool subprotocol) {
    // Beast's suggested server timeouts but its idle pings: the keep-alive pings instead.
    websocket::stream_base::timeout timeouts = websocket::stream_base::timeout::suggested(beast::role_type::server);
    timeouts.idle_timeout = websocket::stream_base::none();
    timeouts.keep_alive_pings = false;
    ws_.set_option(timeouts);
    ws_.control_callback([this](websocket::frame_type kind, beast::string_view) {
      heard_ = true;
      if (kind != websocket::frame_type::pong) ++control_frames_;  // Beast answers pings and closes itself
    });
    ws_.set_option(websocket::stream_base::decorator(
        [subprotocol, name = ctx_.server_name](websocket::response_type& res) {
          res.set(beast::http::field::server, name);
          if (subprotocol) res.set(beast::http::field::sec_websocket_protocol,
                  beast::string_view(kSubprotocol.data(), kSubprotocol.size()));
        }));
    ws_.read_message_max(ctx_.options.max_message);
    ws_.async_accept(request, [self = shared_from_this()](beast::error_code ec) {
      self->on_accept(ec);
    });
  }

  //! Any thread (the frames of one thread keep their order).
  void send(SharedText text, bool is_frame) override {
    if (!on_own_thread()) {
      if (is_frame) ++handed_frames_;
      sender_->deliver(shared_from_this(), std::move(text),
                       is_frame ? SenderThread::Kind::Frame : SenderThread::Kind::Message);
      return;
    }
    enqueue(std::move(text), is_frame);
    publish_state();
    if (is_frame && sender_ != nullptr) --handed_frames_;  // after: holds_back may count it twice, never zero times
  }

  //! Any thread: the reply to the request on_read handed to the io_context thread; the next
  //! request is read once it is queued.
  void send_reply(SharedText text) override {
    if (!on_own_thread()) {
      sender_->deliver(shared_from_this(), std::move(text), SenderThread::Kind::Reply);
      return;
    }
    on_reply(std::move(text));
  }

  //! Any thread.
  void close_going_away() override {
    if (!on_own_thread()) {
      asio::post(ws_.get_executor(), [self = shared_from_this()] { self->close_going_away(); });
      return;
    }
    if (closing_ || !open_) return;
    closing_ = true;
    unregister();
    // Keep only the write in flight; the close frame follows it.
    while (queue_.size() > (writing_ ? 1u : 0u)) queue_.pop_back();
    if (!writing_) do_close();
    publish_state();
  }

  //! io_context thread (where requests are handled).
  [[nodiscard]] const Subscription& subscription() const noexcept override { return sub_; }
  //! Any thread.
  [[nodiscard]] ClientStats stats() const noexcept override {
    return {id_, sent_.load(std::memory_order_relaxed), dropped_.load(std::memory_order_relaxed)};
  }

  //! Any thread. Frames handed to the sender thread and not yet queued count as queued; as many
  //! as the queue holds hold back on their own (the sender thread is behind, not the client).
  [[nodiscard]] bool holds_back(std::chrono::steady_clock::time_point now) const noexcept override {
    const std::size_t handed = handed_frames_.load(std::memory_order_relaxed);
    if (handed >= ctx_.options.queue_limit) return true;
    const std::int64_t started = full_write_started_.load(std::memory_order_acquire);
    const std::size_t waiting = backlog_.load(std::memory_order_relaxed) + handed;
    if (started == kNotHolding || waiting < ctx_.options.queue_limit) return false;
    return now - std::chrono::steady_clock::time_point(std::chrono::steady_clock::duration(started)) <
           kReplayStallTimeout;
  }

 private:
  static constexpr std::int64_t kNotHolding = std::numeric_limits<std::int64_t>::min();

  [[nodiscard]] bool on_own_thread() const noexcept { return sender_ == nullptr || sender_->is_current(); }

  //! Runs `f` on the io_context thread (at once when already there).
  template <typename F>
  void on_io_thread(F&& f) {
    asio::dispatch(ctx_.io, std::forward<F>(f));
  }

  //! What holds_back reads from other threads: the frames queued, and the start of the write in
  //! flight while the session is open and writing.
  void publish_state() noexcept {
    backlog_.store(queued_frames(), std::memory_order_relaxed);
    const bool writing_open = open_ && !closing_ && writing_;
    full_write_started_.store(writing_open ? write_started_.time_since_epoch().count() : kNotHolding,
                              std::memory_order_release);
  }

  void enqueue(SharedText text, bool is_frame) {
    if (!open_ || closing_) return;
    if (is_frame) drop_oldest_frame_if_full();
    if (queue_.full() || (!is_frame && queue_.size() >= ctx_.options.queue_limit + kMaxControlBacklog)) {
      count_drop();  // a client that reads nothing at all: bound its backlog too
      return;
    }
    if (write_direct(text, is_frame)) return;
    queue_.push_back({std::move(text), is_frame});
    if (!writing_) do_write();
  }

  //! A ping or close arrived whose answer Beast may still be writing.
  [[nodiscard]] bool beast_may_write() const noexcept { return control_frames_ != control_frames_answered_; }

  //! The direct write (see the class comment); false when nothing was written and `text` is to
  //! be queued.
  bool write_direct(const SharedText& text, bool is_frame) {
    if (!direct_ || beast_may_write() || writing_ || !queue_.empty() || !open_ || closing_) return false;
    const std::string& t = *text;
    const std::size_t need = t.size() + kDirectSlack;
    const int fd = ws_.next_layer().native_handle();
    if (direct_room_ < need) {
      direct_room_ = free_send_memory(fd);  // the estimate only shrinks between two reads
      if (direct_room_ < need) return false;
    }
    std::array<unsigned char, 10> header{};
    const std::size_t header_size = text_frame_header(t.size(), header);
    std::array<iovec, 2> iov{{{header.data(), header_size}, {const_cast<char*>(t.data()), t.size()}}};
    msghdr m{};
    m.msg_iov = iov.data();
    m.msg_iovlen = iov.size();
    const ssize_t n = ::sendmsg(fd, &m, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n <= 0) {
      direct_room_ = 0;
      return false;  // nothing written: Beast's write retries it, or reports the error
    }
    direct_room_ -= need;
    if (static_cast<std::size_t>(n) < header_size + t.size()) {
      direct_ = false;
      if (!finish_direct(fd, iov, static_cast<std::size_t>(n))) {
        spdlog::warn("client {}: the kernel took {} of {} bytes of a message and no more within {} ms: dropped",
                     id_, n, header_size + t.size(), kDirectRestMs);
        boost::system::error_code ignored;
        ws_.next_layer().close(ignored);  // the pending read fails: finish()
        open_ = false;
        queue_.clear();
        return true;
      }
    }
    if (is_frame) sent_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }

  //! Writes what is left of a message after `done` of its bytes, waiting for room up to
  //! kDirectRestMs; false when it could not.
  static bool finish_direct(int fd, std::array<iovec, 2>& iov, std::size_t done) noexcept {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(kDirectRestMs);
    for (;;) {
      for (iovec& v : iov) {
        const std::size_t k = std::min(done, v.iov_len);
        v.iov_base = static_cast<char*>(v.iov_base) + k;
        v.iov_len -= k;
        done -= k;
      }
      if (iov[0].iov_len == 0 && iov[1].iov_len == 0) return true;
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return false;
      pollfd p{fd, POLLOUT, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) < 0 && errno != EINTR) return false;
      msghdr m{};
      m.msg_iov = iov.data();
      m.msg_iovlen = iov.size();
      const ssize_t n = ::sendmsg(fd, &m, MSG_DONTWAIT | MSG_NOSIGNAL);
      if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return false;
      done = n > 0 ? static_cast<std::size_t>(n) : 0;
    }
  }

  void count_drop() noexcept {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    ctx_.client_drops.fetch_add(1, std::memory_order_relaxed);
  }

  //! Frames waiting behind the write in flight (what the drop-oldest limit counts).
  [[nodiscard]] std::size_t queued_frames() const noexcept {
    return queue_.frames() - (writing_ && !queue_.empty() && queue_.front().frame ? 1 : 0);
  }

  void drop_oldest_frame_if_full() {
    if (queued_frames() < ctx_.options.queue_limit) return;
    for (std::size_t i = writing_ ? 1 : 0; i < queue_.size(); ++i) {
      if (queue_[i].frame) {
        queue_.erase(i);
        count_drop();
        return;
      }
    }
  }

  void on_accept(beast::error_code ec) {
    if (ec) return finish(ec, "accept");
    open_ = true;
    arm_keepalive();
    if (ctx_.stopping) {
      close_going_away();
      return;
    }
    registered_ = true;
    on_io_thread([self = shared_from_this()] {
      ServerContext& ctx = self->ctx_;
      if (ctx.stopping) return self->close_going_away();  // close_all has run: not registered
      self->added_ = true;
      ctx.publisher.add(self);
      ++ctx.metrics.counters.clients;
      ++ctx.metrics.counters.clients_total;
      spdlog::info("client {} connected ({} now)", self->id_, ctx.metrics.counters.clients);
      self->send(ctx.hello, false);  // before any frame: frames are sent to registered clients
    });
    do_read();
  }

  void arm_keepalive() {
    keepalive_.expires_after(ctx_.options.keepalive);
    keepalive_.async_wait([self = shared_from_this()](beast::error_code ec) {
      if (!ec) self->on_keepalive();
    });
  }

  //! Every keep-alive interval: a client heard from is fine; one silent for an interval is
  //! pinged; one silent for two is dropped.
  void on_keepalive() {
    if (!open_ || closing_) return;
    if (heard_) {
      heard_ = false;
      pinged_ = false;
    } else if (!pinged_) {
      pinged_ = true;
      if (!queue_.full()) {
        queue_.push_back({nullptr, false, true});
        if (!writing_) do_write();
      }
    } else {
      spdlog::info("client {}: nothing received for {:.1f} s: dropped", id_,
                   2.0 * std::chrono::duration<double>(ctx_.options.keepalive).count());
      boost::system::error_code ignored;
      ws_.next_layer().close(ignored);  // the pending read fails with operation_aborted: finish()
      return;
    }
    arm_keepalive();
  }

  void do_read() {
    ws_.async_read(rx_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->on_read(ec);
    });
  }

  // The next request is read once this one's reply is queued (one request in flight at a time).
  void on_read(beast::error_code ec) {
    if (ec) return finish(ec, "read");
    heard_ = true;
    const auto data = rx_.cdata();
    std::string request(static_cast<const char*>(data.data()), data.size());
    rx_.consume(rx_.size());
    on_io_thread([self = shared_from_this(), request = std::move(request)] {
      ServerContext& ctx = self->ctx_;
      ClientReply reply =
          handle_client_message(request, ctx.info, ctx.control, self->sub_, ctx.algorithms, &self->control_limit_);
      if (reply.malformed) ++ctx.metrics.counters.malformed_input;
      if (reply.rate_limited) ++ctx.metrics.counters.client_rate_limited;
      self->send_reply(std::make_shared<const std::string>(std::move(reply.text)));
    });
  }

  void on_reply(SharedText text) {
    enqueue(std::move(text), false);
    publish_state();
    if (pending_replies() >= kMaxPendingReplies) {
      read_paused_ = true;  // on_write resumes once the client has read some
      return;
    }
    do_read();
  }

  [[nodiscard]] std::size_t pending_replies() noexcept {
    std::size_t n = 0;
    for (std::size_t i = 0; i < queue_.size(); ++i) n += queue_[i].frame ? 0 : 1;
    return n;
  }

  void do_write() {
    writing_ = true;
    write_started_ = std::chrono::steady_clock::now();
    control_frames_at_write_ = control_frames_;
    if (queue_.front().ping) {
      ws_.async_ping({}, [self = shared_from_this()](beast::error_code ec) { self->on_write(ec); });
      return;
    }
    ws_.text(true);
    ws_.async_write(asio::buffer(*queue_.front().text),
                    [self = shared_from_this()](beast::error_code ec, std::size_t) {
                      self->on_write(ec);
                    });
  }

  void on_write(beast::error_code ec) {
    writing_ = false;
    if (ec) return finish(ec, "write");
    // Beast's answers to the pings and closes received before this write began went out before it.
    control_frames_answered_ = control_frames_at_write_;
    if (queue_.empty()) return publish_state();  // finished while the write was in flight
    if (queue_.front().frame) sent_.fetch_add(1, std::memory_order_relaxed);
    queue_.pop_front();
    if (closing_) {
      publish_state();
      return do_close();
    }
    if (read_paused_ && pending_replies() < kMaxPendingReplies / 2) {
      read_paused_ = false;
      do_read();
    }
    if (!queue_.empty()) do_write();
    publish_state();
  }

  void do_close() {
    ws_.async_close(websocket::close_code::going_away,
                    [self = shared_from_this()](beast::error_code ec) {
                      if (ec) self->finish(ec, "close");
                    });
  }

  void unregister() {
    if (!registered_) return;
    registered_ = false;
    on_io_thread([self = shared_from_this()] {
      ServerContext& ctx = self->ctx_;
      if (!self->added_) return;
      self->added_ = false;
      ctx.publisher.remove(self.get());
      --ctx.metrics.counters.clients;
      const ClientStats s = self->stats();
      spdlog::info("client {} left: sent {} frames, dropped {}", s.id, s.sent, s.dropped);
    });
  }

  void finish(beast::error_code ec, const char* what) {
    if (!is_normal_end(ec)) spdlog::debug("client {} {}: {}", id_, what, ec.message());
    if (ec == websocket::error::message_too_big) {
      on_io_thread([self = shared_from_this()] { ++self->ctx_.metrics.counters.malformed_input; });
    }
    open_ = false;
    queue_.clear();
    keepalive_.cancel();
    publish_state();
    unregister();
  }

  // On the plain socket, not beast::tcp_stream: the websocket stream keeps its own timeouts
  // (timeout::suggested), and tcp_stream's per-operation layer was 22 % of the user-space
  // instructions of each client's frame send (callgrind: 2,467 -> 1,930; docs/benchmarks.md).
  websocket::stream<tcp::socket> ws_;
  beast::flat_buffer rx_;
  ServerContext& ctx_;
  SenderThread* sender_;            //!< null: the io_context thread
  std::uint64_t id_ = 0;
  bool added_ = false;              //!< io_context thread: in the publisher's clients
  Subscription sub_;                //!< io_context thread
  ControlRateLimit control_limit_;  //!< io_context thread; this client's control messages (20/s, bursts of 40)
  std::atomic<std::uint64_t> sent_{0};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::size_t> handed_frames_{0};  //!< frames in the sender thread's inbox
  std::atomic<std::size_t> backlog_{0};        //!< queued_frames(), for holds_back
  std::atomic<std::int64_t> full_write_started_{kNotHolding};  //!< write_started_ while open and writing
  asio::steady_timer keepalive_;
  bool heard_ = false;   //!< a message or control frame arrived in this keep-alive interval
  bool pinged_ = false;  //!< the keep-alive pinged and has heard nothing since
  bool direct_;          //!< direct writes allowed (options.direct_write; off after a partial one)
  std::uint64_t control_frames_ = 0;      //!< pings and closes received
  std::uint64_t control_frames_answered_ = 0;  //!< of those, the ones Beast surely answered
  std::uint64_t control_frames_at_write_ = 0;  //!< control_frames_ when the write in flight began
  std::size_t direct_room_ = 0;           //!< send memory surely free (a lower bound)
  SendQueue queue_;
  bool writing_ = false;
  std::chrono::steady_clock::time_point write_started_{};  //!< of the write in flight
  bool closing_ = false;
  bool open_ = false;
  bool registered_ = false;
  bool read_paused_ = false;  //!< too many replies queued: no read until the client reads
};

}  // namespace

void start_ws_session(tcp::socket socket, HttpRequest request, bool subprotocol,
                      ServerContext& ctx) {
  if (ctx.senders == nullptr) {
    std::make_shared<WsSession>(std::move(socket), ctx, nullptr)->run(std::move(request), subprotocol);
    return;
  }
  // The connection moves to the least loaded sender thread's io_context.
  SenderThread& sender = ctx.senders->assign();
  boost::system::error_code ec;
  const auto protocol = socket.local_endpoint(ec).protocol();
  tcp::socket moved(sender.io());
  if (!ec) {
    const auto handle = socket.release(ec);
    if (!ec) moved.assign(protocol, handle, ec);
  }
  if (ec) {
    --sender.sessions;
    spdlog::debug("WebSocket upgrade: cannot hand the connection to a sender thread: {}", ec.message());
    return;
  }
  auto session = std::make_shared<WsSession>(std::move(moved), ctx, &sender);
  asio::post(sender.io(), [session, request = std::move(request), subprotocol]() mutable {
    session->run(std::move(request), subprotocol);
  });
}

}  // namespace legik::server
