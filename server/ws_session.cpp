#include "server/ws_session.hpp"

#include <chrono>
#include <memory>
#include <utility>
#include <vector>

#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <spdlog/spdlog.h>

#include "server/http_routes.hpp"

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

struct Item {
  SharedText text;
  bool frame = false;
};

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

class WsSession final : public WsClient, public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket socket, ServerContext& ctx)
      : ws_(std::move(socket)), ctx_(ctx), sub_(default_subscription(ctx.info)),
        // In flight + frames up to the limit + replies/stats up to limit + backlog.
        queue_(2 * ctx.options.queue_limit + kMaxControlBacklog + 1) {
    stats_.id = ctx_.next_client_id++;
    ++ctx_.live_sessions;
    if (ctx_.options.send_buffer > 0) {
      boost::system::error_code ignored;
      ws_.next_layer().set_option(
          asio::socket_base::send_buffer_size(static_cast<int>(ctx_.options.send_buffer)), ignored);
    }
  }
  ~WsSession() override { --ctx_.live_sessions; }
  WsSession(const WsSession&) = delete;
  WsSession& operator=(const WsSession&) = delete;

  void run(HttpRequest request, bool subprotocol) {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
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

  void send(SharedText text, bool is_frame) override {
    if (!open_ || closing_) return;
    if (is_frame) drop_oldest_frame_if_full();
    if (queue_.full() || (!is_frame && queue_.size() >= ctx_.options.queue_limit + kMaxControlBacklog)) {
      ++stats_.dropped;  // a client that reads nothing at all: bound its backlog too
      if (is_frame) ++ctx_.metrics.counters.client_drops;
      return;
    }
    queue_.push_back({std::move(text), is_frame});
    if (!writing_) do_write();
  }

  void close_going_away() override {
    if (closing_ || !open_) return;
    closing_ = true;
    unregister();
    // Keep only the write in flight; the close frame follows it.
    while (queue_.size() > (writing_ ? 1u : 0u)) queue_.pop_back();
    if (!writing_) do_close();
  }

  [[nodiscard]] const Subscription& subscription() const noexcept override { return sub_; }
  [[nodiscard]] ClientStats stats() const noexcept override { return stats_; }

  [[nodiscard]] bool holds_back(std::chrono::steady_clock::time_point now) const noexcept override {
    if (!open_ || closing_ || queued_frames() < ctx_.options.queue_limit) return false;
    return writing_ && now - write_started_ < kReplayStallTimeout;
  }

 private:
  //! Frames waiting behind the write in flight (what the drop-oldest limit counts).
  [[nodiscard]] std::size_t queued_frames() const noexcept {
    return queue_.frames() - (writing_ && !queue_.empty() && queue_.front().frame ? 1 : 0);
  }

  void drop_oldest_frame_if_full() {
    if (queued_frames() < ctx_.options.queue_limit) return;
    for (std::size_t i = writing_ ? 1 : 0; i < queue_.size(); ++i) {
      if (queue_[i].frame) {
        queue_.erase(i);
        ++stats_.dropped;
        ++ctx_.metrics.counters.client_drops;
        return;
      }
    }
  }

  void on_accept(beast::error_code ec) {
    if (ec) return finish(ec, "accept");
    if (ctx_.stopping) {
      open_ = true;
      close_going_away();
      return;
    }
    open_ = true;
    registered_ = true;
    ctx_.publisher.add(shared_from_this());
    ++ctx_.metrics.counters.clients;
    ++ctx_.metrics.counters.clients_total;
    spdlog::info("client {} connected ({} now)", stats_.id, ctx_.metrics.counters.clients);
    send(ctx_.hello, false);
    do_read();
  }

  void do_read() {
    ws_.async_read(rx_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->on_read(ec);
    });
  }

  void on_read(beast::error_code ec) {
    if (ec) return finish(ec, "read");
    const auto data = rx_.cdata();
    const std::string_view text(static_cast<const char*>(data.data()), data.size());
    ClientReply reply = handle_client_message(text, ctx_.info, ctx_.control, sub_, ctx_.algorithms, &control_limit_);
    rx_.consume(rx_.size());
    if (reply.malformed) ++ctx_.metrics.counters.malformed_input;
    if (reply.rate_limited) ++ctx_.metrics.counters.client_rate_limited;
    send(std::make_shared<const std::string>(std::move(reply.text)), false);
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
    ws_.text(true);
    ws_.async_write(asio::buffer(*queue_.front().text),
                    [self = shared_from_this()](beast::error_code ec, std::size_t) {
                      self->on_write(ec);
                    });
  }

  void on_write(beast::error_code ec) {
    writing_ = false;
    if (ec) return finish(ec, "write");
    if (queue_.empty()) return;  // finished while the write was in flight
    if (queue_.front().frame) ++stats_.sent;
    queue_.pop_front();
    if (closing_) return do_close();
    if (read_paused_ && pending_replies() < kMaxPendingReplies / 2) {
      read_paused_ = false;
      do_read();
    }
    if (!queue_.empty()) do_write();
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
    ctx_.publisher.remove(this);
    --ctx_.metrics.counters.clients;
    spdlog::info("client {} left: sent {} frames, dropped {}", stats_.id, stats_.sent, stats_.dropped);
  }

  void finish(beast::error_code ec, const char* what) {
    if (!is_normal_end(ec)) spdlog::debug("client {} {}: {}", stats_.id, what, ec.message());
    if (ec == websocket::error::message_too_big) ++ctx_.metrics.counters.malformed_input;
    open_ = false;
    queue_.clear();
    unregister();
  }

  // On the plain socket, not beast::tcp_stream: the websocket stream keeps its own timeouts
  // (timeout::suggested), and tcp_stream's per-operation layer was 22 % of the user-space
  // instructions of each client's frame send (callgrind: 2,467 -> 1,930; docs/benchmarks.md).
  websocket::stream<tcp::socket> ws_;
  beast::flat_buffer rx_;
  ServerContext& ctx_;
  Subscription sub_;
  ControlRateLimit control_limit_;  //!< this client's control messages (20/s, bursts of 40)
  ClientStats stats_;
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
  std::make_shared<WsSession>(std::move(socket), ctx)->run(std::move(request), subprotocol);
}

}  // namespace legik::server
