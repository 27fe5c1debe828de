#include "tests/bench/latency_client.hpp"

#include <charconv>
#include <functional>
#include <memory>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

namespace legik::bench {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

constexpr auto kConnectTimeout = std::chrono::seconds(10);
constexpr auto kCloseGrace = std::chrono::seconds(2);

std::int64_t realtime_ns() noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

template <typename T>
bool number_after(std::string_view text, std::string_view key, T& out) noexcept {
  const auto at = text.find(key);
  if (at == std::string_view::npos) return false;
  const char* first = text.data() + at + key.size();
  const auto [ptr, ec] = std::from_chars(first, text.data() + text.size(), out);
  return ec == std::errc{} && ptr != first;
}

// What every client shares: the window and how many are connected.
struct RunState {
  std::int64_t window_start_ns = INT64_MAX;
  std::int64_t window_end_ns = INT64_MAX;
  std::size_t connected = 0;
  std::size_t failed = 0;
  bool stopping = false;
  asio::io_context* io = nullptr;
};

class Client : public std::enable_shared_from_this<Client> {
 public:
  Client(asio::io_context& io, ClientRecord& record, RunState& state)
      : ws_(io), record_(record), state_(state) {}

  void start(const tcp::endpoint& endpoint, std::string host) {
    host_ = std::move(host);
    beast::get_lowest_layer(ws_).async_connect(endpoint, [self = shared_from_this()](beast::error_code ec) {
      self->on_connect(ec);
    });
  }

  void stop() {
    if (!record_.connected || closed_) return;
    closed_ = true;
    ws_.async_close(websocket::close_code::normal, [self = shared_from_this()](beast::error_code) {});
  }

 private:
  void on_connect(beast::error_code ec) {
    if (ec) return fail(ec, "connect");
    beast::get_lowest_layer(ws_).socket().set_option(tcp::no_delay(true), ec);
    beast::get_lowest_layer(ws_).expires_never();
    ws_.set_option(websocket::stream_base::decorator([](websocket::request_type& req) {
      req.set(beast::http::field::sec_websocket_protocol, "legik.v1");
    }));
    ws_.async_handshake(host_, "/stream", [self = shared_from_this()](beast::error_code e) {
      self->on_handshake(e);
    });
  }

  void on_handshake(beast::error_code ec) {
    if (ec) return fail(ec, "handshake");
    record_.connected = true;
    ++state_.connected;
    do_read();
  }

  void do_read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->on_read(ec);
    });
  }

  void on_read(beast::error_code ec) {
    const std::int64_t now = realtime_ns();
    if (ec) {
      if (!state_.stopping) fail(ec, "read");
      return;
    }
    const auto data = buffer_.cdata();
    const std::string_view text(static_cast<const char*>(data.data()), data.size());
    FrameFields f;
    if (now >= state_.window_start_ns && now < state_.window_end_ns && parse_frame_fields(text, f)) {
      take(f, now);
    }
    buffer_.consume(buffer_.size());
    do_read();
  }

  void take(const FrameFields& f, std::int64_t now) {
    ++record_.frames;
    record_.server_ns.push_back(f.pub_ns - f.rx_ns);
    record_.client_ns.push_back(now - f.pub_ns);
    record_.total_ns.push_back(now - f.rx_ns);
    if (have_last_ && f.seq > last_.seq) {
      record_.seq_gaps += f.seq - last_.seq - 1;
      // Only where this client missed nothing: a jump of the source's frame number means the
      // server skipped source frames (a loop back to the start is not a gap).
      if (f.seq == last_.seq + 1 && f.source_frame > last_.source_frame + 1) {
        record_.source_gaps += static_cast<std::uint64_t>(f.source_frame - last_.source_frame - 1);
      }
    }
    last_ = f;
    have_last_ = true;
  }

  void fail(beast::error_code ec, const char* what) {
    if (record_.error.empty()) record_.error = std::string(what) + ": " + ec.message();
    if (!record_.connected) ++state_.failed;
  }

  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  ClientRecord& record_;
  RunState& state_;
  std::string host_;
  FrameFields last_{};
  bool have_last_ = false;
  bool closed_ = false;
};

// Polls every 10 ms until every client is connected (or failed, or the timeout), then sets the
// window and arms `end`.
void await_connected(asio::steady_timer& poll, asio::steady_timer& end, RunState& state,
                     const ClientRun& run, std::chrono::steady_clock::time_point give_up,
                     const std::vector<std::shared_ptr<Client>>& clients,
                     const std::function<void()>& on_window_start) {
  if (state.connected + state.failed < run.clients && std::chrono::steady_clock::now() < give_up) {
    poll.expires_after(std::chrono::milliseconds(10));
    poll.async_wait([&, give_up](beast::error_code ec) {
      if (!ec) await_connected(poll, end, state, run, give_up, clients, on_window_start);
    });
    return;
  }
  const auto warmup = std::chrono::duration_cast<std::chrono::nanoseconds>(run.warmup).count();
  const auto measure = std::chrono::duration_cast<std::chrono::nanoseconds>(run.measure).count();
  state.window_start_ns = realtime_ns() + warmup;
  state.window_end_ns = state.window_start_ns + measure;
  end.expires_after(run.warmup);
  end.async_wait([&](beast::error_code ec) {
    if (ec) return;
    if (on_window_start) on_window_start();
    end.expires_after(run.measure);
    end.async_wait([&](beast::error_code e) {
      if (e) return;
      state.stopping = true;
      for (const auto& c : clients) c->stop();
      end.expires_after(kCloseGrace);
      end.async_wait([&](beast::error_code) { state.io->stop(); });
    });
  });
}

}  // namespace

bool parse_frame_fields(std::string_view text, FrameFields& out) noexcept {
  if (text.substr(0, 14) != R"({"op":"frame",)") return false;
  return number_after(text, R"("seq":)", out.seq) &&
         number_after(text, R"("source_frame":)", out.source_frame) &&
         number_after(text, R"("rx_ns":)", out.rx_ns) && number_after(text, R"("pub_ns":)", out.pub_ns);
}

std::vector<ClientRecord> run_clients(const ClientRun& run, const std::function<void()>& on_window_start) {
  asio::io_context io(1);
  std::vector<ClientRecord> records(run.clients);
  const double expected = 1.2 * 1000.0 * static_cast<double>(run.measure.count()) / 1000.0;
  for (auto& r : records) {
    r.server_ns.reserve(static_cast<std::size_t>(expected));
    r.client_ns.reserve(static_cast<std::size_t>(expected));
    r.total_ns.reserve(static_cast<std::size_t>(expected));
  }
  RunState state;
  state.io = &io;
  const tcp::endpoint endpoint(asio::ip::make_address(run.host), run.port);
  std::vector<std::shared_ptr<Client>> clients;
  for (std::size_t i = 0; i < run.clients; ++i) {
    clients.push_back(std::make_shared<Client>(io, records[i], state));
    clients.back()->start(endpoint, run.host + ":" + std::to_string(run.port));
  }
  asio::steady_timer poll(io);
  asio::steady_timer end(io);
  await_connected(poll, end, state, run, std::chrono::steady_clock::now() + kConnectTimeout, clients,
                  on_window_start);
  io.run();
  clients.clear();
  return records;
}

}  // namespace legik::bench
