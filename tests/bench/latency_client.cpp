#include "tests/bench/latency_client.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <fcntl.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <ctime>
#include <memory>
#include <thread>

#include "tests/bench/timestamped_recv.hpp"

namespace legik::bench {
namespace {

constexpr auto kConnectTimeout = std::chrono::seconds(10);
constexpr auto kCloseGrace = std::chrono::seconds(2);
// The handshake's blocking reads, and each event loop, wake at least this often.
constexpr long kReadPollUs = 100'000;
constexpr int kReadPollMs = 100;
constexpr std::size_t kMaxMessage = 1 << 20;

template <typename T>
bool number_after(std::string_view text, std::string_view key, T& out) noexcept {
  const auto at = text.find(key);
  if (at == std::string_view::npos) return false;
  const char* first = text.data() + at + key.size();
  const auto [ptr, ec] = std::from_chars(first, text.data() + text.size(), out);
  return ec == std::errc{} && ptr != first;
}

// What every client thread shares with the coordinator.
struct RunState {
  std::atomic<std::int64_t> window_start_ns{INT64_MAX};
  std::atomic<std::int64_t> window_end_ns{INT64_MAX};
  std::atomic<std::size_t> connected{0};
  std::atomic<std::size_t> done_connecting{0};  // connected or failed
  std::atomic<bool> stopping{false};
};

class Socket {
 public:
  Socket() : fd_(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0)) {}
  ~Socket() {
    if (fd_ >= 0) ::close(fd_);
  }
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;
  [[nodiscard]] int fd() const noexcept { return fd_; }

 private:
  int fd_;
};

std::string errno_text(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

bool send_all(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return true;
}

// A masked client frame (RFC 6455 §5.3: every client frame is masked); payload ≤ 125 bytes.
std::string client_frame(int opcode, std::string_view payload) {
  const std::array<unsigned char, 4> mask{0x5a, 0x13, 0xc7, 0x2e};
  std::string out;
  out.push_back(static_cast<char>(0x80 | opcode));
  out.push_back(static_cast<char>(0x80 | (payload.size() & 0x7f)));
  for (unsigned char m : mask) out.push_back(static_cast<char>(m));
  for (std::size_t i = 0; i < payload.size(); ++i) {
    out.push_back(static_cast<char>(static_cast<unsigned char>(payload[i]) ^ mask[i % 4]));
  }
  return out;
}

class Client {
 public:
  Client(const ClientRun& run, ClientRecord& record, RunState& state)
      : run_(run), record_(record), state_(state) {}

  //! Blocking connect and upgrade; then the socket is made non-blocking for the event loop.
  bool connect() {
    const bool ok = connect_and_upgrade();
    if (ok) {
      record_.connected = true;
      ++state_.connected;
      const int flags = ::fcntl(sock_.fd(), F_GETFL);
      ::fcntl(sock_.fd(), F_SETFL, flags | O_NONBLOCK);
    }
    ++state_.done_connecting;
    return ok;
  }

  [[nodiscard]] int fd() const noexcept { return sock_.fd(); }
  [[nodiscard]] bool open() const noexcept { return open_; }

  //! Reads everything the socket holds (until EAGAIN); frames are timestamped per read.
  void on_readable() {
    while (open_) {
      if (!read_once()) return;
    }
  }

  //! Sends our close frame (the server's close or EOF ends the connection).
  void close() {
    if (!record_.connected) return;
    if (!run_.nats_subject.empty()) {
      ::shutdown(sock_.fd(), SHUT_WR);
      return;
    }
    const std::string_view code("\x03\xe8", 2);  // 1000 normal closure
    (void)send_all(sock_.fd(), client_frame(8, code));
    ::shutdown(sock_.fd(), SHUT_WR);
  }

 private:
  bool fail(std::string what) {
    if (record_.error.empty()) record_.error = std::move(what);
    return false;
  }

  bool connect_and_upgrade() {
    const int fd = sock_.fd();
    if (fd < 0) return fail(errno_text("socket"));
    const int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    if (::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) != 0) {
      return fail(errno_text("SO_TIMESTAMPNS"));
    }
    const timeval poll{0, kReadPollUs};
    ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &poll, sizeof poll);
    ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &poll, sizeof poll);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(run_.port);
    if (::inet_pton(AF_INET, run_.host.c_str(), &addr.sin_addr) != 1) return fail("bad host " + run_.host);
    if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
      return fail(errno_text("connect"));
    }
    if (!run_.nats_subject.empty()) return subscribe();
    const std::string request = "GET /stream HTTP/1.1\r\nHost: " + run_.host + ":" + std::to_string(run_.port) +
                                "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                                "Sec-WebSocket-Key: bGVnaWstYmVuY2gtMDAwMQ==\r\n"
                                "Sec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: legik.v1\r\n\r\n";
    if (!send_all(fd, request)) return fail(errno_text("send upgrade"));
    if (!read_until("\r\n\r\n", "upgrade")) return false;
    if (buffer_.rfind("HTTP/1.1 101", 0) != 0) return fail("upgrade refused: " + buffer_.substr(0, buffer_.find('\r')));
    buffer_.erase(0, buffer_.find("\r\n\r\n") + 4);  // what follows (the hello) stays
    return true;
  }

  // Reads until `marker` is in buffer_ (blocking reads, bounded by kConnectTimeout).
  bool read_until(std::string_view marker, const char* what) {
    const auto give_up = std::chrono::steady_clock::now() + kConnectTimeout;
    std::array<char, 4096> chunk{};
    while (buffer_.find(marker) == std::string::npos) {
      if (std::chrono::steady_clock::now() > give_up || buffer_.size() > 65536) return fail(std::string(what) + ": no response");
      const ssize_t n = ::recv(sock_.fd(), chunk.data(), chunk.size(), 0);
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
      if (n <= 0) return fail(n == 0 ? std::string(what) + ": closed" : errno_text(what));
      buffer_.append(chunk.data(), static_cast<std::size_t>(n));
    }
    return true;
  }

  // NATS: the server's INFO, then CONNECT, SUB and a PING whose PONG says the SUB is in place.
  bool subscribe() {
    if (!read_until("\r\n", "NATS INFO")) return false;
    if (buffer_.rfind("INFO ", 0) != 0) return fail("NATS: the server sent " + buffer_.substr(0, buffer_.find('\r')));
    buffer_.erase(0, buffer_.find("\r\n") + 2);
    const std::string hello = R"(CONNECT {"verbose":false,"pedantic":false,"name":"bench_nats"})"
                              "\r\nSUB " + run_.nats_subject + " 1\r\nPING\r\n";
    if (!send_all(sock_.fd(), hello)) return fail(errno_text("NATS CONNECT"));
    if (!read_until("PONG\r\n", "NATS PING")) return false;
    if (buffer_.find("-ERR") < buffer_.find("PONG\r\n")) return fail("NATS: " + buffer_.substr(0, buffer_.find('\r')));
    buffer_.erase(0, buffer_.find("PONG\r\n") + 6);
    return true;
  }

  // One recvmsg; false when the socket has nothing more now (EAGAIN) or is finished.
  bool read_once() {
    const TimestampedRead r = recv_timestamped(sock_.fd(), chunk_.data(), chunk_.size(), 0);
    const ssize_t n = r.bytes;
    if (n < 0 && errno == EINTR) return true;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return false;
    if (n <= 0) {
      if (!state_.stopping.load()) fail(n == 0 ? "read: server closed" : errno_text("read"));
      open_ = false;
      return false;
    }
    buffer_.append(chunk_.data(), static_cast<std::size_t>(n));
    if (!consume_frames(r.kernel_ns, r.read_ns)) open_ = false;
    return open_;
  }

  // Takes every complete frame off the front of buffer_; false on a protocol error or close.
  bool consume_frames(std::int64_t arrival_ns, std::int64_t read_ns) {
    if (!run_.nats_subject.empty()) return consume_nats(arrival_ns, read_ns);
    std::size_t used = 0;
    bool keep_going = true;
    while (keep_going) {
      WsFrame f;
      const int r = parse_ws_frame(std::string_view(buffer_).substr(used), kMaxMessage, f);
      if (r == 0) break;
      if (r < 0) return fail("malformed frame from the server");
      used += f.size;
      switch (f.opcode) {
        case 8:
          keep_going = false;
          if (!state_.stopping.load()) fail("server sent close");
          break;
        case 9:
          if (f.payload.size() <= 125) (void)send_all(sock_.fd(), client_frame(10, f.payload));
          break;
        case 1:
        case 0:
          message_.append(f.payload);
          if (f.fin) {
            take(message_, arrival_ns, read_ns);
            message_.clear();
          }
          break;
        default:
          break;
      }
    }
    buffer_.erase(0, used);
    return keep_going;
  }

  bool consume_nats(std::int64_t arrival_ns, std::int64_t read_ns) {
    std::size_t used = 0;
    bool ok = true;
    while (ok) {
      NatsMessage m;
      const int r = parse_nats_message(std::string_view(buffer_).substr(used), kMaxMessage, m);
      if (r == 0) break;
      if (r < 0) return fail("malformed message from the NATS server");
      used += m.size;
      switch (m.kind) {
        case NatsMessage::Kind::msg:
          take(m.payload, arrival_ns, read_ns);
          break;
        case NatsMessage::Kind::ping:
          (void)send_all(sock_.fd(), "PONG\r\n");
          break;
        case NatsMessage::Kind::err:
          ok = fail("NATS server: -ERR " + std::string(m.payload));
          break;
        default:
          break;
      }
    }
    buffer_.erase(0, used);
    return ok;
  }

  void take(std::string_view text, std::int64_t arrival_ns, std::int64_t read_ns) {
    FrameFields f;
    if (read_ns < state_.window_start_ns.load(std::memory_order_relaxed) ||
        read_ns >= state_.window_end_ns.load(std::memory_order_relaxed) || !parse_frame_fields(text, f)) {
      return;
    }
    if (arrival_ns == 0) {
      ++record_.no_timestamp;
      arrival_ns = read_ns;
    }
    ++record_.frames;
    record_.bytes += text.size();
    record_.server_ns.push_back(f.pub_ns - f.rx_ns);
    record_.client_ns.push_back(arrival_ns - f.pub_ns);
    record_.total_ns.push_back(arrival_ns - f.rx_ns);
    record_.read_total_ns.push_back(read_ns - f.rx_ns);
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

  const ClientRun& run_;
  ClientRecord& record_;
  RunState& state_;
  Socket sock_;
  std::array<char, 65536> chunk_{};
  bool open_ = true;
  std::string buffer_;   // bytes read, not yet parsed into frames
  std::string message_;  // the text message being assembled from its fragments
  FrameFields last_{};
  bool have_last_ = false;
};

}  // namespace

bool parse_frame_fields(std::string_view text, FrameFields& out) noexcept {
  if (text.substr(0, 14) != R"({"op":"frame",)") return false;
  return number_after(text, R"("seq":)", out.seq) &&
         number_after(text, R"("source_frame":)", out.source_frame) &&
         number_after(text, R"("rx_ns":)", out.rx_ns) && number_after(text, R"("pub_ns":)", out.pub_ns);
}

int parse_nats_message(std::string_view bytes, std::size_t max_payload, NatsMessage& out) noexcept {
  const auto eol = bytes.find("\r\n");
  if (eol == std::string_view::npos) return bytes.size() > 4096 ? -1 : 0;
  const std::string_view line = bytes.substr(0, eol);
  const auto verb = line.substr(0, line.find(' '));
  const auto rest = verb.size() < line.size() ? line.substr(verb.size() + 1) : std::string_view{};
  out.size = eol + 2;
  out.payload = rest;
  if (verb == "PING") {
    out.kind = NatsMessage::Kind::ping;
  } else if (verb == "PONG") {
    out.kind = NatsMessage::Kind::pong;
  } else if (verb == "+OK") {
    out.kind = NatsMessage::Kind::ok;
  } else if (verb == "-ERR") {
    out.kind = NatsMessage::Kind::err;
  } else if (verb == "INFO") {
    out.kind = NatsMessage::Kind::info;
  } else if (verb == "MSG") {
    // MSG <subject> <sid> [reply-to] <#bytes>: the size is the last token.
    const auto last = rest.rfind(' ');
    if (last == std::string_view::npos) return -1;
    const std::string_view digits = rest.substr(last + 1);
    std::size_t n = 0;
    const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), n);
    if (ec != std::errc{} || ptr != digits.data() + digits.size() || n > max_payload) return -1;
    if (bytes.size() < eol + 2 + n + 2) return 0;
    if (bytes.substr(eol + 2 + n, 2) != "\r\n") return -1;
    out.kind = NatsMessage::Kind::msg;
    out.payload = bytes.substr(eol + 2, n);
    out.size = eol + 2 + n + 2;
  } else {
    out.kind = NatsMessage::Kind::other;
  }
  return 1;
}

int parse_ws_frame(std::string_view bytes, std::size_t max_payload, WsFrame& out) noexcept {
  if (bytes.size() < 2) return 0;
  const auto b0 = static_cast<unsigned char>(bytes[0]);
  const auto b1 = static_cast<unsigned char>(bytes[1]);
  if ((b0 & 0x70) != 0 || (b1 & 0x80) != 0) return -1;  // reserved bits, or a masked server frame
  std::size_t header = 2;
  std::uint64_t length = b1 & 0x7f;
  if (length == 126 || length == 127) {
    const std::size_t n = length == 126 ? 2 : 8;
    if (bytes.size() < 2 + n) return 0;
    length = 0;
    for (std::size_t i = 0; i < n; ++i) length = (length << 8) | static_cast<unsigned char>(bytes[2 + i]);
    header += n;
  }
  if (length > max_payload) return -1;
  if (bytes.size() - header < length) return 0;
  out.opcode = b0 & 0x0f;
  out.fin = (b0 & 0x80) != 0;
  out.payload = bytes.substr(header, static_cast<std::size_t>(length));
  out.size = header + static_cast<std::size_t>(length);
  return 1;
}

std::vector<ClientRecord> run_clients(const ClientRun& run, const std::function<void()>& on_window_start) {
  std::vector<ClientRecord> records(run.clients);
  const double expected = 1.2 * 1000.0 * static_cast<double>(run.measure.count()) / 1000.0;
  for (auto& r : records) {
    for (auto* v : {&r.server_ns, &r.client_ns, &r.total_ns, &r.read_total_ns}) {
      v->reserve(static_cast<std::size_t>(expected));
    }
  }
  RunState state;
  const std::size_t thread_count = std::clamp<std::size_t>(run.threads, 1, run.clients);
  std::vector<std::jthread> threads;
  threads.reserve(thread_count);
  for (std::size_t t = 0; t < thread_count; ++t) {
    threads.emplace_back([&run, &state, &records, t, thread_count] {
      // This thread's clients: every thread_count-th one. Connect them one by one, then serve
      // them from one epoll loop until the coordinator stops the run.
      std::vector<std::unique_ptr<Client>> mine;
      for (std::size_t i = t; i < run.clients; i += thread_count) {
        mine.push_back(std::make_unique<Client>(run, records[i], state));
      }
      const int ep = ::epoll_create1(EPOLL_CLOEXEC);
      for (auto& c : mine) {
        if (!c->connect() || ep < 0) continue;
        epoll_event ev{};
        ev.events = EPOLLIN;
        ev.data.ptr = c.get();
        ::epoll_ctl(ep, EPOLL_CTL_ADD, c->fd(), &ev);
      }
      std::array<epoll_event, 64> events{};
      while (ep >= 0 && !state.stopping.load(std::memory_order_relaxed)) {
        const int n = ::epoll_wait(ep, events.data(), static_cast<int>(events.size()), kReadPollMs);
        for (int e = 0; e < n; ++e) {
          auto* c = static_cast<Client*>(events[static_cast<std::size_t>(e)].data.ptr);
          c->on_readable();
          if (!c->open()) ::epoll_ctl(ep, EPOLL_CTL_DEL, c->fd(), nullptr);
        }
      }
      for (auto& c : mine) c->close();
      if (ep >= 0) ::close(ep);
    });
  }
  const auto give_up = std::chrono::steady_clock::now() + kConnectTimeout + std::chrono::seconds(1);
  while (state.done_connecting.load() < run.clients && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const auto warmup = std::chrono::duration_cast<std::chrono::nanoseconds>(run.warmup).count();
  const auto measure = std::chrono::duration_cast<std::chrono::nanoseconds>(run.measure).count();
  const std::int64_t start = realtime_ns() + warmup;
  state.window_end_ns = start + measure;
  state.window_start_ns = start;
  std::this_thread::sleep_for(run.warmup);
  if (on_window_start) on_window_start();
  std::this_thread::sleep_for(run.measure);
  state.stopping = true;
  threads.clear();  // joins: each thread sees the flag within kReadPollMs
  return records;
}

}  // namespace legik::bench
